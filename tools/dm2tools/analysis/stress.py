"""The steady stress behind the shock front against the jump conditions (R1).

Paper (Section IV): "the calculated steady stress behind the shock front was lower than that
expected from the jump conditions. For example, the shock pressure for the impact velocity of
250 m/s was 8.0 GPa, whereas the corresponding magnitude by the jump conditions is 9.6 GPa."
Definition (lammps-pkg-dm2/doc/model.md §8, R1): the mean of -(sxx + syy)/2 of Eq. (1) over
the shocked region behind the front; jump conditions p = rho0 (c0 + s u_p) u_p with u_p = v for
the rigid wall.

Here, in each frame, with the per-column front of :mod:`.front`: the shocked region is the
elements of each column more than ``behind`` below that column's front (out of the rise) and
more than ``wall_margin`` above the wall (out of the contact layer). Only frames whose mean
front is at least ``min_distance`` from the wall and inside the specimen count. The result is
the mean over those frames of the per-frame mean pressure, with its standard deviation over
the frames; also the longitudinal stress -syy, the mean particle velocity u_p behind the front
and the density there (element mass x number per area, 1 m depth), and the momentum jump
condition rho0 U_s u_p with the measured U_s (given by the caller, from :class:`ShockFront`).
"""

import numpy as np

from .base import Dm2Analysis
from .front import column_cells, column_fronts, column_tops


class ShockStress(Dm2Analysis):
    """Mean pressure -(sxx+syy)/2 (Eq. 1) in the shocked region behind the front (R1).

    Parameters (beyond :class:`Dm2Analysis`'s)
    ----------
    column_width, bin_height, level : as :class:`ShockFront` (the front per column).
    behind : float
        distance below the front where the shocked region begins, m (default 4e-6).
    wall_margin : float
        elements closer than this to the wall are left out, m (default 3e-6).
    min_distance : float
        frames count once the mean front is this far from the wall, m (default 15e-6).

    Results
    -------
    time (F,), pressure, stress_yy (longitudinal, compression positive), up, density, count (F,)
    per frame (NaN where the frame does not count); pressure_mean, pressure_std,
    stress_yy_mean, up_mean, density_mean, frames_used; available (False when the dump has no
    stress columns; ``reason`` says why).
    """

    def __init__(self, atoms, params, reference=None, column_width=2e-6, bin_height=1e-6,
                 level=0.5, behind=4e-6, wall_margin=3e-6, min_distance=15e-6, **kwargs):
        super().__init__(atoms, params, reference, **kwargs)
        self.column_width = column_width
        self.bin_height = bin_height
        self.level = level
        self.behind = behind
        self.wall_margin = wall_margin
        self.min_distance = min_distance

    def _prepare(self):
        super()._prepare()
        self._p = np.full(self.n_frames, np.nan)
        self._syy = np.full(self.n_frames, np.nan)
        self._up = np.full(self.n_frames, np.nan)
        self._rho = np.full(self.n_frames, np.nan)
        self._n = np.zeros(self.n_frames, dtype=int)
        self._missing = None

    def shocked_region(self, frame):
        """Mask of the elements in the shocked region of ``frame`` and the region's area (m^2,
        per metre of depth), or (None, 0) if the front is not far enough in."""
        ref = self.reference
        mean, _, yc = column_cells(ref, frame, self.column_width, self.bin_height,
                                   frame.u[:, 1])
        front = column_fronts(mean, yc, self.level * self.params.v)
        top = column_tops(ref, frame, self.column_width)
        front = np.where(front < top - 2 * self.bin_height, front, np.nan)
        if np.isfinite(front).sum() < 0.9 * len(front):
            return None, 0.0
        if np.nanmean(front) - ref.y_impact < self.min_distance:
            return None, 0.0
        ncol = len(front)
        ci = np.floor(ref.wrap_x(frame.pos[:, 0]) / ref.width * ncol).astype(np.int64) % ncol
        y = frame.pos[:, 1]
        upper = front[ci] - self.behind
        lower = ref.y_impact + self.wall_margin
        mask = ref.specimen & np.isfinite(upper) & (y < upper) & (y > lower)
        heights = np.clip(np.nan_to_num(front - self.behind - lower, nan=0.0), 0, None)
        area = heights.sum() * ref.width / ncol
        return mask, area

    def _single_frame(self):
        self._record_time()
        frame = self.frame()
        try:
            press = frame.pressure()
            syy = frame.column("syy") if "syy" in frame.data else None
        except KeyError as err:
            self._missing = str(err).strip("'\"")
            return
        mask, area = self.shocked_region(frame)
        if mask is None or not mask.any():
            return
        i = self.frame_index
        self._n[i] = mask.sum()
        self._p[i] = press[mask].mean()
        if syy is not None:
            self._syy[i] = -syy[mask].mean()
        self._up[i] = frame.u[mask, 1].mean()
        self._rho[i] = mask.sum() * self.params.mass / area if area > 0 else np.nan

    def _conclude(self):
        r = self.results
        r.time = self._time
        r.pressure, r.stress_yy, r.up, r.density, r.count = (self._p, self._syy, self._up,
                                                              self._rho, self._n)
        used = np.isfinite(self._p)
        r.frames_used = np.nonzero(used)[0]
        r.available = self._missing is None
        r.reason = (f"{self._missing}: the dump has no stress columns (sxx syy or press)"
                    if self._missing else "")
        hug = self.params.hugoniot
        r.pressure_jump = hug.pressure(self.params.v)
        if used.any():
            r.pressure_mean = float(np.mean(self._p[used]))
            r.pressure_std = float(np.std(self._p[used]))
            r.stress_yy_mean = float(np.nanmean(self._syy[used])) if np.isfinite(
                self._syy[used]).any() else np.nan
            r.up_mean = float(np.mean(self._up[used]))
            r.density_mean = float(np.nanmean(self._rho[used]))
        else:
            r.pressure_mean = r.pressure_std = r.stress_yy_mean = np.nan
            r.up_mean = r.density_mean = np.nan
            if r.available:
                r.reason = (f"no frame has the front more than {self.min_distance:g} m from "
                            "the wall and inside the specimen")

    def summary(self, shock_speed=None):
        r = self.results
        out = {"available": bool(r.available), "reason": r.reason,
               "pressure": r.pressure_mean, "pressure_std": r.pressure_std,
               "stress_yy": r.stress_yy_mean, "up_behind": r.up_mean,
               "density_behind": r.density_mean, "pressure_jump": r.pressure_jump,
               "frames_used": int(len(r.frames_used)), "behind": self.behind,
               "wall_margin": self.wall_margin}
        if shock_speed is not None and np.isfinite(shock_speed):
            out["pressure_momentum_jump"] = self.params.rho0 * shock_speed * (
                r.up_mean if np.isfinite(r.up_mean) else self.params.v)
        return out

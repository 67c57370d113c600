"""The steady stress behind the shock front against the jump conditions (R1).

Paper (Section IV): "the calculated steady stress behind the shock front was lower than that
expected from the jump conditions. For example, the shock pressure for the impact velocity of
250 m/s was 8.0 GPa, whereas the corresponding magnitude by the jump conditions is 9.6 GPa."
Definition (lammps-pkg-dm2/doc/model.md §8, R1 and "R1, R5-R9 and R12 in detail"): across a
steady shock the momentum balance gives the longitudinal stress, -syy = rho00 U_s u_p; the
project's number is the mean -syy (Eq. 1, compute dm2/stress/atom) of the steady state:

* per column (``column_width``, cells ``bin_height`` from the impact end, as :mod:`.front`),
  scanning down from the column's front (the crossing of v/2), the first cell whose mean
  u_y = vy + v is at least ``steady_level`` v (0.97 v) ends the rise; the column's elements
  below the top of that cell (and not above the front) are in the steady state;
* more than ``wall_margin`` (3 um) above the impact end;
* in the frames whose mean front is between ``steady_from`` (15 um) and ``steady_until`` (0.8)
  times the specimen's initial length L from the impact end;
* per frame the mean over its steady elements, then the mean (and standard deviation) over the
  frames; beside it p = -(sxx + syy)/2 over the same elements, the element counts, and the
  same with the cut on each element's own u_y (secondary: it keeps the faster elements);
* the check rho00 U_s v, with U_s the measured shock speed (given by the caller, from
  :class:`ShockFront`) and rho00 = the specimen's unloaded density fraction
  (:func:`unloaded_density`) times copper's rho0; and porous copper's Hugoniot at rho00
  (:mod:`dm2tools.anchors`).

Kept as secondary numbers (the former definition): the shocked region, the elements of each
column more than ``behind`` below that column's front and more than ``wall_margin`` above the
wall, in the frames whose mean front is at least ``min_distance`` from the wall and inside the
specimen: the mean over those frames of the per-frame mean pressure, with its standard
deviation; also -syy there, the mean particle velocity u_p behind the front, the density there
(element mass x number per area, 1 m depth) and rho0 U_s u_p with the measured U_s and u_p.
"""

import json
import math
from pathlib import Path

import numpy as np

from ..anchors import bracket, porous_hugoniot
from .base import Dm2Analysis
from .front import column_cells, column_fronts, column_tops

#: the steady state: a column's rise ends at the first cell (from its front down) whose mean
#: u_y is at least this fraction of v
STEADY_LEVEL = 0.97
#: the frames of the steady state: mean front from this far from the impact end (m) ...
STEADY_FROM = 15e-6
#: ... to this fraction of the specimen's initial length
STEADY_UNTIL = 0.8


def builder_density(reference, params):
    """The specimen's density n_elm/N measured on its initial positions as the builder
    (inputs/build_polycrystal.in, ``dfree``) measures it: the elements' area (sqrt 3/2) d^2 each
    over the width times the height, the mean over floor(width / 2d) columns of the highest
    minus the lowest element centre, plus d."""
    ref = reference
    pos = ref.pos0[ref.specimen]
    d = params.d
    ncol = max(1, int(math.floor(ref.width / (2.0 * d))))
    ci = np.minimum((ref.wrap_x(pos[:, 0]) / ref.width * ncol).astype(np.int64), ncol - 1)
    top = np.full(ncol, -np.inf)
    bot = np.full(ncol, np.inf)
    np.maximum.at(top, ci, pos[:, 1])
    np.minimum.at(bot, ci, pos[:, 1])
    ok = np.isfinite(top) & np.isfinite(bot)
    height = top[ok].mean() - bot[ok].mean() + d
    return float(len(pos) * math.sqrt(3.0) / 2.0 * d * d / (ref.width * height))


def unloaded_density(params, reference, folder=None):
    """(fraction rho00/rho0, source) of the run's specimen: ``density_unloaded`` of run.json
    (the specimen summary's, when the deck carries it), else of a specimen summary in the run
    folder (``specimen_summary.json``, or ``<specimen>_summary.json`` for run.json's
    ``specimen``), else :func:`builder_density` of the first dump frame."""
    raw = getattr(params, "raw", None) or {}
    if raw.get("density_unloaded") is not None:
        return float(raw["density_unloaded"]), "run.json's density_unloaded"
    candidates = []
    if folder is not None:
        folder = Path(folder)
        candidates.append(folder / "specimen_summary.json")
        if raw.get("specimen"):
            spec = Path(str(raw["specimen"]))
            spec = spec if spec.is_absolute() else folder / spec
            candidates.append(spec.parent / f"{spec.name}_summary.json")
    for path in candidates:
        if path.is_file():
            try:
                value = json.loads(path.read_text()).get("density_unloaded")
            except (ValueError, OSError):
                value = None
            if value is not None:
                return float(value), f"density_unloaded of {path.name}"
    return builder_density(reference, params), ("measured on the first dump frame as the "
                                                "builder measures it (run.json carries no "
                                                "density_unloaded)")


class ShockStress(Dm2Analysis):
    """The longitudinal stress -syy (Eq. 1) of the steady state behind the front (R1), and the
    mean pressure -(sxx+syy)/2 beside it (see the module docstring).

    Parameters (beyond :class:`Dm2Analysis`'s)
    ----------
    column_width, bin_height, level : as :class:`ShockFront` (the front per column).
    steady_level : float
        a column's rise ends at the first cell below its front with mean u_y >= steady_level v
        (default 0.97).
    steady_from, steady_until : float
        frames of the steady state: mean front from ``steady_from`` (m, default 15e-6) to
        ``steady_until`` x the specimen length (default 0.8) from the impact end.
    wall_margin : float
        elements closer than this to the wall are left out, m (default 3e-6).
    behind, min_distance : float
        the former shocked region (secondary): from ``behind`` below the front (default 4e-6),
        in the frames once the mean front is ``min_distance`` from the wall (default 15e-6).

    Results
    -------
    per frame (F,), NaN where the frame does not count: steady_stress_yy, steady_pressure,
    steady_count (the steady state); steady_stress_yy_elementwise, steady_count_elementwise (the
    cut on each element's u_y); pressure, stress_yy (longitudinal, compression positive), up,
    density, count (the former shocked region); time.
    Means: stress_yy_steady, stress_yy_steady_std, pressure_steady, pressure_steady_std,
    frames_steady; pressure_mean, pressure_std, stress_yy_mean, up_mean, density_mean,
    frames_used; available (False when the dump has no stress columns; ``reason`` says why).
    """

    def __init__(self, atoms, params, reference=None, column_width=2e-6, bin_height=1e-6,
                 level=0.5, behind=4e-6, wall_margin=3e-6, min_distance=15e-6,
                 steady_level=STEADY_LEVEL, steady_from=STEADY_FROM,
                 steady_until=STEADY_UNTIL, **kwargs):
        super().__init__(atoms, params, reference, **kwargs)
        self.column_width = column_width
        self.bin_height = bin_height
        self.level = level
        self.behind = behind
        self.wall_margin = wall_margin
        self.min_distance = min_distance
        self.steady_level = steady_level
        self.steady_from = steady_from
        self.steady_until = steady_until

    def _prepare(self):
        super()._prepare()
        self._p = np.full(self.n_frames, np.nan)
        self._syy = np.full(self.n_frames, np.nan)
        self._up = np.full(self.n_frames, np.nan)
        self._rho = np.full(self.n_frames, np.nan)
        self._n = np.zeros(self.n_frames, dtype=int)
        self._s_syy = np.full(self.n_frames, np.nan)
        self._s_p = np.full(self.n_frames, np.nan)
        self._s_n = np.zeros(self.n_frames, dtype=int)
        self._e_syy = np.full(self.n_frames, np.nan)
        self._e_n = np.zeros(self.n_frames, dtype=int)
        self._missing = None

    def _fronts(self, frame):
        """(cell means (ncol, nrow), cell centres (nrow,), front per column (absolute y, NaN
        where not valid), column of each element) of ``frame``, or None when fewer than 90 % of
        the columns have a front below their free surface (the front not in the specimen)."""
        ref = self.reference
        mean, _, yc = column_cells(ref, frame, self.column_width, self.bin_height,
                                   frame.u[:, 1])
        front = column_fronts(mean, yc, self.level * self.params.v)
        top = column_tops(ref, frame, self.column_width)
        front = np.where(front < top - 2 * self.bin_height, front, np.nan)
        if np.isfinite(front).sum() < 0.9 * len(front):
            return None
        ncol = len(front)
        ci = np.floor(ref.wrap_x(frame.pos[:, 0]) / ref.width * ncol).astype(np.int64) % ncol
        return mean, yc, front, ci

    def shocked_region(self, frame, fronts=None):
        """Mask of the elements in the shocked region of ``frame`` (the former definition) and
        the region's area (m^2, per metre of depth), or (None, 0) if the front is not far
        enough in."""
        ref = self.reference
        fronts = self._fronts(frame) if fronts is None else fronts
        if fronts is None:
            return None, 0.0
        _, _, front, ci = fronts
        if np.nanmean(front) - ref.y_impact < self.min_distance:
            return None, 0.0
        ncol = len(front)
        y = frame.pos[:, 1]
        upper = front[ci] - self.behind
        lower = ref.y_impact + self.wall_margin
        mask = ref.specimen & np.isfinite(upper) & (y < upper) & (y > lower)
        heights = np.clip(np.nan_to_num(front - self.behind - lower, nan=0.0), 0, None)
        area = heights.sum() * ref.width / ncol
        return mask, area

    def steady_region(self, frame, fronts=None):
        """Masks of the elements of ``frame`` in the steady state (per column, below the end
        of its rise) and of those with the cut on each element's own u_y, or (None, None)
        when the frame's mean front is not between ``steady_from`` and ``steady_until`` L."""
        ref = self.reference
        fronts = self._fronts(frame) if fronts is None else fronts
        if fronts is None:
            return None, None
        mean, yc, front, ci = fronts
        h = np.nanmean(front) - ref.y_impact
        if not (self.steady_from <= h <= self.steady_until * ref.length):
            return None, None
        u_end = self.steady_level * self.params.v
        # per column the highest cell below the front whose mean has reached u_end: the end
        # of the rise, scanning down from the front; its top edge (not above the front)
        below = yc[None, :] < front[:, None]
        done = below & (np.nan_to_num(mean, nan=-np.inf) >= u_end)
        idx = np.arange(len(yc))
        j = np.where(done, idx[None, :], -1).max(axis=1)
        end = np.where(j >= 0, yc[np.maximum(j, 0)] + 0.5 * self.bin_height, np.nan)
        end = np.minimum(end, front)
        y = frame.pos[:, 1]
        lower = ref.y_impact + self.wall_margin
        upper = end[ci]
        steady = ref.specimen & np.isfinite(upper) & (y < upper) & (y > lower)
        ahead = front[ci]
        each = (ref.specimen & np.isfinite(ahead) & (y < ahead) & (y > lower)
                & (frame.u[:, 1] >= u_end))
        return steady, each

    def _single_frame(self):
        self._record_time()
        frame = self.frame()
        try:
            press = frame.pressure()
            syy = frame.column("syy") if "syy" in frame.data else None
        except KeyError as err:
            self._missing = str(err).strip("'\"")
            return
        fronts = self._fronts(frame)
        if fronts is None:
            return
        i = self.frame_index
        steady, each = self.steady_region(frame, fronts)
        if steady is not None and steady.any():
            self._s_n[i] = steady.sum()
            self._s_p[i] = press[steady].mean()
            if syy is not None:
                self._s_syy[i] = -syy[steady].mean()
        if each is not None and each.any():
            self._e_n[i] = each.sum()
            if syy is not None:
                self._e_syy[i] = -syy[each].mean()
        mask, area = self.shocked_region(frame, fronts)
        if mask is None or not mask.any():
            return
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
        r.steady_stress_yy, r.steady_pressure, r.steady_count = (self._s_syy, self._s_p,
                                                                 self._s_n)
        r.steady_stress_yy_elementwise, r.steady_count_elementwise = self._e_syy, self._e_n
        used = np.isfinite(self._p)
        r.frames_used = np.nonzero(used)[0]
        r.available = self._missing is None
        r.reason = (f"{self._missing}: the dump has no stress columns (sxx syy or press)"
                    if self._missing else "")
        hug = self.params.hugoniot
        r.pressure_jump = hug.pressure(self.params.v)
        steady = self._s_n > 0
        r.frames_steady = np.nonzero(steady)[0]
        r.stress_yy_steady = (float(np.mean(self._s_syy[steady]))
                              if steady.any() and np.isfinite(self._s_syy[steady]).all()
                              else np.nan)
        r.stress_yy_steady_std = (float(np.std(self._s_syy[steady]))
                                  if np.isfinite(r.stress_yy_steady) else np.nan)
        r.pressure_steady = float(np.mean(self._s_p[steady])) if steady.any() else np.nan
        r.pressure_steady_std = float(np.std(self._s_p[steady])) if steady.any() else np.nan
        each = (self._e_n > 0) & steady
        r.stress_yy_steady_elementwise = (float(np.mean(self._e_syy[each])) if each.any()
                                          and np.isfinite(self._e_syy[each]).all()
                                          else np.nan)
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
        if r.available and not steady.any():
            r.reason = ((r.reason + "; ") if r.reason else "") + (
                f"no frame has the mean front between {self.steady_from:g} m and "
                f"{self.steady_until:g} L from the wall with a column past "
                f"{self.steady_level:g} v")
        elif r.available and not np.isfinite(r.stress_yy_steady):
            r.reason = "the dump has no syy column: no longitudinal stress"

    def summary(self, shock_speed=None, density=None):
        """The metrics (stress section of metrics.json). ``shock_speed``: the measured U_s
        (:class:`ShockFront`); ``density``: (fraction rho00/rho0, its source), default
        :func:`unloaded_density` of the run's parameters and first frame."""
        r = self.results
        p = self.params
        v = p.v
        fraction, source = (unloaded_density(p, self.reference) if density is None
                            else density)
        rho00 = fraction * p.rho0
        nsteady = self._s_n[self._s_n > 0]
        out = {"available": bool(r.available), "reason": r.reason,
               # the headline: the steady state (model.md §8, R1)
               "stress_yy_steady": r.stress_yy_steady,
               "stress_yy_steady_std": r.stress_yy_steady_std,
               "pressure_steady": r.pressure_steady,
               "pressure_steady_std": r.pressure_steady_std,
               "n_steady": int(nsteady.sum()),
               "n_steady_per_frame": float(nsteady.mean()) if len(nsteady) else 0.0,
               "frames_steady": int(len(r.frames_steady)),
               "steady_level": self.steady_level, "steady_from": self.steady_from,
               "steady_until": self.steady_until * self.reference.length,
               "stress_yy_steady_elementwise": r.stress_yy_steady_elementwise,
               "n_steady_elementwise": int(self._e_n[self._s_n > 0].sum()),
               "density_unloaded": fraction, "density_unloaded_source": source,
               "rho00": rho00,
               "pressure_jump": r.pressure_jump,
               # the former definition (secondary)
               "pressure": r.pressure_mean, "pressure_std": r.pressure_std,
               "stress_yy": r.stress_yy_mean, "up_behind": r.up_mean,
               "density_behind": r.density_mean,
               "frames_used": int(len(r.frames_used)), "behind": self.behind,
               "wall_margin": self.wall_margin}
        try:
            porous = porous_hugoniot(v, fraction, p.rho0, p.c0, p.s)
            out["porous_hugoniot_pressure"] = porous.pressure
            out["porous_hugoniot_shock_speed"] = porous.us
        except ValueError:
            out["porous_hugoniot_pressure"] = out["porous_hugoniot_shock_speed"] = None
        out["solid_speed_porous_density_pressure"] = bracket(v, fraction, p.rho0, p.c0, p.s)[
            "solid_speed_porous_density"]["pressure"]
        if shock_speed is not None and np.isfinite(shock_speed):
            out["shock_speed"] = float(shock_speed)
            out["stress_momentum_jump"] = rho00 * shock_speed * v
            out["pressure_momentum_jump"] = p.rho0 * shock_speed * (
                r.up_mean if np.isfinite(r.up_mean) else v)
        return out

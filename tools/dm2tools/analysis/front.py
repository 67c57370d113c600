"""The shock front across the width over time (R2) and the shock speed U_s.

Paper (Section IV, Fig. 6): at 14 ns after the 89 m/s impact "the wave front is nonuniform and
located somewhere between 35 to 45 μm from the impact end". Definition used
(lammps-pkg-dm2/doc/model.md §8, R2): the front is where the particle velocity, relative to the
specimen's initial motion, crosses half its jump, per column across the width.

Here: the specimen is cut into columns ``column_width`` wide (periodic x) and cells
``bin_height`` high from the impact end up; in each cell the mean of u_y = vy + v (0 ahead of the
front, ~v behind it, for the rigid-wall impact) is taken. Scanning each column from the
undisturbed side (the top) down, the front is the first crossing of u_half = v/2, placed by
linear interpolation between the centres of the last cell below u_half and the first cell at
or above it. Scanning from the undisturbed side makes the position insensitive to the
velocity fluctuations (vortices, dispersion) behind the front. A column's front counts only
while it is below the free surface of that column (the wave has not reached it).

Per frame: the mean front height above the impact end (the wall-specimen plane; positions are
the lab frame's, as in the paper's Fig. 6), its standard deviation across the columns
(roughness), its 5-95 % range. The front speed in the lab is the slope of a least-squares line
of the mean front height against time, over the frames where the front is between
``fit_start`` from the impact end and ``fit_margin`` below the free surface; the material
ahead of the front moves at -v, so the shock speed of the jump conditions (relative to that
material) is U_s = lab speed + v. The front meets the free surface, which comes down at v,
at t = (L - b) / U_s for the fit's intercept b.
"""

import warnings

import numpy as np

from .base import Dm2Analysis


def column_cells(ref, frame, column_width, bin_height, values, mask=None, y_top=None):
    """Cell means of ``values`` on a grid of columns x heights over the specimen.

    Returns ``(mean, count, y_centres)``: ``mean`` and ``count`` are (ncol, nrow) arrays
    (mean NaN where a cell is empty), ``y_centres`` the cell-centre heights (absolute y).
    Cells start at the impact end (``ref.y_impact``); the wall elements are left out.
    """
    ncol = max(1, int(round(ref.width / column_width)))
    y_top = ref.y_top + 10 * bin_height if y_top is None else y_top
    nrow = max(1, int(np.ceil((y_top - ref.y_impact) / bin_height)))
    sel = ref.specimen if mask is None else (ref.specimen & mask)
    x = frame.pos[sel, 0]
    y = frame.pos[sel, 1]
    ci = np.floor(ref.wrap_x(x) / ref.width * ncol).astype(np.int64) % ncol
    yi = np.floor((y - ref.y_impact) / bin_height).astype(np.int64)
    inside = (yi >= 0) & (yi < nrow)
    flat = ci[inside] * nrow + yi[inside]
    count = np.bincount(flat, minlength=ncol * nrow).reshape(ncol, nrow).astype(np.float64)
    total = np.bincount(flat, weights=np.asarray(values)[sel][inside],
                        minlength=ncol * nrow).reshape(ncol, nrow)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.where(count > 0, total / count, np.nan)
    y_centres = ref.y_impact + (np.arange(nrow) + 0.5) * bin_height
    return mean, count, y_centres


def column_fronts(mean, y_centres, level):
    """Front height per column: the first crossing of ``level`` scanning down from the top.

    ``mean`` (ncol, nrow) cell means (NaN = empty). Returns (ncol,) heights, NaN for a column
    whose cells are all below ``level`` (the wave has not entered it).
    """
    ncol, nrow = mean.shape
    above = np.nan_to_num(mean, nan=-np.inf) >= level
    idx = np.arange(nrow)
    j = np.where(above, idx, -1).max(axis=1)                 # highest cell >= level
    front = np.full(ncol, np.nan)
    ok = j >= 0
    cols = np.nonzero(ok)[0]
    jj = j[ok]
    dy = y_centres[1] - y_centres[0] if nrow > 1 else 1.0
    front[cols] = y_centres[jj] + 0.5 * dy                    # fallback: top edge of the cell
    # interpolate towards the next non-empty cell above (which is < level by construction)
    nxt = np.minimum(jj + 1, nrow - 1)
    u_j = mean[cols, jj]
    u_k = mean[cols, nxt]
    good = (nxt > jj) & np.isfinite(u_k) & (u_j > u_k)
    frac = np.where(good, (u_j - level) / np.where(good, u_j - u_k, 1.0), 0.5)
    front[cols] = np.where(good, y_centres[jj] + frac * dy, front[cols])
    return front


def column_tops(ref, frame, column_width):
    """Top of the specimen per column (highest element y), (ncol,)."""
    ncol = max(1, int(round(ref.width / column_width)))
    sel = ref.specimen
    ci = np.floor(ref.wrap_x(frame.pos[sel, 0]) / ref.width * ncol).astype(np.int64) % ncol
    top = np.full(ncol, -np.inf)
    np.maximum.at(top, ci, frame.pos[sel, 1])
    return top


def fit_line(t, y):
    """Least-squares line y = a t + b; returns (a, b, standard error of a)."""
    t = np.asarray(t, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    if len(t) < 2:
        return np.nan, np.nan, np.nan
    if len(t) == 2:
        a = (y[1] - y[0]) / (t[1] - t[0])
        return a, y[0] - a * t[0], np.nan
    (a, b), cov = np.polyfit(t, y, 1, cov=True)
    return a, b, float(np.sqrt(cov[0, 0]))


class ShockFront(Dm2Analysis):
    """Shock front per column across the width (R2) and the shock speed U_s.

    Parameters (beyond :class:`Dm2Analysis`'s)
    ----------
    column_width : float
        width of the columns, m (default 2e-6: two elements).
    bin_height : float
        height of the cells along y, m (default 1e-6).
    level : float
        fraction of the jump at which the front is placed (default 0.5: the paper's definition).
    jump : float
        the particle-velocity jump, m/s (default v: the rigid wall brings the specimen to rest).
    fit_start, fit_margin : float
        the U_s fit uses frames with the mean front more than ``fit_start`` from the wall and
        more than ``fit_margin`` below the free surface (defaults 5e-6 and 5e-6 m).
    time_of_interest : float
        time after impact (s) at which the front's spread is reported (default 14e-9: Fig. 6).

    Results
    -------
    time (F,), fronts (F, ncol) front height above the impact end per column (NaN where not
    defined),
    mean_position, roughness (std over columns), p05, p95 (F,), inside (F,) bool: the front is
    in the specimen; profile (F, nrow) width-averaged u_y for the x-t diagram, profile_y (nrow,);
    front_speed (lab frame), shock_speed (U_s = front_speed + v, relative to the material
    ahead), shock_speed_err, t0 (the fit's time at zero height), t_arrival (at the free
    surface), fit_frames; t0_start (the zero-height time of a fit over the first
    start_height of the path only: when the front left the wall), column_start (per column,
    the first dump time at which its front is above the first cell: when the column met the
    wall, to the dump interval);
    at_time: dict of the front at time_of_interest.
    """

    def __init__(self, atoms, params, reference=None, column_width=2e-6, bin_height=1e-6,
                 level=0.5, jump=None, fit_start=5e-6, fit_margin=5e-6,
                 time_of_interest=14e-9, start_height=15e-6, **kwargs):
        super().__init__(atoms, params, reference, **kwargs)
        self.column_width = column_width
        self.bin_height = bin_height
        self.level = level
        self.jump = params.v if jump is None else jump
        self.fit_start = fit_start
        self.fit_margin = fit_margin
        self.time_of_interest = time_of_interest
        self.start_height = start_height

    def _prepare(self):
        super()._prepare()
        ref = self.reference
        self.ncol = max(1, int(round(ref.width / self.column_width)))
        self._fronts = np.full((self.n_frames, self.ncol), np.nan)
        self._tops = np.full((self.n_frames, self.ncol), np.nan)
        self._profiles = []

    def _single_frame(self):
        self._record_time()
        frame = self.frame()
        ref = self.reference
        mean, count, yc = column_cells(ref, frame, self.column_width, self.bin_height,
                                       frame.u[:, 1])
        front = column_fronts(mean, yc, self.level * self.jump)
        top = column_tops(ref, frame, self.column_width)
        valid = front < top - 2 * self.bin_height
        self._fronts[self.frame_index] = np.where(valid, front - ref.y_impact, np.nan)
        self._tops[self.frame_index] = top - ref.y_impact
        n = count.sum(axis=0)
        prof = np.where(n > 0, np.nansum(mean * count, axis=0) / np.maximum(n, 1), np.nan)
        self._profiles.append(prof)
        self._profile_y = yc - ref.y_impact

    def _conclude(self):
        r = self.results
        r.time = self._time
        r.fronts = self._fronts
        r.tops = self._tops
        nvalid = np.isfinite(self._fronts).sum(axis=1)
        r.inside = nvalid >= 0.9 * self.ncol
        with warnings.catch_warnings():       # all-NaN rows (front not in the specimen)
            warnings.simplefilter("ignore", RuntimeWarning)
            f = self._fronts
            r.mean_position = np.where(r.inside, np.nanmean(f, axis=1), np.nan)
            r.roughness = np.where(r.inside, np.nanstd(f, axis=1), np.nan)
            r.p05 = np.where(r.inside, np.nanpercentile(f, 5, axis=1), np.nan)
            r.p95 = np.where(r.inside, np.nanpercentile(f, 95, axis=1), np.nan)
            r.min = np.where(r.inside, np.nanmin(f, axis=1), np.nan)
            r.max = np.where(r.inside, np.nanmax(f, axis=1), np.nan)
        nrow = max(len(p) for p in self._profiles) if self._profiles else 0
        r.profile = np.full((self.n_frames, nrow), np.nan)
        for i, p in enumerate(self._profiles):
            r.profile[i, :len(p)] = p
        r.profile_y = getattr(self, "_profile_y", np.zeros(0))
        length = self.reference.length
        fit = (r.inside & (r.mean_position > self.fit_start)
               & (r.mean_position < length - self.fit_margin))
        r.fit_frames = np.nonzero(fit)[0]
        a, b, err = fit_line(r.time[fit], r.mean_position[fit])
        r.front_speed, r.shock_speed_err = a, err
        r.shock_speed = a + self.params.v
        r.t0 = -b / a if np.isfinite(a) and a != 0 else np.nan
        r.t_arrival = (length - b) / r.shock_speed if np.isfinite(a) and a > 0 else np.nan
        # when the front leaves the wall: the intercept of a fit over its first start_height
        # only (the whole path's fit extrapolates a front that slows down as it runs), and per
        # column the first frame in which its front is above the first cell
        early = r.inside & (r.mean_position > 0.0) & (r.mean_position <= self.start_height)
        ae, be, _ = fit_line(r.time[early], r.mean_position[early]) if early.sum() >= 3 else (
            np.nan, np.nan, np.nan)
        r.t0_start = -be / ae if np.isfinite(ae) and ae != 0 else np.nan
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            started = np.nan_to_num(self._fronts, nan=-1.0) >= self.bin_height
        first = np.where(started.any(axis=0), started.argmax(axis=0), -1)
        r.column_start = np.where(first >= 0, r.time[np.maximum(first, 0)], np.nan)
        r.at_time = self.front_at(self.time_of_interest)

    def front_at(self, time):
        """The front's statistics at the frame nearest ``time`` (None if none is near)."""
        r = self.results
        if not len(r.time):
            return None
        i = int(np.nanargmin(np.abs(r.time - time)))
        if abs(r.time[i] - time) > self.params.frame_interval * 0.51 + 1e-15 or not r.inside[i]:
            return None
        return {"frame": i, "time": float(r.time[i]), "mean": float(r.mean_position[i]),
                "std": float(r.roughness[i]), "p05": float(r.p05[i]), "p95": float(r.p95[i]),
                "min": float(r.min[i]), "max": float(r.max[i])}

    def position_at(self, time):
        """Mean front height above the impact end at ``time`` from the fit (m)."""
        r = self.results
        return r.front_speed * (np.asarray(time) - r.t0)

    def summary(self):
        r = self.results
        hug = self.params.hugoniot
        out = {
            "shock_speed": r.shock_speed, "shock_speed_err": r.shock_speed_err,
            "front_speed": r.front_speed,
            "shock_speed_jump": hug.shock_speed(self.jump), "t0": r.t0,
            "t_arrival": r.t_arrival, "fit_frames": int(len(r.fit_frames)),
            "t0_start": r.t0_start, "start_height": self.start_height,
            "column_start_max": float(np.nanmax(r.column_start))
            if np.isfinite(r.column_start).any() else np.nan,
            "column_start_mean": float(np.nanmean(r.column_start))
            if np.isfinite(r.column_start).any() else np.nan,
            "column_width": self.column_width, "bin_height": self.bin_height,
            "specimen_length": self.reference.length, "specimen_width": self.reference.width,
        }
        if r.at_time:
            out["at_time"] = r.at_time
        return out

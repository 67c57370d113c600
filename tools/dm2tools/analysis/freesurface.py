"""Free-surface velocity of each surface grain and its dispersion (R5-R8).

Paper (Section IV, Fig. 10): in Mescheryakov's experiment the particle-velocity dispersion
measured at the back free surface, du_FS (= 2 du_p), "was the largest at the median point of
the rising shock front"; in the simulation "the particle velocity dispersions were evaluated
when the average back free surface velocity reached half of the impact velocity" (of the
experiment, i.e. u_FS = v relative to the initial motion: half of its 2v rise). Because the
interferometer resolves 3-5 um, "the velocities are averaged over grains that are located at
the free surface". Paper: du_FS = 13.5 m/s at 89 m/s, 44.6 m/s at 250 m/s; du_p/u_p = 0.076,
0.083, 0.089 at 89, 175, 250 m/s; the largest dispersion at 40.8 ns (89) and 33.5 ns (250).

Definitions used (lammps-pkg-dm2/doc/model.md §8, R5-R8):

* u_FS of a grain = mean y-velocity, relative to the initial motion (vy + v), of its elements
  that start at the free surface (:class:`FreeSurfaceVelocity` from the dump, or the deck's
  chunk averages in ``fs_grains.txt``, :func:`from_grain_histories`);
* the mean free-surface velocity = mean over the surface grains; du_FS(t) = standard deviation
  over the grains (ddof = 1);
* median point: the first time the mean crosses ``level`` (default v, half of the 2v rise),
  interpolated linearly between samples; du_FS there, from the grains' velocities interpolated
  to that time; du_p = du_FS / 2 and du_p / u_p with u_p = v;
* time of the largest dispersion: the maximum of du_FS(t) during the rise (between the first
  crossings of 10 % and 90 % of 2v; to the end of the run if 90 % is never reached);
* the sampling error of du_FS, a standard deviation s over the n grains with a velocity at the
  median point: s / sqrt(2 (n - 1)), the first-order standard error of a sample standard
  deviation of a normal population (:func:`std_standard_error`), carried to du_p / u_p and to
  R9's Re; beside it a bootstrap over the grains (:func:`bootstrap_std_error`, 2000 resamples,
  a fixed seed), a check. R5, R6, R7 and R9 all restate this one measurement (model.md §8).
"""

import math
from dataclasses import dataclass

import numpy as np

from ..hugoniot import grain_reynolds
from .base import Dm2Analysis, grains_of


def first_crossing(t, y, level):
    """First time ``y`` reaches ``level`` going up, linearly interpolated (NaN if never)."""
    y = np.asarray(y, dtype=np.float64)
    ok = np.isfinite(y)
    t, y = np.asarray(t)[ok], y[ok]
    above = np.nonzero(y >= level)[0]
    if not len(above):
        return np.nan
    k = above[0]
    if k == 0:
        return float(t[0])
    return float(t[k - 1] + (level - y[k - 1]) / (y[k] - y[k - 1]) * (t[k] - t[k - 1]))


#: the bootstrap of du_FS's sampling error: resamples and seed (fixed: the metrics reproduce)
BOOTSTRAP_RESAMPLES = 2000
BOOTSTRAP_SEED = 20260101


def std_standard_error(s, n):
    """Standard error of a sample standard deviation ``s`` (ddof 1) of ``n`` values of a normal
    population, to first order: s / sqrt(2 (n - 1)) (NaN for n < 2)."""
    return s / math.sqrt(2.0 * (n - 1)) if n >= 2 and np.isfinite(s) else np.nan


def bootstrap_std_error(values, resamples=BOOTSTRAP_RESAMPLES, seed=BOOTSTRAP_SEED):
    """Bootstrap standard error of the standard deviation (ddof 1) of ``values`` (NaN left
    out): the standard deviation of the resamples' standard deviations (resampled with
    replacement, ``resamples`` times, numpy's default generator with ``seed``). NaN for fewer
    than 2 values."""
    x = np.asarray(values, dtype=np.float64)
    x = x[np.isfinite(x)]
    if len(x) < 2:
        return np.nan
    rng = np.random.default_rng(seed)
    draws = x[rng.integers(0, len(x), size=(resamples, len(x)))]
    return float(np.std(np.std(draws, axis=1, ddof=1), ddof=1))


def interpolate_rows(t, values, at):
    """``values`` (T, G) interpolated linearly in time to ``at`` (G,)."""
    k = int(np.clip(np.searchsorted(t, at), 1, len(t) - 1))
    w = (at - t[k - 1]) / (t[k] - t[k - 1])
    return (1 - w) * values[k - 1] + w * values[k]


@dataclass
class SurfaceDispersion:
    """The free-surface dispersion metrics of one run (see the module docstring)."""

    time: np.ndarray          # (T,) s after impact
    grains: np.ndarray        # (G,) grain ids
    u: np.ndarray             # (T, G) grain free-surface velocity, relative to initial motion
    mean: np.ndarray          # (T,)
    std: np.ndarray           # (T,)
    v: float
    level: float
    t_median: float
    du_fs: float              # at the median point
    deviations: np.ndarray    # (G,) each grain's u_FS minus the mean, at the median point
    t_max: float
    du_fs_max: float
    source: str
    grain_x: np.ndarray = None

    @property
    def du_p(self):
        return 0.5 * self.du_fs

    @property
    def ratio(self):
        return self.du_p / self.v

    @property
    def n_median(self):
        """The grains with a velocity at the median point (those du_FS is taken over)."""
        return int(np.isfinite(self.deviations).sum())

    @property
    def du_fs_se(self):
        """Sampling error of du_FS over its n grains: du_FS / sqrt(2 (n - 1))."""
        return std_standard_error(self.du_fs, self.n_median)

    def summary(self):
        se = self.du_fs_se
        return {"source": self.source, "n_grains": int(len(self.grains)),
                "level": self.level, "t_median": self.t_median, "du_fs": self.du_fs,
                "du_p": self.du_p, "du_p_over_up": self.ratio, "t_max_dispersion": self.t_max,
                "du_fs_max": self.du_fs_max,
                "u_fs_final": float(np.nanmean(self.mean[-max(1, len(self.mean) // 10):])),
                # the sampling error of du_FS (model.md §8, R5-R9)
                "n_median": self.n_median, "du_fs_se": se,
                "du_fs_rse": se / self.du_fs if self.du_fs else np.nan,
                "du_fs_se_bootstrap": bootstrap_std_error(self.deviations),
                "du_p_over_up_se": 0.5 * se / self.v}


def surface_dispersion(time, u, v, grains=None, level=None, source="", grain_x=None):
    """Dispersion of the grains' free-surface velocities ``u`` (T, G) at the median point.

    ``u`` relative to the initial motion (0 before the wave arrives, ~2v after). ``level``
    defaults to v (half of the ideal rise 2v). Returns a :class:`SurfaceDispersion`.
    """
    time = np.asarray(time, dtype=np.float64)
    u = np.asarray(u, dtype=np.float64)
    level = v if level is None else level
    n = np.isfinite(u).sum(axis=1)
    with np.errstate(invalid="ignore"):
        mean = np.where(n > 0, np.nansum(u, axis=1) / np.maximum(n, 1), np.nan)
        dev2 = np.nansum((u - mean[:, None]) ** 2, axis=1)
        std = np.where(n > 1, np.sqrt(dev2 / np.maximum(n - 1, 1)), np.nan)
    t_med = first_crossing(time, mean, level)
    if np.isfinite(t_med) and len(time) > 1:
        at = interpolate_rows(time, u, t_med)
        du = float(np.nanstd(at, ddof=1)) if np.isfinite(at).sum() > 1 else np.nan
        deviations = at - np.nanmean(at)
    else:
        du, deviations = np.nan, np.full(u.shape[1], np.nan)
    t10 = first_crossing(time, mean, 0.1 * 2 * v)
    t90 = first_crossing(time, mean, 0.9 * 2 * v)
    window = np.isfinite(std) & (time >= (t10 if np.isfinite(t10) else np.inf))
    if np.isfinite(t90):
        window &= time <= t90
    if window.any():
        k = np.nonzero(window)[0][np.argmax(std[window])]
        t_max, du_max = float(time[k]), float(std[k])
    else:
        t_max, du_max = np.nan, np.nan
    grains = np.arange(u.shape[1]) if grains is None else np.asarray(grains)
    return SurfaceDispersion(time, grains, u, mean, std, v, level, t_med, du, deviations,
                             t_max, du_max, source, grain_x)


def from_grain_histories(histories, params, level=None):
    """:class:`SurfaceDispersion` from ``fs_grains.txt`` (:func:`~dm2tools.rundir.read_fs_grains`).

    Its values are the grains' mean lab-frame vy; u = vy + v.
    """
    time = histories.steps * params.dt - params.impact_time
    return surface_dispersion(time, histories.values + params.v, params.v, histories.grains,
                              level, source="fs_grains.txt")


class FreeSurfaceVelocity(Dm2Analysis):
    """Free-surface velocity of each surface grain over time, from the dump (R5-R8).

    The surface elements are those of ``reference.surface`` (within one element of the top of
    their column in the first frame); grains with fewer than ``min_elements`` of them are left
    out. Per frame, each grain's u_FS is the mean of vy + v over its surface elements.

    Results
    -------
    time (F,), grains (G,), grain_x (G,) mean initial x of the grain's surface elements,
    n_elements (G,), u (F, G); dispersion: the :class:`SurfaceDispersion`.
    """

    def __init__(self, atoms, params, reference=None, min_elements=3, level=None, **kwargs):
        super().__init__(atoms, params, reference, **kwargs)
        self.min_elements = min_elements
        self.level = level

    def _prepare(self):
        super()._prepare()
        ref = self.reference
        surf = np.nonzero(ref.surface)[0]
        self._idx, self._g, grains, counts = grains_of(ref.mol, surf, self.min_elements)
        self._ng = len(grains)
        self.results.grains = grains
        self.results.n_elements = counts
        # mean x per grain on the circle (periodic width)
        ang = 2 * np.pi * ref.wrap_x(ref.pos0[self._idx, 0]) / ref.width
        c = np.bincount(self._g, np.cos(ang), self._ng)
        s = np.bincount(self._g, np.sin(ang), self._ng)
        self.results.grain_x = np.mod(np.arctan2(s, c), 2 * np.pi) / (2 * np.pi) * ref.width
        self._u = np.full((self.n_frames, self._ng), np.nan)

    def _single_frame(self):
        self._record_time()
        uy = self.frame().u[self._idx, 1]
        total = np.bincount(self._g, uy, self._ng)
        self._u[self.frame_index] = total / self.results.n_elements

    def _conclude(self):
        r = self.results
        r.time = self._time
        r.u = self._u
        r.dispersion = surface_dispersion(r.time, r.u, self.params.v, r.grains, self.level,
                                          source="dump", grain_x=r.grain_x)

    def summary(self):
        return self.results.dispersion.summary()


def reynolds_summary(dispersion, params, reference):
    """R9, the grain Reynolds number of the free-surface dispersion (Eq. 19), for metrics.json:
    the jump-condition density, the run's eta (else Grady's k/p^2), the grain diameter of
    run.json (else the paper's 12 um) and the mean grain's measured diameter; None without a
    dispersion at the median point."""
    if dispersion is None or not np.isfinite(dispersion.du_p):
        return None
    p = params
    hug = p.hugoniot
    eta = p.eta if p.eta else hug.grady_viscosity(hug.pressure(p.v))
    rho = hug.density(p.v)
    dg = p.grain_diameter or p.PAPER_GRAIN_DIAMETER
    out = {"rho": rho, "eta": eta, "eta_source": "run.json" if p.eta else "Grady k/p^2",
           "grain_diameter": dg, "du_p": dispersion.du_p,
           "grain_diameter_source": ("run.json" if p.grain_diameter
                                     else "the paper's 12 um (run.json has none)"),
           "re": grain_reynolds(rho, dg, dispersion.du_p, eta)}
    # Re is proportional to du_p: its sampling error is du_FS's relative one
    out["re_se"] = (out["re"] * dispersion.du_fs_se / dispersion.du_fs
                    if dispersion.du_fs else np.nan)
    ref = reference
    if ref.specimen.any():
        n_per_grain = np.bincount(np.unique(ref.mol[ref.specimen], return_inverse=True)[1])
        area = n_per_grain.mean() * p.mass / p.rho0          # per metre of depth
        out["grain_diameter_measured"] = math.sqrt(4 * area / math.pi)
    return out

"""Particle-velocity distributions inside grains and their relaxation to a Maxwellian (R10).

Paper (Section IV, Fig. 11): "the distribution functions of longitudinal particle velocity for
the case of 89 m/s at three different locations identified as A, B, and C": "within the rising
shock front, immediately behind it, and a certain distance away from the front". "The
distribution evolves from a Poisson-type distribution to a more normal Maxwellian
distribution"; "If the location of grain C is used to estimate the characteristic relaxation
time τ for the distribution, then τ can be estimated by l/U_s , where l is the longitudinal
distance between the centers of grain A and C. The value estimated is 11.5 ns." It also notes
"The appearance of multi-peaks in the distribution functions". Definition, and its reasons:
lammps-pkg-dm2/doc/model.md §8, R10.

Here, for every grain and frame (numpy over all grains at once, from per-grain sums):

1. **The grain's own flow removed** (:func:`grain_affine_residual`): the least-squares affine
   velocity field u = u0 + G (x - x_mean) over the grain's element positions (x unwrapped
   across the periodic edges to the grain's first element), fitted to both components (u0 the
   grain's mean velocity, G its 2x2 velocity gradient: strain and rotation); each element's
   velocity less that field. Least squares fits G's rows separately: the u_y residual depends
   on vy alone, and vx gives G's other row.
2. **The test**: the number of elements n, the mean and standard deviation of the
   longitudinal particle velocity u_y = vy + v, and, of the u_y residual, the standard
   deviation, skewness g1 and excess kurtosis g2 and D'Agostino and Pearson's omnibus
   statistic K^2 = Z(g1)^2 + Z(g2)^2 (D'Agostino, Belanger & D'Agostino, Am. Stat. 44, 316
   (1990); the same as ``scipy.stats.normaltest``), with its p-value from chi^2 with 2 degrees
   of freedom. A grain's distribution is "Maxwellian" (a 1D Maxwellian is a Gaussian) when p
   >= ``alpha`` (default 0.05). The former criterion, the same test of the raw u_y (its flow
   left in), is kept beside it (``p_raw``, ``relaxation_length_raw``). The grain's distance
   behind the front is the mean front height (:mod:`.front`) minus its centroid height.

Relaxation: pooling the grains of all frames in which the front is inside the specimen, in bins
of distance behind the front (``bin_width``, default 6 um = half a grain), the fraction of
non-Maxwellian grains falls from ~1 at the front to the false-alarm rate ``alpha`` far behind.
The relaxation length l is where that fraction falls through ``max_fraction`` (default 0.2),
interpolated linearly between the centres of the last bin above it and the first bin from which
on (that bin and the next) it stays at or below it; tau = l / U_s. Grains A, B,
C of the figure at ``time`` are those whose centroids are nearest 0, l/2 and l behind the front
(0, one and three grain diameters if l is undefined).
"""

import numpy as np
from scipy import stats

from .base import Dm2Analysis, grains_of, snapshot_time
from .front import column_cells, column_fronts, column_tops


def grain_moments(group, values, ngroups):
    """Per-group n, mean, std (ddof 0), skewness g1 and excess kurtosis g2 (biased estimators,
    as scipy.stats.skew / kurtosis), from sums of powers; ``group`` (N,) in 0..ngroups-1."""
    n = np.bincount(group, minlength=ngroups).astype(np.float64)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.bincount(group, values, ngroups) / n
        d = values - mean[group]
        m2 = np.bincount(group, d * d, ngroups) / n
        m3 = np.bincount(group, d ** 3, ngroups) / n
        m4 = np.bincount(group, d ** 4, ngroups) / n
        g1 = m3 / m2 ** 1.5
        g2 = m4 / (m2 * m2) - 3.0
    return n, mean, np.sqrt(m2), g1, g2


def grain_affine_residual(group, pos, vel, ngroups, width, first=None):
    """Each element's velocity less its grain's least-squares affine velocity field.

    ``group`` (N,) grain index 0..ngroups-1, ``pos`` (N, 2) positions, ``vel`` (N, 2)
    velocities (any frame). Per grain the field u = u0 + G (x - x_mean) minimises the sum over
    its elements of |u - vel|^2 (both components; G a general 2x2 matrix, its rows fitted
    separately); x is unwrapped across the periodic width ``width`` to the position of the
    grain's first element (``first`` (ngroups,) the index of one element of each grain;
    default the first in ``group``). Returns (residual (N, 2), G (ngroups, 2, 2)); NaN for a
    grain whose elements are collinear (or fewer than 3).
    """
    group = np.asarray(group)
    if first is None:
        _, first = np.unique(group, return_index=True)
    x = np.mod(pos[:, 0] - pos[first, 0][group] + 0.5 * width, width) - 0.5 * width
    y = pos[:, 1]
    n = np.bincount(group, minlength=ngroups).astype(np.float64)
    with np.errstate(invalid="ignore", divide="ignore"):
        xm = np.bincount(group, x, ngroups) / n
        ym = np.bincount(group, y, ngroups) / n
        xc, yc = x - xm[group], y - ym[group]
        sxx = np.bincount(group, xc * xc, ngroups)
        sxy = np.bincount(group, xc * yc, ngroups)
        syy = np.bincount(group, yc * yc, ngroups)
        det = sxx * syy - sxy * sxy
        bad = ~(det > 1e-12 * (sxx + syy) ** 2)             # collinear (or one element)
        det = np.where(bad, np.nan, det)
        res = np.empty_like(vel, dtype=np.float64)
        G = np.empty((ngroups, 2, 2))
        for c in range(2):
            u = vel[:, c]
            um = np.bincount(group, u, ngroups) / n
            sxu = np.bincount(group, xc * u, ngroups)
            syu = np.bincount(group, yc * u, ngroups)
            gx = (sxu * syy - syu * sxy) / det              # du_c/dx
            gy = (syu * sxx - sxu * sxy) / det              # du_c/dy
            G[:, c, 0], G[:, c, 1] = gx, gy
            res[:, c] = u - um[group] - gx[group] * xc - gy[group] * yc
    return res, G


def normality_k2(n, g1, g2):
    """D'Agostino-Pearson K^2 and its p-value for samples of sizes ``n`` (arrays).

    Z(g1) from D'Agostino's transformation of the skewness, Z(g2) from Anscombe and Glynn's of
    the kurtosis, exactly as scipy.stats.skewtest and kurtosistest (valid for n >= 8; the
    kurtosis test wants n >= 20). NaN where n < 8.
    """
    n = np.asarray(n, dtype=np.float64)
    with np.errstate(invalid="ignore", divide="ignore"):
        # skewness
        y = g1 * np.sqrt(((n + 1) * (n + 3)) / (6.0 * (n - 2)))
        beta2 = (3.0 * (n * n + 27 * n - 70) * (n + 1) * (n + 3)
                 / ((n - 2.0) * (n + 5) * (n + 7) * (n + 9)))
        w2 = -1 + np.sqrt(2 * (beta2 - 1))
        delta = 1 / np.sqrt(0.5 * np.log(w2))
        alpha = np.sqrt(2.0 / (w2 - 1))
        y = np.where(y == 0, 1, y)
        z1 = delta * np.log(y / alpha + np.sqrt((y / alpha) ** 2 + 1))
        # kurtosis
        b2 = g2 + 3.0
        e = 3.0 * (n - 1) / (n + 1)
        var = 24.0 * n * (n - 2) * (n - 3) / ((n + 1) * (n + 1.) * (n + 3) * (n + 5))
        x = (b2 - e) / np.sqrt(var)
        sqrtbeta1 = (6.0 * (n * n - 5 * n + 2) / ((n + 7) * (n + 9))
                     * np.sqrt((6.0 * (n + 3) * (n + 5)) / (n * (n - 2) * (n - 3))))
        a = 6.0 + 8.0 / sqrtbeta1 * (2.0 / sqrtbeta1 + np.sqrt(1 + 4.0 / (sqrtbeta1 ** 2)))
        term1 = 1 - 2 / (9.0 * a)
        denom = 1 + x * np.sqrt(2 / (a - 4.0))
        term2 = np.sign(denom) * np.where(denom == 0.0, np.nan,
                                          np.cbrt((1 - 2.0 / a) / np.abs(denom)))
        z2 = (term1 - term2) / np.sqrt(2 / (9.0 * a))
        k2 = z1 * z1 + z2 * z2
    k2 = np.where(n >= 8, k2, np.nan)
    return k2, stats.chi2.sf(k2, 2)


def relaxation_length(distance, maxwellian, bin_width, max_fraction=0.2, min_count=3):
    """Relaxation length from pooled grains (see the module docstring).

    ``distance`` behind the front (m) and ``maxwellian`` (bool) per grain sample. Returns
    (l, bin_centres, fraction_non_maxwellian, counts); l is NaN if the fraction never drops.
    """
    distance = np.asarray(distance)
    keep = np.isfinite(distance) & (distance >= -bin_width)
    if not keep.any():
        return np.nan, np.zeros(0), np.zeros(0), np.zeros(0, int)
    k = np.floor(distance[keep] / bin_width).astype(np.int64) + 1     # bin 0 = [-w, 0)
    nb = k.max() + 1
    counts = np.bincount(k, minlength=nb)
    bad = np.bincount(k, (~np.asarray(maxwellian)[keep]).astype(np.float64), nb)
    with np.errstate(invalid="ignore", divide="ignore"):
        frac = np.where(counts >= min_count, bad / np.maximum(counts, 1), np.nan)
    centres = (np.arange(nb) - 1 + 0.5) * bin_width
    ok = np.nan_to_num(frac, nan=1.0) <= max_fraction
    length = np.nan
    for b in range(1, nb):
        nxt = ok[b + 1] if b + 1 < nb else True
        if ok[b] and nxt and centres[b] > 0:
            length = centres[b]
            prev = frac[b - 1]
            if np.isfinite(prev) and prev > max_fraction and centres[b - 1] >= 0:
                # where the fraction falls through max_fraction, between the two bin centres
                w = (prev - max_fraction) / (prev - frac[b])
                length = centres[b - 1] + w * bin_width
            break
    return length, centres, frac, counts


class GrainVelocityDistributions(Dm2Analysis):
    """Longitudinal particle-velocity distributions in every grain over time (R10).

    Parameters (beyond :class:`Dm2Analysis`'s)
    ----------
    min_elements : int
        grains with fewer elements are left out (default 20: the kurtosis test's minimum).
    alpha : float
        significance of the normality test (default 0.05).
    bin_width, max_fraction : float
        of the relaxation length (defaults 6e-6 m and 0.2).
    time : float
        time after impact (s) of the three-grain figure (default 14 ns below 170 m/s, 18 ns
        above).
    column_width, bin_height : float
        of the front (as :class:`ShockFront`).
    grains : sequence of 3 ints, optional
        molecule ids of the grains A, B, C to show (default: chosen by their distance behind
        the front, see the module docstring).

    Results
    -------
    time (F,), grains (G,), front (F,) mean front height above the wall (NaN when not inside);
    per (F, G): n, mean and std of u_y; skew, kurtosis, k2, p, residual_std of the u_y
    residual (the grain's affine flow removed: :func:`grain_affine_residual`), p_raw (the test
    of u_y itself), centroid (height above the wall), distance (behind the front), maxwellian,
    maxwellian_raw; relaxation_length, relaxation_bins, relaxation_fraction,
    relaxation_counts, and relaxation_length_raw, relaxation_bins_raw,
    relaxation_fraction_raw of the raw test; figure_frame: the frame of grains A, B, C (the
    one nearest ``time`` if the front is inside the specimen then, else the last one where it
    is); selected: dict name -> (frame, grain index) of grains A, B, C; samples,
    residual_samples: dict name -> the u_y of their elements, and its residual.
    """

    def __init__(self, atoms, params, reference=None, min_elements=20, alpha=0.05,
                 bin_width=6e-6, max_fraction=0.2, time=None, column_width=2e-6,
                 bin_height=1e-6, grains=None, **kwargs):
        super().__init__(atoms, params, reference, **kwargs)
        self.chosen = list(grains) if grains is not None else None
        if self.chosen is not None and len(self.chosen) != 3:
            raise ValueError(f"grains: three molecule ids (A, B, C), not {self.chosen}")
        self.min_elements = min_elements
        self.alpha = alpha
        self.bin_width = bin_width
        self.max_fraction = max_fraction
        self.time = time if time is not None else snapshot_time(params.v)
        self.column_width = column_width
        self.bin_height = bin_height

    def _prepare(self):
        super()._prepare()
        ref = self.reference
        sel = np.nonzero(ref.specimen)[0]
        self._idx, self._g, grains, counts = grains_of(ref.mol, sel, self.min_elements)
        self._ng = len(grains)
        self._first = np.unique(self._g, return_index=True)[1]
        self.results.grains = grains
        shape = (self.n_frames, self._ng)
        self._arr = {k: np.full(shape, np.nan) for k in
                     ("n", "mean", "std", "skew", "kurtosis", "k2", "p", "p_raw",
                      "residual_std", "centroid")}
        self._front = np.full(self.n_frames, np.nan)
        self._uy = []
        self._res = []

    def _single_frame(self):
        self._record_time()
        frame = self.frame()
        ref = self.reference
        i = self.frame_index
        uy = frame.u[self._idx, 1]
        n, mean, std, g1r, g2r = grain_moments(self._g, uy, self._ng)
        _, p_raw = normality_k2(n, g1r, g2r)
        # the test of the u_y left when the grain's own affine flow is removed (model.md §8)
        res, _ = grain_affine_residual(self._g, frame.pos[self._idx], frame.u[self._idx],
                                       self._ng, ref.width, self._first)
        _, _, rstd, g1, g2 = grain_moments(self._g, res[:, 1], self._ng)
        k2, p = normality_k2(n, g1, g2)
        cy = np.bincount(self._g, frame.pos[self._idx, 1], self._ng) / n - ref.y_impact
        for key, val in zip(("n", "mean", "std", "skew", "kurtosis", "k2", "p", "p_raw",
                             "residual_std", "centroid"),
                            (n, mean, std, g1, g2, k2, p, p_raw, rstd, cy)):
            self._arr[key][i] = val
        cells, _, yc = column_cells(ref, frame, self.column_width, self.bin_height,
                                    frame.u[:, 1])
        front = column_fronts(cells, yc, 0.5 * self.params.v)
        top = column_tops(ref, frame, self.column_width)
        front = np.where(front < top - 2 * self.bin_height, front, np.nan)
        if np.isfinite(front).sum() >= 0.9 * len(front):
            self._front[i] = np.nanmean(front) - ref.y_impact
        self._uy.append(uy.astype(np.float32))
        self._res.append(res[:, 1].astype(np.float32))

    def _conclude(self):
        r = self.results
        r.time = self._time
        for key, val in self._arr.items():
            setattr(r, key, val)
        r.front = self._front
        r.distance = self._front[:, None] - r.centroid
        r.maxwellian = r.p >= self.alpha
        r.maxwellian_raw = r.p_raw >= self.alpha
        inside = np.isfinite(self._front)
        d = r.distance[inside].ravel()
        m = r.maxwellian[inside].ravel()
        valid = np.isfinite(r.p[inside].ravel())
        (r.relaxation_length, r.relaxation_bins, r.relaxation_fraction,
         r.relaxation_counts) = relaxation_length(d[valid], m[valid], self.bin_width,
                                                  self.max_fraction)
        # the former criterion (the raw u_y), beside it
        valid = np.isfinite(r.p_raw[inside].ravel())
        (r.relaxation_length_raw, r.relaxation_bins_raw, r.relaxation_fraction_raw,
         _) = relaxation_length(d[valid], r.maxwellian_raw[inside].ravel()[valid],
                                self.bin_width, self.max_fraction)
        r.selected, r.samples, r.residual_samples = {}, {}, {}
        r.figure_frame = self._figure_frame(inside)
        if r.figure_frame is not None:
            i = r.figure_frame
            uy = self._uy[i].astype(np.float64)
            res = self._res[i].astype(np.float64)
            length = r.relaxation_length
            gd = self.params.grain_diameter or self.params.PAPER_GRAIN_DIAMETER
            targets = ({"A": 0.0, "B": 0.5 * length, "C": length} if np.isfinite(length)
                       else {"A": 0.0, "B": gd, "C": 3 * gd})
            dist = r.distance[i]
            for n, (name, target) in enumerate(targets.items()):
                if self.chosen is not None:
                    hit = np.nonzero(r.grains == self.chosen[n])[0]
                    if not len(hit):
                        raise ValueError(f"grain {self.chosen[n]} is not among the grains with "
                                         f"at least {self.min_elements} elements")
                    k = int(hit[0])
                elif not np.isfinite(dist).any():
                    break
                else:
                    k = int(np.nanargmin(np.abs(dist - target)))
                r.selected[name] = (i, k)
                r.samples[name] = uy[self._g == k]
                r.residual_samples[name] = res[self._g == k]

    def _figure_frame(self, inside):
        """The frame nearest ``time`` if the front is inside then, else the last one with the
        front inside (None if there is none)."""
        if not inside.any():
            return None
        i = int(np.nanargmin(np.abs(self._time - self.time)))
        if inside[i]:
            return i
        return int(np.nonzero(inside)[0][-1])

    def summary(self, shock_speed=None):
        r = self.results
        us = shock_speed if shock_speed is not None and np.isfinite(shock_speed) else (
            self.params.hugoniot.shock_speed(self.params.v))
        out = {"relaxation_length": r.relaxation_length,
               "relaxation_time": r.relaxation_length / us, "shock_speed_used": us,
               "alpha": self.alpha, "bin_width": self.bin_width,
               "criterion": "u_y less the grain's least-squares affine velocity field",
               "relaxation_length_raw": r.relaxation_length_raw,
               "relaxation_time_raw": r.relaxation_length_raw / us, "grains": {}}
        for name, (i, k) in r.selected.items():
            out["grains"][name] = {
                "grain": int(r.grains[k]), "time": float(r.time[i]),
                "distance_behind_front": float(r.distance[i, k]), "n": int(r.n[i, k]),
                "mean": float(r.mean[i, k]), "std": float(r.std[i, k]),
                "residual_std": float(r.residual_std[i, k]),
                "skewness": float(r.skew[i, k]), "excess_kurtosis": float(r.kurtosis[i, k]),
                "p_normal": float(r.p[i, k]), "maxwellian": bool(r.maxwellian[i, k]),
                "p_normal_raw": float(r.p_raw[i, k])}
        if {"A", "C"} <= set(r.selected):
            (ia, ka), (ic, kc) = r.selected["A"], r.selected["C"]
            out["distance_A_C"] = float(r.centroid[ia, ka] - r.centroid[ic, kc])
            out["tau_A_C"] = out["distance_A_C"] / us
        return out

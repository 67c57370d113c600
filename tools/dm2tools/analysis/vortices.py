"""Vortices of the flow behind the shock front (R3, R4).

Paper (Section IV, Figs. 6, 7, 9): at 89 m/s "a flow field with localized rotational
deformation"; "The vortical structure is highly transient", its "typical lifetime" "on the
order of a few nanoseconds"; of the two major vortices, 10-15 um across, one lies "within a
single grain", the other "at a triple point grain boundary", and "The vortex in Fig. 7(b) has a
diameter of about 10 μm and the circumferential velocity of 50 m/s. So, the rotational shear
rate of the vortex is on the order of 10^7 1/s" (50 m/s over its 5 um radius). It reads that
vortex off a vector plot of the velocity field, in a frame it does not name. At 250 m/s "Small
vortices shown in Fig. 9, having the diameter less than 5 μm, became ubiquitous", with "a
three-fold decrease in diameter for the velocity change of 89 to 250 m/s". Definitions, and
their reasons: lammps-pkg-dm2/doc/model.md §8, R3 and R4.

Method:

1. **Field.** Element velocities on a regular grid of spacing ``h`` by Gaussian kernel
   regression (width ``sigma``; periodic in x); cells with too few elements nearby (voids, outside
   the specimen) are left out.
2. **Bulk motion.** The plane wave's mean motion depends on the height only: the bulk velocity
   is the median over x of each grid row (the median, because a vortex's 1/r far field shifts
   the mean of every row it spans); it is subtracted.
3. **Criterion.** Graftieaux, Michard & Grosjean, Meas. Sci. Technol. 12, 1422 (2001):
   Gamma_2(P) = <sin(PM, u_M - u_P_mean)> over the grid points M within ``radius`` of P, with
   u_P_mean the mean velocity of that disk (so Gamma_2 is Galilean invariant and needs no bulk
   removal; Gamma_1, without the subtraction, is also provided). |Gamma_2| > 2/pi is where
   rotation dominates strain: the vortex core, whose edge for a Lamb-Oseen vortex is the circle
   of largest circumferential velocity. Connected cores of one sign at least ``min_area`` large
   are candidate vortices; the point of largest |Gamma_2| in a core is the first guess of the
   centre.
4. **Measure.** Around the guess, a Lamb-Oseen vortex (circulation Gamma, core radius r_c,
   v_theta = Gamma / (2 pi r) (1 - exp(-r^2 / r_c^2))) in a background flow (uniform plus
   strain) is fitted by least squares to the element velocities (not to the smoothed grid, so
   without smoothing bias): centre, r_c, Gamma. The vortex radius is that of the largest
   circumferential velocity, r_v = 1.1209 r_c, the diameter 2 r_v, the peak circumferential
   velocity v_theta = 0.6382 Gamma / (2 pi r_c), the shear rate v_theta / r_v (the paper's
   estimate, 50 m/s over 5 um). A candidate counts if the fit explains at least ``min_fit_r2``
   of the velocity variance around it and v_theta >= ``min_vtheta``. Model-free cross-check:
   the azimuthal mean of the circumferential velocity about the centre, relative to the fitted
   background, and the radius and value of its maximum (``radius_profile``,
   ``v_theta_profile``; coarser, rings of 0.5 um).
   **Rim speed** (R3: what a reader of a vector plot sees): in rings 1 um wide about the
   fitted centre over the rim (r_v/2 to r_v), the azimuthal average of each element's
   |u_theta|, the largest ring value (:func:`rim_speed`), relative to the local mean motion
   (less the mean velocity of the elements within r_v: ``rim_speed_local``) and in the frame
   of the velocities given (the run's: the rigid wall's, the lab frame: ``rim_speed_lab``).
5. **Where.** Grains of the elements within r_v of the centre holding at least 15 % of them:
   one = inside a grain, two = at a grain boundary, three or more = at a triple point.
6. **Lifetime.** Vortices of the same sign in consecutive frames whose centres are closer than
   ``link_distance`` (or 0.75 r_v) are the same vortex (optimal assignment); a vortex seen in n
   consecutive frames has the lifetime n x frame interval (within one frame interval). Per
   track, the largest v_theta and rim speeds over its frames (R3's readings over the vortex's
   lifetime).
7. **Size of the largest** (R4): per frame the mean diameter of its 3 largest vortices
   (:func:`largest_per_frame`), the median over the frames with the front inside the specimen
   (:func:`front_inside`, :func:`largest_diameter`): ``largest3_diameter``.
"""

import multiprocessing
import os
import time as _time
import warnings
from concurrent.futures import ProcessPoolExecutor
from functools import partial

import numpy as np
from scipy import ndimage
from scipy.optimize import leastsq, linear_sum_assignment

from ..rundir import wrap_periodic
from .base import Dm2Analysis, snapshot_time
from .front import column_cells, column_fronts, column_tops

try:        # the fit's residual and Jacobian in C (tools/setup.py); else numpy's, the same numbers
    from . import _lamboseen
except ImportError:
    _lamboseen = None

#: r of the largest circumferential velocity of a Lamb-Oseen vortex, in units of r_c
LAMB_OSEEN_RMAX = 1.1209
#: v_theta(r_max) = LAMB_OSEEN_VMAX * Gamma / (2 pi r_c)
LAMB_OSEEN_VMAX = 0.6382
LOCATION_NAMES = {1: "grain", 2: "boundary", 3: "triple point"}


# ---------------------------------------------------------------------------------------------
# the gridded field


class GridField:
    """A velocity field on a regular grid: ``x`` (nx,), ``y`` (ny,) cell centres, ``u``, ``v``
    (ny, nx) m/s (NaN where ``valid`` is False), periodic in x over ``width``."""

    def __init__(self, x, y, u, v, valid, width, h):
        self.x, self.y, self.u, self.v, self.valid = x, y, u, v, valid
        self.width, self.h = width, h

    def minus_bulk(self):
        """The field minus its row medians (the bulk motion of a plane wave), and the medians.

        The median, not the mean: a vortex adds to the mean of every row it spans (its far
        field decays only as 1/r), not to the median.
        """
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)     # rows with no valid cell
            ub = np.nan_to_num(np.nanmedian(np.where(self.valid, self.u, np.nan), axis=1))
            vb = np.nan_to_num(np.nanmedian(np.where(self.valid, self.v, np.nan), axis=1))
        rel = GridField(self.x, self.y, self.u - ub[:, None], self.v - vb[:, None],
                        self.valid, self.width, self.h)
        return rel, ub, vb


def grid_velocity(pos, vel, x0, width, y0, y1, h=0.5e-6, sigma=0.6e-6, min_fill=0.35):
    """Gaussian kernel regression of element velocities onto a grid (periodic in x).

    Cells whose smoothed element count is below ``min_fill`` times the typical one (the 75th
    percentile over the occupied cells) are invalid.
    """
    nx = max(1, int(round(width / h)))
    hx = width / nx
    ny = max(1, int(np.ceil((y1 - y0) / h)))
    ix = np.floor(wrap_periodic(pos[:, 0], x0, width) / hx).astype(np.int64) % nx
    iy = np.floor((pos[:, 1] - y0) / h).astype(np.int64)
    inside = (iy >= 0) & (iy < ny)
    flat = iy[inside] * nx + ix[inside]
    size = nx * ny

    def smooth(weights):
        field = np.bincount(flat, weights, size).reshape(ny, nx).astype(np.float64)
        return ndimage.gaussian_filter(field, sigma / h, mode=("constant", "wrap"), truncate=3.0)

    count = smooth(None)
    su = smooth(vel[inside, 0])
    sv = smooth(vel[inside, 1])
    occupied = count[count > 1e-3 * count.max()] if count.max() > 0 else np.zeros(1)
    typical = np.percentile(occupied, 75) if len(occupied) else 0.0
    valid = count > min_fill * typical
    with np.errstate(invalid="ignore", divide="ignore"):
        u = np.where(valid, su / count, np.nan)
        v = np.where(valid, sv / count, np.nan)
    x = x0 + (np.arange(nx) + 0.5) * hx
    y = y0 + (np.arange(ny) + 0.5) * h
    return GridField(x, y, u, v, valid, width, hx)


def _padded(a, R, fill):
    """``a`` padded by R rows of ``fill`` (y) and R periodic columns (x) on each side."""
    b = np.concatenate([a[:, -R:], a, a[:, :R]], axis=1)
    pad = np.full((R, b.shape[1]), fill, dtype=b.dtype)
    return np.concatenate([pad, b, pad], axis=0)


def gamma_fields(field, radius, gamma1=True):
    """Graftieaux's Gamma_1 and Gamma_2 of a :class:`GridField` over disks of ``radius``.

    Returns (gamma1, gamma2), (ny, nx), NaN where fewer than 70 % of a disk's points are valid
    (gamma1 is None with ``gamma1=False``: the vortex search needs Gamma_2 only).
    Vectorised over the grid; the loop is over the disk's offsets only.
    """
    R = max(1, int(round(radius / field.h)))
    offsets = [(di, dj) for di in range(-R, R + 1) for dj in range(-R, R + 1)
               if 0 < di * di + dj * dj <= R * R]
    ny, nx = field.u.shape
    valid = field.valid & np.isfinite(field.u) & np.isfinite(field.v)
    U = _padded(np.where(valid, field.u, 0.0), R, 0.0)
    V = _padded(np.where(valid, field.v, 0.0), R, 0.0)
    M = _padded(valid.astype(np.float64), R, 0.0)

    def view(a, di, dj):
        return a[R + di: R + di + ny, R + dj: R + dj + nx]

    # mean velocity over the disk, P included
    su, sv, n = U[R:R + ny, R:R + nx].copy(), V[R:R + ny, R:R + nx].copy(), valid.astype(float)
    for di, dj in offsets:
        su += view(U, di, dj)
        sv += view(V, di, dj)
        n += view(M, di, dj)
    with np.errstate(invalid="ignore", divide="ignore"):
        um, vm = su / n, sv / n
    g1 = np.zeros((ny, nx))
    g2 = np.zeros((ny, nx))
    # the valid neighbours of each point (an exact count: n less the point itself)
    cnt = n - valid
    tiny = 1e-300
    wu, wv, t, h = (np.empty((ny, nx)) for _ in range(4))
    for di, dj in offsets:
        us, vs, ms = view(U, di, dj), view(V, di, dj), view(M, di, dj)
        inv = 1.0 / np.hypot(dj, di)
        if gamma1:
            g1 += ms * (dj * vs - di * us) * inv / np.maximum(np.hypot(us, vs), tiny)
        # g2 += ms * (dj * wv - di * wu) * inv / max(hypot(wu, wv), tiny), in place
        np.subtract(us, um, out=wu)
        np.subtract(vs, vm, out=wv)
        np.multiply(wv, dj, out=t)
        np.multiply(wu, di, out=h)
        t -= h
        t *= ms
        t *= inv
        np.hypot(wu, wv, out=h)
        np.maximum(h, tiny, out=h)
        t /= h
        g2 += t
    good = valid & (cnt >= 0.7 * len(offsets))
    with np.errstate(invalid="ignore", divide="ignore"):
        g1 = np.where(good, g1 / cnt, np.nan) if gamma1 else None
        g2 = np.where(good, g2 / cnt, np.nan)
    return g1, g2


def swirling_strength(field):
    """Swirling strength lambda_ci (1/s) of a :class:`GridField` (Zhou et al. 1999), the
    imaginary part of the complex eigenvalues of the velocity gradient; 0 where they are real."""
    h = field.h
    dudy, dudx = np.gradient(field.u, h)
    dvdy, dvdx = np.gradient(field.v, h)
    tr = dudx + dvdy
    det = dudx * dvdy - dudy * dvdx
    disc = det - 0.25 * tr * tr
    return np.where(disc > 0, np.sqrt(np.abs(disc)), 0.0)


def _label_periodic(mask):
    """ndimage.label of ``mask``, with regions touching across the periodic x edges merged."""
    lab, n = ndimage.label(mask)
    if n == 0:
        return lab, 0
    parent = np.arange(n + 1)

    def find(a):
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    for a, b in zip(lab[:, 0], lab[:, -1]):
        if a and b:
            ra, rb = find(a), find(b)
            if ra != rb:
                parent[max(ra, rb)] = min(ra, rb)
    roots = np.array([find(a) for a in range(n + 1)])
    uniq, new = np.unique(roots, return_inverse=True)
    return new[lab], len(uniq) - 1


# ---------------------------------------------------------------------------------------------
# one vortex


def lamb_oseen(dx, dy, circulation, rc):
    """Velocity (u, v) of a Lamb-Oseen vortex at offsets (dx, dy) from its centre."""
    r2 = dx * dx + dy * dy
    with np.errstate(invalid="ignore", divide="ignore"):
        f = np.where(r2 > 0, circulation / (2 * np.pi * r2) * (-np.expm1(-r2 / (rc * rc))), 0.0)
    return -f * dy, f * dx


def _lamb_oseen_jacobian(dx, dy, p, rc0):
    """Jacobian (2n, 9) of the fit's residual [u_model - u, v_model - v] with respect to
    (cx, cy, Gamma, log(r_c/rc0), u0, v0, a, b, c): vortex at (cx, cy) plus the background
    u = u0 + a dx + b dy, v = v0 + b dx + c dy."""
    cx, cy, gam, s = p[:4]
    rc = rc0 * np.exp(s)
    X, Y = dx - cx, dy - cy
    r2 = X * X + Y * Y
    x = r2 / (rc * rc)
    E = np.exp(-x)
    small = x < 1e-4
    xs = np.where(small, 1.0, x)
    k = gam / (2 * np.pi * rc * rc)
    # f = k (1 - E) / x and df/d(r^2) = (k / rc^2) (E / x - (1 - E) / x^2), with series near 0
    f = np.where(small, k * (1 - 0.5 * x), k * (-np.expm1(-xs)) / xs)
    fp = np.where(small, (k / (rc * rc)) * (-0.5 + x / 3.0),
                 (k / (rc * rc)) * (E / xs + np.expm1(-xs) / (xs * xs)))
    dfds = -gam * E / (np.pi * rc * rc)          # df/dlog(r_c)
    n = len(dx)
    J = np.zeros((2 * n, 9))
    J[:n, 0] = 2 * X * Y * fp
    J[:n, 1] = 2 * Y * Y * fp + f
    J[n:, 0] = -2 * X * X * fp - f
    J[n:, 1] = -2 * X * Y * fp
    J[:n, 2] = -Y * f / gam if gam else 0.0
    J[n:, 2] = X * f / gam if gam else 0.0
    J[:n, 3] = -Y * dfds
    J[n:, 3] = X * dfds
    J[:n, 4] = 1.0
    J[n:, 5] = 1.0
    J[:n, 6] = dx
    J[:n, 7] = dy
    J[n:, 7] = dx
    J[n:, 8] = dy
    return J


def _background(p, dx, dy):
    """The fit's background flow: uniform + symmetric gradient (strain and dilatation, no
    rotation: that is the vortex's)."""
    return p[4] + p[6] * dx + p[7] * dy, p[5] + p[7] * dx + p[8] * dy


#: evaluations of the residual after which a vortex fit gives up (counts as not fitted;
#: scipy's default is 900). On the default 89 m/s run (the dump analysed at 15:48 on
#: 2026-12-12), with 900: of 30,167 fits, the 3,687 that gave a vortex needed 18 evaluations
#: (median), 349 at most, while the 1.3 % that ran to 900 (none converging) took a third of
#: the fitting time; with 500 its metrics are those of 900, exactly. (With 200, two of those
#: vortices are lost and the vortex medians move by up to 0.16 %, for 14 % fewer
#: evaluations: not worth it, the machine's own run-to-run spread is larger.)
MAX_NFEV = 500

#: MINPACK's lmder exit codes that scipy.optimize.least_squares calls a success
_LMDER_SUCCESS = (1, 2, 3, 4)


class _LambOseenFit:
    """The least-squares problem of :func:`measure_vortex`: residual and Jacobian of a
    Lamb-Oseen vortex in a uniform + strain background, for MINPACK's Levenberg-Marquardt.

    Parameters p = (cx, cy, Gamma, log(r_c/rc0), u0, v0, a, b, c), see
    :func:`_lamb_oseen_jacobian`. The residual is [u_model - u, v_model - v]. The vortex terms
    of one (cx, cy, Gamma, r_c) are computed once for the residual and the Jacobian at that
    point (MINPACK asks for the Jacobian where it last evaluated the residual), with the same
    floating-point expressions as :func:`lamb_oseen` and :func:`_lamb_oseen_jacobian`, so the
    numbers are those of ``scipy.optimize.least_squares(method="lm")`` with those functions,
    which :meth:`fit` reproduces (same MINPACK routine, tolerances, evaluation limit and
    scaling) without its per-evaluation bookkeeping.

    ``residual`` and ``jacobian`` are those of the compiled module ``_lamboseen`` (the same
    operations in C, those of :meth:`residual_numpy` and :meth:`jacobian_numpy` to round-off:
    the C library's exp against numpy's, which is numpy's own AVX-512 code on CPUs that have
    it, within 1 ulp) when it is there and ``compiled`` is not False, else the numpy ones. The compiled
    ``jacobian`` returns the same buffer at every call (MINPACK's wrapper copies it at once):
    copy one to keep it past the next call. (The residual is a new array each time: the
    wrapper keeps the first as MINPACK's working fvec.)
    """

    def __init__(self, dx, dy, u, v, rc0, compiled=None):
        dx, dy, u, v = (np.ascontiguousarray(a, dtype=np.float64) for a in (dx, dy, u, v))
        self.dx, self.dy, self.u, self.v, self.rc0 = dx, dy, u, v, rc0
        self.n = n = len(dx)
        # the Jacobian by columns (MINPACK's col_deriv: row j = derivatives by p[j]), with
        # the constant background derivatives filled in, as _lamb_oseen_jacobian fills them
        JT = np.zeros((9, 2 * n))
        JT[4, :n] = 1.0
        JT[5, n:] = 1.0
        JT[6, :n] = dx
        JT[7, :n] = dy
        JT[7, n:] = dx
        JT[8, n:] = dy
        self._JT0 = JT
        self._key = None
        if compiled is None:
            compiled = _lamboseen is not None
        elif compiled and _lamboseen is None:
            raise ImportError("dm2tools.analysis._lamboseen is not built (tools/setup.py)")
        self.compiled = bool(compiled)
        if self.compiled:
            self._c = _lamboseen.Fit(dx, dy, u, v, float(rc0), partial(np.empty, 2 * n),
                                     JT.copy())
            self.residual, self.jacobian = self._c.residual, self._c.jacobian
        else:
            self.residual, self.jacobian = self.residual_numpy, self.jacobian_numpy

    def _terms(self, p):
        key = (p[0], p[1], p[3])
        if key != self._key:
            cx, cy, s = p[0], p[1], p[3]
            rc = self.rc0 * np.exp(s)
            X, Y = self.dx - cx, self.dy - cy
            r2 = X * X + Y * Y
            rcc = rc * rc
            x = r2 / rcc
            negx = -x
            nem1 = -np.expm1(negx)
            self._t = (rc, rcc, X, Y, -Y, 2 * X, 2 * Y, r2, x, negx, nem1, r2.min() > 0,
                       x.min() >= 1e-4)
            self._key = key
        return self._t

    def residual_numpy(self, p):
        """The residual [u_model - u, v_model - v] at p (a new array)."""
        rc, rcc, X, Y, negY, X2, Y2, r2, x, negx, nem1, r2pos, large = self._terms(p)
        n = self.n
        if r2pos:
            f = p[2] / (2 * np.pi * r2) * nem1
        else:                                   # an element at the centre: f = 0 there
            with np.errstate(invalid="ignore", divide="ignore"):
                f = np.where(r2 > 0, p[2] / (2 * np.pi * r2) * nem1, 0.0)
        out = np.empty(2 * n)
        # [(-f Y + bu) - u, (f X + bv) - v], bu = (p4 + p6 dx) + p7 dy, bv = (p5 + p7 dx) + p8 dy
        # (the operations of lamb_oseen and _background, in their order; -f Y = f (-Y))
        ou, ov = out[:n], out[n:]
        bu = p[6] * self.dx
        bu += p[4]
        bu += p[7] * self.dy
        np.multiply(f, negY, out=ou)
        ou += bu
        ou -= self.u
        bv = p[7] * self.dx
        bv += p[5]
        bv += p[8] * self.dy
        np.multiply(f, X, out=ov)
        ov += bv
        ov -= self.v
        return out

    def jacobian_numpy(self, p):
        """The Jacobian by columns, (9, 2n): the transpose of :func:`_lamb_oseen_jacobian`
        (a new array)."""
        rc, rcc, X, Y, negY, X2, Y2, r2, x, negx, nem1, r2pos, large = self._terms(p)
        gam = p[2]
        n = self.n
        E = np.exp(negx)
        k = gam / (2 * np.pi * rc * rc)
        kr = k / rcc
        # as _lamb_oseen_jacobian (nem1 = -expm1(-xs) wherever its branch is used; with no
        # element at x < 1e-4, np.where would pick the second branch everywhere)
        if large:
            f = k * nem1 / x
            fp = kr * (E / x - nem1 / (x * x))
        else:
            small = x < 1e-4
            xs = np.where(small, 1.0, x)
            f = np.where(small, k * (1 - 0.5 * x), k * nem1 / xs)
            fp = np.where(small, kr * (-0.5 + x / 3.0), kr * (E / xs - nem1 / (xs * xs)))
        dfds = -gam * E
        dfds /= np.pi * rc * rc
        JT = self._JT0.copy()
        # d/dcx: (2 X Y fp, -2 X X fp - f); d/dcy: (2 Y Y fp + f, -2 X Y fp)
        a = JT[0, :n]
        np.multiply(X2, Y, out=a)
        a *= fp
        np.negative(a, out=JT[1, n:])
        b = JT[0, n:]
        np.multiply(X2, X, out=b)
        b *= fp
        np.negative(b, out=b)
        b -= f
        c = JT[1, :n]
        np.multiply(Y2, Y, out=c)
        c *= fp
        c += f
        if gam:
            np.multiply(negY, f, out=JT[2, :n])
            JT[2, :n] /= gam
            np.multiply(X, f, out=JT[2, n:])
            JT[2, n:] /= gam
        np.multiply(negY, dfds, out=JT[3, :n])
        np.multiply(X, dfds, out=JT[3, n:])
        return JT

    def fit(self, p0, x_scale, ftol=1e-8, xtol=1e-8, gtol=1e-8, max_nfev=None):
        """MINPACK lmder from ``p0`` as ``least_squares(method="lm", x_scale=x_scale,
        max_nfev=max_nfev)`` (default 100 x 9 evaluations, as least_squares), through
        ``scipy.optimize.leastsq`` (the same MINPACK call: tolerances, limit, step bound 100,
        scaling 1/x_scale).

        Returns (p, residual at p, success); ValueError if the residual at p0 is not finite.
        """
        x0 = np.asarray(p0, dtype=np.float64)
        if not np.all(np.isfinite(self.residual(x0))):
            raise ValueError("Residuals are not finite in the initial point.")
        diag = 1 / np.asarray(x_scale, dtype=np.float64)
        # full_output also makes leastsq form the covariance (inv(R) inv(R)^T) after MINPACK
        # returns; for an ill-conditioned fit its product overflows and numpy warned of it in
        # every analysis. The covariance is not used (and the fit's numbers do not depend on it)
        with np.errstate(over="ignore"):
            x, _, info, _, status = leastsq(self.residual, x0.copy(), Dfun=self.jacobian,
                                            full_output=True, col_deriv=True, ftol=ftol,
                                            xtol=xtol, gtol=gtol,
                                            maxfev=max_nfev or 100 * len(x0), factor=100.0,
                                            diag=diag)
        return x, info["fvec"], status in _LMDER_SUCCESS


def azimuthal_profile(dx, dy, u, v, dr, rmax):
    """Mean circumferential velocity in rings of width ``dr`` (counter-clockwise positive).

    Returns (r_centres, v_theta, counts)."""
    r = np.hypot(dx, dy)
    with np.errstate(invalid="ignore", divide="ignore"):
        vt = np.where(r > 0, (dx * v - dy * u) / r, 0.0)
    nb = max(1, int(np.ceil(rmax / dr)))
    k = np.floor(r / dr).astype(np.int64)
    sel = k < nb
    cnt = np.bincount(k[sel], minlength=nb)
    tot = np.bincount(k[sel], vt[sel], minlength=nb)
    with np.errstate(invalid="ignore", divide="ignore"):
        prof = np.where(cnt > 0, tot / np.maximum(cnt, 1), np.nan)
    return (np.arange(nb) + 0.5) * dr, prof, cnt


def profile_peak(r, vt, sign, min_count=None, counts=None):
    """Radius and value of the largest ``sign``-ed circumferential velocity (parabolic refine)."""
    s = sign * vt
    if counts is not None and min_count is not None:
        s = np.where(counts >= min_count, s, np.nan)
    finite = np.isfinite(s)
    if not finite.any():
        return np.nan, np.nan
    k = int(np.argmax(np.where(finite, s, -np.inf)))          # np.nanargmax, without copies
    rk, sk = r[k], s[k]
    if 0 < k < len(s) - 1 and np.isfinite(s[k - 1]) and np.isfinite(s[k + 1]):
        a, b, c = s[k - 1], s[k], s[k + 1]
        den = a - 2 * b + c
        if den < 0:
            off = 0.5 * (a - c) / den
            off = min(max(float(off), -0.5), 0.5)
            dr = r[1] - r[0]
            rk = r[k] + off * dr
            sk = b - 0.25 * (a - c) * off
    return float(rk), float(sk)


def measure_vortex(pos, vel, centre, sign, scale, width, dr=0.5e-6, min_radius=0.5e-6,
                   min_vtheta=0.0, max_nfev=None, y_sorted=None):
    """Fit and profile of one vortex near ``centre`` from element positions and velocities.

    ``vel`` in any Galilean frame: the background flow is part of the model, uniform plus a
    symmetric linear part (strain and dilatation, e.g. a plane wave's local profile or other
    vortices' far fields; its rotation would be the vortex's own). ``scale`` is a first
    estimate of the radius (it sets the window: 3 scale, at least 3 um). Returns a dict (see
    :class:`Vortices`), or None when too few elements are near or the azimuthal profile about
    the guess peaks below 3/4 of ``min_vtheta``. ``max_nfev``: the fit gives up (not fitted)
    after that many evaluations of the residual (see :data:`MAX_NFEV`). ``y_sorted``: (order,
    y[order]) of the elements by height, to look only at those within the window's height
    (the same elements in the same order, found faster; :func:`find_vortices` passes it).
    """
    window = max(3.0 * scale, 3e-6)
    if y_sorted is not None:
        order, ys = y_sorted
        margin = window * (1 + 1e-6)
        lo, hi = np.searchsorted(ys, (centre[1] - margin, centre[1] + margin))
        band = np.sort(order[lo:hi])
        pos, vel = pos[band], vel[band]
    dx = np.mod(pos[:, 0] - centre[0] + 0.5 * width, width) - 0.5 * width
    dy = pos[:, 1] - centre[1]
    near = dx * dx + dy * dy <= window * window
    if near.sum() < 12:
        return None
    dx, dy = dx[near], dy[near]
    u, v = vel[near, 0], vel[near, 1]
    u0, v0 = u.mean(), v.mean()
    # model-free first estimate from the profile about the guess
    r, vt, cnt = azimuthal_profile(dx, dy, u - u0, v - v0, dr, window)
    r_guess, vt_guess = profile_peak(r, vt, sign, 3, cnt)
    if not np.isfinite(r_guess):
        r_guess, vt_guess = scale, 1.0
    if vt_guess < 0.75 * min_vtheta:
        return None                     # too weak to count: spare the fit
    rc0 = max(r_guess / LAMB_OSEEN_RMAX, min_radius)
    gam0 = sign * 2 * np.pi * rc0 * max(vt_guess, 1e-3) / LAMB_OSEEN_VMAX

    vscale = max(abs(vt_guess), 1.0)
    p0 = [0.0, 0.0, gam0, 0.0, u0, v0, 0.0, 0.0, 0.0]
    xs = [scale, scale, abs(gam0) + 1e-12, 1.0, vscale, vscale] + [vscale / window] * 3
    model = _LambOseenFit(dx, dy, u, v, rc0)
    fitted = False
    try:
        p, res, ok = model.fit(p0, xs, max_nfev=MAX_NFEV if max_nfev is None else max_nfev)
        rc = rc0 * np.exp(p[3])
        total = np.concatenate([u - u.mean(), v - v.mean()])
        r2 = 1.0 - np.sum(res * res) / max(np.sum(total * total), 1e-300)
        fitted = (ok and np.sign(p[2]) == sign and abs(p[0]) < window / 2
                  and abs(p[1]) < window / 2 and 0.2 * min_radius < rc < window)
    except (ValueError, np.linalg.LinAlgError):
        pass
    if fitted:
        cx, cy, gam = p[:3]
        bu, bv = _background(p, dx, dy)
    else:
        cx = cy = 0.0
        gam = rc = r2 = np.nan
        bu, bv = u0, v0
    # model-free profile about the (fitted) centre, relative to the local mean motion
    ddx, ddy = dx - cx, dy - cy
    r, vt, cnt = azimuthal_profile(ddx, ddy, u - bu, v - bv, dr, window)
    rv_prof, vt_prof = profile_peak(r, vt, sign, 3, cnt)
    rv = LAMB_OSEEN_RMAX * rc
    vtheta = LAMB_OSEEN_VMAX * abs(gam) / (2 * np.pi * rc) if fitted else np.nan
    return {"x": float(np.mod(centre[0] + cx, width)), "y": float(centre[1] + cy),
            "sign": int(sign), "radius": float(rv), "v_theta": float(vtheta),
            "radius_profile": rv_prof, "v_theta_profile": vt_prof,
            "core_radius": float(rc), "circulation": float(gam), "fit_r2": float(r2),
            "fitted": fitted, "profile_r": r, "profile_vt": sign * vt}


#: ring width of the rim speed (an element's diameter), m
RIM_RING = 1.0e-6
#: fewest elements in a ring of the rim speed
RIM_MIN_COUNT = 6


def rim_rings(radius, dr=RIM_RING):
    """(first, last) index k of the rings [k dr, (k + 1) dr) that overlap the rim of a vortex
    of radius r_v = ``radius``, the annulus r_v/2 <= r <= r_v."""
    return int(np.floor(0.5 * radius / dr)), int(np.ceil(radius / dr)) - 1


def rim_speed(dx, dy, u, v, radius, dr=RIM_RING, min_count=RIM_MIN_COUNT):
    """The rim speed of a vortex of radius r_v = ``radius`` (lammps-pkg-dm2/doc/model.md §8,
    R3): in each ring [k dr, (k + 1) dr) about its centre that overlaps the rim (the annulus
    r_v/2 <= r <= r_v; :func:`rim_rings`) and holds at least ``min_count`` elements, the
    azimuthal average of |u_theta|, the magnitude of the circumferential component of each
    element's velocity, each element weighted by the angle it covers in its ring (half the
    angles to its neighbours on either side); the largest ring value. ``dx``, ``dy`` the
    elements' offsets from the centre, ``u``, ``v`` their velocities in the frame of the
    reading. NaN if no ring qualifies.

    The magnitude is taken element by element (the arrow a reader of a vector plot sees), not
    of the ring's mean u_theta; the two agree where u_theta keeps its sign round the ring. The
    weights: a lattice ring has its elements in a few directions only, and where |u_theta|
    varies round the ring (a motion past the vortex) their plain mean is off by up to 20 %.
    """
    k0, k1 = rim_rings(radius, dr)
    r = np.hypot(dx, dy)
    k = np.floor(r / dr).astype(np.int64)
    sel = (k >= k0) & (k <= k1) & (r > 0)            # (at the centre u_theta is undefined)
    if not sel.any():
        return np.nan
    k, ddx, ddy, rr = k[sel] - k0, dx[sel], dy[sel], r[sel]
    ut = np.abs(ddx * v[sel] - ddy * u[sel]) / rr
    phi = np.arctan2(ddy, ddx)
    o = np.lexsort((phi, k))                          # by ring, then by angle
    k, phi, ut = k[o], phi[o], ut[o]
    n = len(k)
    idx = np.arange(n)
    start = np.r_[True, k[1:] != k[:-1]]
    end = np.r_[k[1:] != k[:-1], True]
    first = np.maximum.accumulate(np.where(start, idx, 0))
    last = np.minimum.accumulate(np.where(end, idx, n)[::-1])[::-1]
    nxt = np.where(end, first, idx + 1)
    prv = np.where(start, last, idx - 1)
    gap_next = phi[nxt] - phi + np.where(end, 2 * np.pi, 0.0)
    gap_prev = phi - phi[prv] + np.where(start, 2 * np.pi, 0.0)
    w = 0.5 * (gap_next + gap_prev)
    nr = k1 - k0 + 1
    cnt = np.bincount(k, minlength=nr)
    tot = np.bincount(k, w * ut, minlength=nr)
    ok = cnt >= min_count
    return float(np.max(tot[ok] / (2 * np.pi))) if ok.any() else np.nan


def rim_speeds(pos, vel, centre, radius, width, y_sorted=None, dr=RIM_RING,
               min_count=RIM_MIN_COUNT):
    """The rim speed (:func:`rim_speed`) of the vortex of radius r_v = ``radius`` at ``centre``
    in two frames: ``(local, lab)``. local: relative to the local mean motion, the element
    velocities less the mean velocity of the elements within r_v of the centre (the vortex's
    disk); lab: the velocities ``vel`` as given (the analysis passes the run's, the frame of the
    rigid wall). ``y_sorted`` as :func:`measure_vortex`'s."""
    reach = max(rim_rings(radius, dr)[1] + 1, 1) * dr
    reach = max(reach, radius)
    if y_sorted is not None:
        order, ys = y_sorted
        lo, hi = np.searchsorted(ys, (centre[1] - reach * (1 + 1e-9),
                                      centre[1] + reach * (1 + 1e-9)))
        band = np.sort(order[lo:hi])                # (the elements in their own order)
        pos, vel = pos[band], vel[band]
    dx = np.mod(pos[:, 0] - centre[0] + 0.5 * width, width) - 0.5 * width
    dy = pos[:, 1] - centre[1]
    r2 = dx * dx + dy * dy
    near = r2 < reach * reach
    dx, dy, u, v = dx[near], dy[near], vel[near, 0], vel[near, 1]
    disk = r2[near] <= radius * radius
    if not disk.any():
        return np.nan, np.nan
    lab = rim_speed(dx, dy, u, v, radius, dr, min_count)
    local = rim_speed(dx, dy, u - u[disk].mean(), v - v[disk].mean(), radius, dr, min_count)
    return local, lab


def vortex_location(pos, mol, centre, radius, width, share=0.15):
    """Number of grains holding at least ``share`` of the elements within ``radius`` (when
    none does, a vortex over more than 1/share grains, the number of grains within it)."""
    dx = np.mod(pos[:, 0] - centre[0] + 0.5 * width, width) - 0.5 * width
    dy = pos[:, 1] - centre[1]
    r2 = dx * dx + dy * dy
    near = r2 <= radius * radius
    if near.sum() < 3:
        near = np.zeros_like(near)
        near[np.argsort(r2)[:3]] = True
    _, counts = np.unique(mol[near], return_counts=True)
    n = int(np.sum(counts >= share * near.sum()))
    return n if n else int(len(counts))


def find_vortices(pos, vel, x0, width, y0, y1, h=0.5e-6, sigma=0.6e-6, radius=2e-6,
                  min_area=None, min_vtheta=0.0, min_radius=0.75e-6, min_fit_r2=0.5,
                  max_count=200, max_nfev=None):
    """The vortices of one velocity field (steps 1-4 of the module docstring).

    ``pos``, ``vel`` (N, 2) of the elements, ``vel`` in any Galilean frame (Gamma_2 and the fit
    do not depend on it); the grid spans x0..x0+width (periodic) and y0..y1. ``h``, ``sigma``:
    grid spacing and kernel width; ``radius``: of the Gamma disks; cores smaller than
    ``min_area`` (default pi (1 um)^2) are ignored; a vortex counts with v_theta >=
    ``min_vtheta``, r_v >= ``min_radius`` and a fit explaining >= ``min_fit_r2`` of the
    velocity variance around it; at most ``max_count`` cores (the largest) are fitted, each
    fit with at most ``max_nfev`` evaluations (default :data:`MAX_NFEV`).
    Each vortex also has its rim speeds (:func:`rim_speeds`): ``rim_speed_local`` and
    ``rim_speed_lab``, the latter in the frame of ``vel``.
    Returns (list of vortex dicts, the gridded field relative to the row-median bulk motion,
    Gamma_2, the bulk (ub, vb) per grid row).
    """
    field = grid_velocity(pos, vel, x0, width, y0, y1, h, sigma)
    # Gamma_2 is Galilean invariant (it subtracts the disk's own mean): no bulk removal needed,
    # and none wanted, for a bulk profile that varies with y would add its shear as rotation.
    _, g2 = gamma_fields(field, radius, gamma1=False)
    rel, ub, vb = field.minus_bulk()
    min_area = np.pi * (1e-6) ** 2 if min_area is None else min_area
    candidates = []
    for sign in (1, -1):
        core = np.nan_to_num(sign * g2, nan=0.0) > 2 / np.pi
        lab, n = _label_periodic(core)
        if n == 0:
            continue
        idx = np.arange(1, n + 1)
        area = ndimage.sum_labels(core, lab, idx) * field.h * h
        peak = ndimage.maximum_position(np.nan_to_num(sign * g2, nan=-np.inf), lab, idx)
        for a, (iy, ix) in zip(area, peak):
            if a >= min_area:
                candidates.append((a, sign, field.x[ix], field.y[iy]))
    candidates.sort(key=lambda c: -c[0])
    found = []
    order = np.argsort(pos[:, 1], kind="stable")
    y_sorted = (order, pos[order, 1])
    for a, sign, cx, cy in candidates[:max_count]:
        scale = max(np.sqrt(a / np.pi), min_radius)
        vx = measure_vortex(pos, vel, (cx, cy), sign, scale, width, min_vtheta=min_vtheta,
                            max_nfev=max_nfev, y_sorted=y_sorted)
        if vx is None or not vx["fitted"]:
            continue
        if (vx["radius"] < min_radius or not vx["v_theta"] >= min_vtheta
                or not vx["fit_r2"] >= min_fit_r2):
            continue
        vx["area_radius"] = float(np.sqrt(a / np.pi))
        found.append(vx)
    # one vortex per core: drop a vortex centred within a stronger one of the same sign
    found.sort(key=lambda f: -abs(f["v_theta"] * f["radius"]))
    kept = []
    for f in found:
        if not any(k["sign"] == f["sign"] and np.hypot(
                np.mod(f["x"] - k["x"] + width / 2, width) - width / 2, f["y"] - k["y"])
                < max(k["radius"], f["radius"]) for k in kept):
            kept.append(f)
    found = kept
    for f in found:
        f["rim_speed_local"], f["rim_speed_lab"] = rim_speeds(
            pos, vel, (f["x"], f["y"]), f["radius"], width, y_sorted=y_sorted)
    return found, rel, g2, (ub, vb)


# ---------------------------------------------------------------------------------------------
# tracking


def track_vortices(frame, x, y, sign, radius, width, link_distance=1.5e-6):
    """Track ids linking vortices of the same sign in consecutive frames (optimal assignment).

    All arguments are 1-D arrays over the vortices of all frames; returns (n,) track ids.
    """
    track = np.full(len(frame), -1, dtype=np.int64)
    if not len(frame):
        return track
    next_id = 0
    frames = np.unique(frame)
    prev = np.zeros(0, dtype=np.int64)
    prev_frame = None
    for f in frames:
        cur = np.nonzero(frame == f)[0]
        if prev_frame is not None and f == prev_frame + 1 and len(prev) and len(cur):
            dx = np.mod(x[cur][:, None] - x[prev][None, :] + width / 2, width) - width / 2
            dy = y[cur][:, None] - y[prev][None, :]
            dist = np.hypot(dx, dy)
            limit = np.maximum(link_distance, 0.75 * np.maximum(radius[cur][:, None],
                                                                 radius[prev][None, :]))
            bad = (dist > limit) | (sign[cur][:, None] != sign[prev][None, :])
            cost = np.where(bad, 1e6, dist / limit)
            rows, cols = linear_sum_assignment(cost)
            for i, j in zip(rows, cols):
                if not bad[i, j]:
                    track[cur[i]] = track[prev[j]]
        for i in cur:
            if track[i] < 0:
                track[i] = next_id
                next_id += 1
        prev, prev_frame = cur, f
    return track


# ---------------------------------------------------------------------------------------------
# the size of the largest vortices per frame (R4)

#: R4: a frame's size is the mean diameter of its LARGEST_K largest vortices (the metric
#: ``largest3_diameter`` names it)
LARGEST_K = 3


def largest_per_frame(frame, diameter, n_frames, k=LARGEST_K):
    """(n_frames,) per frame the mean diameter of its ``k`` largest vortices (all of them if
    it has fewer), NaN for a frame without one; ``frame``, ``diameter`` over the vortices of
    all frames (lammps-pkg-dm2/doc/model.md §8, R4)."""
    out = np.full(n_frames, np.nan)
    frame = np.asarray(frame)
    diameter = np.asarray(diameter, dtype=np.float64)
    for f in np.unique(frame):
        d = diameter[(frame == f) & np.isfinite(diameter)]
        if len(d):
            out[f] = np.sort(d)[-k:].mean()
    return out


def largest_diameter(per_frame, use):
    """The median of :func:`largest_per_frame`'s values over the frames ``use`` (bool, the
    frames with the front inside the specimen) that have a vortex: (median, frames used)."""
    ok = np.asarray(use, dtype=bool) & np.isfinite(per_frame)
    return (float(np.median(per_frame[ok])) if ok.any() else np.nan), int(ok.sum())


def front_inside(ref, frame, v, column_width=2e-6, bin_height=1e-6, share=0.9):
    """Whether the front is inside the specimen in ``frame``: R2's front (u_y = v/2, scanning
    down each column) below the free surface in at least ``share`` of the columns, as
    :class:`~dm2tools.analysis.front.ShockFront`'s ``inside``."""
    cells, _, yc = column_cells(ref, frame, column_width, bin_height, frame.u[:, 1])
    front = column_fronts(cells, yc, 0.5 * v)
    top = column_tops(ref, frame, column_width)
    return bool(np.sum(front < top - 2 * bin_height) >= share * len(front))


# ---------------------------------------------------------------------------------------------
# the analysis


def default_workers():
    """Processes for the per-frame vortex search: ``DM2_WORKERS`` if set, else the cores this
    process may use."""
    env = os.environ.get("DM2_WORKERS")
    if env:
        return max(1, int(env))
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:
        return max(1, os.cpu_count() or 1)


def frame_vortices(pos, vel, mol, x0, width, y_impact, h, sigma, radius, min_vtheta,
                   min_radius, wall_margin, max_nfev=None):
    """The vortices of one frame's specimen elements (:func:`find_vortices`), without those
    within ``wall_margin`` of the impact end, each with ``n_grains`` (:func:`vortex_location`).
    What :class:`Vortices` does per frame, in this process or in a worker."""
    top = pos[:, 1].max() + 2e-6
    found, _, _, _ = find_vortices(pos, vel, x0, width, y_impact, top, h, sigma, radius,
                                   min_vtheta=min_vtheta, min_radius=min_radius,
                                   max_nfev=max_nfev)
    found = [vx for vx in found if vx["y"] - y_impact > wall_margin]
    for vx in found:
        vx["n_grains"] = vortex_location(pos, mol, (vx["x"], vx["y"]), vx["radius"], width)
    return found


class Vortices(Dm2Analysis):
    """Vortices of each frame, tracked across frames (R3, R4).

    Parameters (beyond :class:`Dm2Analysis`'s)
    ----------
    h, sigma : float
        grid spacing and kernel width of the gridded field, m (defaults 0.5e-6, 0.6e-6).
    radius : float
        radius of the Gamma disks, m (default 2e-6).
    min_vtheta : float
        smallest peak circumferential velocity that counts, m/s (default 5 % of v).
    min_radius : float
        smallest vortex radius that counts, m (default 0.75e-6).
    time_of_interest : float
        time after impact (s) of the snapshot reported (default 14 ns below 170 m/s, 18 ns
        above: the paper's Figs. 6 and 9).
    link_distance : float
        largest centre displacement between frames of one vortex, m (default 1.5e-6).
    wall_margin : float
        vortices centred closer than this to the impact end (the wall contact) are left out,
        m (default 3e-6).
    max_nfev : int
        evaluations after which a vortex fit gives up (default :data:`MAX_NFEV`).
    workers : int
        processes searching the frames (default :func:`default_workers`: ``DM2_WORKERS`` or
        the usable cores); each frame is searched by the same code whichever process does it,
        so the results do not depend on it. 1: all in this process.

    Results
    -------
    time (F,), count (F,) vortices per frame; vortices: dict of 1-D arrays over all vortices of
    all frames (frame, time, x, y, height (above the impact end), sign, radius, diameter,
    v_theta, shear_rate, core_radius, circulation, fit_r2, radius_profile, v_theta_profile,
    area_radius, n_grains, rim_speed_local, rim_speed_lab, location, track); tracks: dict of
    arrays per track (track, first_time, n_frames, lifetime, max_diameter, max_v_theta,
    max_rim_speed_local, max_rim_speed_lab); front_inside (F,) bool, largest_per_frame (F,)
    the mean diameter of each frame's 3 largest vortices (R4).
    """

    def __init__(self, atoms, params, reference=None, h=0.5e-6, sigma=0.6e-6, radius=2e-6,
                 min_vtheta=None, min_radius=0.75e-6, time_of_interest=None,
                 link_distance=1.5e-6, wall_margin=3e-6, workers=None, max_nfev=None,
                 **kwargs):
        super().__init__(atoms, params, reference, **kwargs)
        self.max_nfev = MAX_NFEV if max_nfev is None else int(max_nfev)
        self.workers = default_workers() if workers is None else max(1, int(workers))
        self.wall_margin = wall_margin
        self.h, self.sigma, self.radius = h, sigma, radius
        self.min_vtheta = 0.05 * params.v if min_vtheta is None else min_vtheta
        self.min_radius = min_radius
        self.time_of_interest = (time_of_interest if time_of_interest is not None
                                 else snapshot_time(params.v))
        self.link_distance = link_distance

    def _start_pool(self, n_frames):
        if getattr(self, "_pool", None) is None and self.workers > 1 and (
                n_frames is None or n_frames >= 2 * self.workers):
            # fork: the workers start at once and need nothing pickled but each frame's arrays
            ctx = (multiprocessing.get_context("fork")
                   if "fork" in multiprocessing.get_all_start_methods() else None)
            self._pool = ProcessPoolExecutor(self.workers, mp_context=ctx)
        return getattr(self, "_pool", None)

    def _search(self, frame):
        """The search of one frame: a job in the worker pool, or its result."""
        ref = self.reference
        sel = ref.specimen
        args = (frame.pos[sel], frame.vel[sel], ref.mol[sel], ref.x0, ref.width, ref.y_impact,
                self.h, self.sigma, self.radius, self.min_vtheta, self.min_radius,
                self.wall_margin, self.max_nfev)
        pool = getattr(self, "_pool", None)
        return pool.submit(frame_vortices, *args) if pool is not None else frame_vortices(*args)

    def prefetch(self, index):
        """Start the search of frame ``index`` of the :class:`FrameStore` now, in the worker
        pool (``store.load(on_frame=vortices.prefetch)``: the workers search the frames read
        while the rest of the dump is read). ``run`` then uses these searches."""
        if self.store is None or self._start_pool(None) is None:
            return
        if not hasattr(self, "_prefetched"):
            self._prefetched = {}
        self._prefetched[index] = self._search(self.store.frame(index, self.params))

    def _prepare(self):
        super()._prepare()
        self._rows = []
        self._count = np.zeros(self.n_frames, dtype=int)
        self._inside = np.zeros(self.n_frames, dtype=bool)
        self._pending = []
        self._start_pool(self.n_frames)
        if not hasattr(self, "_prefetched"):
            self._prefetched = {}

    def _single_frame(self):
        self._record_time()
        frame = self.frame()
        i = self.frame_index
        job = self._prefetched.pop(i) if i in self._prefetched else self._search(frame)
        self._pending.append((i, frame.time, job))
        self._inside[i] = front_inside(self.reference, frame, self.params.v)

    def _collect(self):
        """The found vortices of every frame, in frame order (waits for the workers; a line to
        ``on_progress``, if set, every ``progress_every`` s of waiting)."""
        report = getattr(self, "on_progress", None)
        every = getattr(self, "progress_every", 10.0)
        last = _time.perf_counter()
        try:
            n = len(self._pending)
            for k, (i, time, job) in enumerate(self._pending):
                found = job if isinstance(job, list) else job.result()
                if report is not None and _time.perf_counter() - last >= every:
                    report(f"the vortex search: {k + 1} of {n} frames")
                    last = _time.perf_counter()
                for vx in found:
                    vx["frame"] = i
                    vx["time"] = time
                    self._rows.append(vx)
                self._count[i] = len(found)
        finally:
            if getattr(self, "_pool", None) is not None:
                self._pool.shutdown(cancel_futures=True)
                self._pool = None
            self._pending = []
            self._prefetched = {}

    _COLUMNS = ("frame", "time", "x", "y", "sign", "radius", "v_theta", "core_radius",
                "circulation", "fit_r2", "radius_profile", "v_theta_profile", "area_radius",
                "n_grains", "rim_speed_local", "rim_speed_lab")

    def _conclude(self):
        self._collect()
        r = self.results
        r.time = self._time
        r.count = self._count
        r.front_inside = self._inside
        vt = {c: np.array([row[c] for row in self._rows], dtype=np.float64)
              for c in self._COLUMNS}
        for c in ("frame", "sign", "n_grains"):
            vt[c] = vt[c].astype(np.int64)
        vt["diameter"] = 2 * vt["radius"]
        with np.errstate(invalid="ignore", divide="ignore"):
            vt["shear_rate"] = vt["v_theta"] / vt["radius"]
        vt["location"] = np.array([LOCATION_NAMES[min(n, 3)] for n in vt["n_grains"]],
                                  dtype=object)
        vt["track"] = track_vortices(vt["frame"], vt["x"], vt["y"], vt["sign"], vt["radius"],
                                     self.reference.width, self.link_distance)
        vt["height"] = vt["y"] - self.reference.y_impact
        r.vortices = vt
        r.profiles = [(row["profile_r"], row["profile_vt"]) for row in self._rows]
        r.tracks = self._tracks(vt)
        r.largest_per_frame = largest_per_frame(vt["frame"], vt["diameter"], self.n_frames)

    def _tracks(self, vt):
        ids = np.unique(vt["track"])
        dt = self.params.frame_interval
        out = {"track": ids, "first_time": np.zeros(len(ids)), "n_frames": np.zeros(len(ids),
                                                                                      int),
               "lifetime": np.zeros(len(ids)), "max_diameter": np.zeros(len(ids))}
        # the largest over each track of the speed readings (R3: over the vortex's lifetime)
        maxima = {f"max_{c}": c for c in ("v_theta", "rim_speed_local", "rim_speed_lab")}
        out.update({k: np.full(len(ids), np.nan) for k in maxima})
        for k, t in enumerate(ids):
            m = vt["track"] == t
            out["first_time"][k] = vt["time"][m].min()
            out["n_frames"][k] = m.sum()
            out["lifetime"][k] = m.sum() * dt
            out["max_diameter"][k] = np.nanmax(vt["diameter"][m])
            for key, c in maxima.items():
                vals = vt[c][m]
                if np.isfinite(vals).any():
                    out[key][k] = np.nanmax(vals)
        return out

    def at(self, time=None):
        """Indices of the vortices of the frame nearest ``time`` (default time_of_interest),
        largest diameter first."""
        time = self.time_of_interest if time is None else time
        r = self.results
        if not len(r.time):
            return np.zeros(0, dtype=int)
        f = int(np.nanargmin(np.abs(r.time - time)))
        idx = np.nonzero(r.vortices["frame"] == f)[0]
        return idx[np.argsort(-r.vortices["diameter"][idx])]

    def summary(self):
        r = self.results
        vt = r.vortices
        out = {"time_of_interest": self.time_of_interest, "n_vortices": int(len(vt["x"])),
               "frames": int(self.n_frames),
               "mean_count": float(np.mean(r.count)) if len(r.count) else 0.0}
        if len(vt["x"]):
            out["median_diameter"] = float(np.nanmedian(vt["diameter"]))
            out["median_v_theta"] = float(np.nanmedian(vt["v_theta"]))
            out["median_shear_rate"] = float(np.nanmedian(vt["shear_rate"]))
            out["location_fractions"] = {name: float(np.mean(vt["location"] == name))
                                         for name in LOCATION_NAMES.values()}
            out["boundary_fraction"] = float(np.mean(vt["n_grains"] >= 2))
        tr = r.tracks
        multi = tr["n_frames"] >= 2
        out["n_tracks"] = int(len(tr["track"]))
        out["median_lifetime"] = float(np.median(tr["lifetime"][multi])) if multi.any() else (
            float(self.params.frame_interval) if len(tr["track"]) else np.nan)
        out["max_lifetime"] = float(tr["lifetime"].max()) if len(tr["track"]) else np.nan
        # R4: the mean d of the 3 largest per frame, median over the frames with the front in
        out["largest3_diameter"], out["largest3_frames"] = largest_diameter(
            r.largest_per_frame, r.front_inside)
        out["frames_front_inside"] = int(np.sum(r.front_inside))
        snap = self.at()
        out["snapshot"] = []
        for i in snap[:5]:
            item = {k: (vt[k][i].item() if hasattr(vt[k][i], "item") else vt[k][i])
                    for k in ("time", "x", "height", "diameter", "v_theta", "rim_speed_local",
                              "rim_speed_lab", "shear_rate", "core_radius", "location",
                              "sign", "track")}
            # R3: the speed readings over the vortex's lifetime (the largest over its track)
            t = int(np.searchsorted(tr["track"], vt["track"][i]))
            item["track_frames"] = int(tr["n_frames"][t])
            for c in ("v_theta", "rim_speed_local", "rim_speed_lab"):
                item[f"track_{c}"] = float(tr[f"max_{c}"][t])
            out["snapshot"].append(item)
        if len(snap):
            out["snapshot_median_diameter"] = float(np.median(vt["diameter"][snap]))
            out["snapshot_count"] = int(len(snap))
        return out

"""The vortex fit's compiled residual and Jacobian (dm2tools.analysis._lamboseen, built from
tools/dm2tools/analysis/_lamboseen.c by tools/setup.py) against the numpy code they replace
(_LambOseenFit.residual_numpy, jacobian_numpy), on random and degenerate inputs and through
whole fits; and the numpy code takes over when the module is missing.

The two are two implementations of the same operations: they agree within a tolerance, not
bit for bit. Where they differ is exp and expm1: the C code calls the C library's, numpy calls
its own vectorised routines where the CPU has AVX-512 (numpy picks them at run time;
NPY_ENABLE_CPU_FEATURES restricts it), which differ from the C library's by at most 1 ulp
(measured: 1.0 ulp at most, in 5 % of 160,000 arguments; with numpy held to AVX2 they are the
C library's). The tolerances below are derived from the differences measured with the AVX-512
routines (2026-12-21, Intel Xeon with AVX-512 FP16, numpy 2.4.6):

- residual: 18 eps of |r| + |data| at most (the operations after exp, each rounded, on terms of
  the size of the model and the data): asserted at RTOL = 1e-13 = 450 eps;
- Jacobian: 5.2 eps of the largest value of its column: asserted at RTOL;
- whole fits (120, from three starts): parameters 1.1e-12 of the fit's own scale (x_scale),
  residuals 4.6e-14 of the largest velocity: asserted at FIT_RTOL = 1e-9 of x_scale and 1e-11
  of the largest velocity. Two fits from the same start that differ by round-off end within the
  fit's convergence tolerance (xtol = 1e-8) of one minimum; 1e-9 is 10x inside that, 1000x
  above what was measured.

A slip in either implementation (a factor, a sign, a term left out) changes a residual or a
Jacobian column by a part in ten or more, 1e12 times these tolerances.
"""

import ctypes
import ctypes.util
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from dm2tools.analysis import vortices
from dm2tools.analysis.vortices import _LambOseenFit

compiled = pytest.mark.skipif(vortices._lamboseen is None,
                              reason="dm2tools.analysis._lamboseen is not built")
TOOLS = Path(__file__).resolve().parents[2] / "tools"


def test_the_compiled_module_is_built():
    """tools/setup builds it (optional in tools/setup.py, so a failed compile would go
    unnoticed but for this: the fit falls back to numpy, the same numbers 2.5x slower)."""
    assert vortices._lamboseen is not None, \
        "dm2tools.analysis._lamboseen missing: tools/setup (or pip install -e tools) builds it"


def test_numpy_exp_and_expm1_within_one_ulp_of_the_c_library_s():
    """The premise of the tolerances: numpy's float64 exp and expm1 (whichever vector code
    numpy picked on this CPU) are within 1 ulp of the C library's, which the compiled code
    calls."""
    libm = ctypes.CDLL(ctypes.util.find_library("m"))
    rng = np.random.default_rng(3)
    x = np.concatenate([-rng.exponential(2.0, 4000), -rng.uniform(0, 1e-4, 1000),
                        rng.uniform(-745, 709, 1000), rng.uniform(-20, 5, 4000),
                        [0.0, -0.0, -1e-300, 1e-300]])
    for name in ("exp", "expm1"):
        fn = getattr(libm, name)
        fn.restype, fn.argtypes = ctypes.c_double, [ctypes.c_double]
        ref = np.array([fn(float(t)) for t in x])
        got = getattr(np, name)(x)
        assert np.all(np.abs(got - ref) <= np.spacing(np.abs(ref))), name


def problem(n=150, seed=0, spread=4e-6):
    """Element offsets and velocities around a guess: a noisy Lamb-Oseen vortex in a flow."""
    rng = np.random.default_rng(seed)
    dx, dy = rng.uniform(-spread, spread, (2, n))
    rc = 1.5e-6
    r2 = dx * dx + dy * dy
    f = 40.0 / 0.6382 * rc / r2 * (-np.expm1(-r2 / rc ** 2))
    u = -f * dy + 20.0 + rng.normal(0, 2.0, n)
    v = f * dx - 89.0 + rng.normal(0, 2.0, n)
    return dx, dy, u, v, 1.3e-6


def params(rng, rc0=1.3e-6):
    return np.array([rng.normal(0, 1e-6), rng.normal(0, 1e-6), rng.normal(0, 6e-4),
                     rng.normal(0, 0.5), rng.normal(20, 5), rng.normal(-89, 5),
                     rng.normal(0, 1e6), rng.normal(0, 1e6), rng.normal(0, 1e6)])


def both(dx, dy, u, v, rc0):
    return (_LambOseenFit(dx, dy, u, v, rc0, compiled=False),
            _LambOseenFit(dx, dy, u, v, rc0, compiled=True))


#: residual and Jacobian, compiled against numpy: relative tolerance (see the module's text)
RTOL = 1e-13
#: whole fits: parameters relative to x_scale (residuals: FIT_RES_RTOL of the largest velocity)
FIT_RTOL = 1e-9
FIT_RES_RTOL = 1e-11


def assert_close(ref, fit, p):
    """The compiled residual and Jacobian at p within RTOL of the numpy ones: the residual of
    |r| + |data|, each Jacobian column of its largest value; NaN and infinity at the same
    places, with the same signs."""
    r, rc = ref.residual(p), fit.residual(p)
    J, Jc = ref.jacobian(p), fit.jacobian(p)
    assert rc.dtype == r.dtype and rc.shape == r.shape and Jc.shape == J.shape
    data = np.abs(np.concatenate([ref.u, ref.v]))
    _assert_within(r, rc, RTOL * (np.abs(r) + data), "residual")
    for col in range(9):
        finite = np.isfinite(J[col])
        scale = np.abs(J[col][finite]).max() if finite.any() else 0.0
        _assert_within(J[col], Jc[col], RTOL * scale, ("jacobian", col))


def _assert_within(a, b, tol, what):
    bad_a, bad_b = ~np.isfinite(a), ~np.isfinite(b)
    assert np.array_equal(bad_a, bad_b), (what, np.flatnonzero(bad_a != bad_b)[:5])
    assert np.array_equal(a[bad_a], b[bad_b], equal_nan=True), what    # same inf, same signs
    ok = ~bad_a
    diff = np.abs(a[ok] - b[ok])
    tol = np.broadcast_to(tol, a.shape)[ok]
    assert np.all(diff <= tol), (what, np.flatnonzero(diff > tol)[:5],
                                 np.max(diff / np.maximum(tol, 1e-300)))


def test_the_tolerance_catches_a_slip(monkeypatch):
    """A factor 2 in the vortex term of the numpy residual, or a sign in a Jacobian column,
    is far outside RTOL (the comparison can fail)."""
    ref, fit = both(*problem(n=120, seed=2))
    p = params(np.random.default_rng(1))
    assert_close(ref, fit, p)
    honest = _LambOseenFit.residual_numpy

    def slipped(self, q):
        q = np.array(q, dtype=float)
        q[2] *= 2.0
        return honest(self, q)

    monkeypatch.setattr(_LambOseenFit, "residual_numpy", slipped)
    ref2, fit2 = both(*problem(n=120, seed=2))
    with pytest.raises(AssertionError):
        assert_close(ref2, fit2, p)
    monkeypatch.setattr(_LambOseenFit, "residual_numpy", honest)
    honest_j = _LambOseenFit.jacobian_numpy

    def slipped_j(self, q):
        JT = honest_j(self, q).copy()
        JT[3] = -JT[3]
        return JT

    monkeypatch.setattr(_LambOseenFit, "jacobian_numpy", slipped_j)
    ref3, fit3 = both(*problem(n=120, seed=2))
    with pytest.raises(AssertionError):
        assert_close(ref3, fit3, p)


@compiled
def test_residual_and_jacobian_on_random_points():
    rng = np.random.default_rng(11)
    for seed in range(6):
        ref, fit = both(*problem(n=int(rng.integers(12, 400)), seed=seed))
        for _ in range(40):
            assert_close(ref, fit, params(rng))


@compiled
def test_residual_and_jacobian_at_degenerate_points():
    rng = np.random.default_rng(5)
    dx, dy, u, v, rc0 = problem(n=200, seed=1)
    # elements exactly at the centre (r2 = 0: f = 0 in the residual, the series in the
    # Jacobian), and very close to it (x < 1e-4, the series) next to ordinary ones
    dx[:3], dy[:3] = 0.3e-6, -0.2e-6
    dx[3:20] = 0.3e-6 + rng.normal(0, 1e-9, 17)
    dy[3:20] = -0.2e-6 + rng.normal(0, 1e-9, 17)
    ref, fit = both(dx, dy, u, v, rc0)
    for p in (params(rng), params(rng)):
        p[:2] = 0.3e-6, -0.2e-6
        assert_close(ref, fit, p)
        q = p.copy()
        q[2] = 0.0                           # gam = 0: column 2 is 0 (after one that is not)
        assert_close(ref, fit, q)
        assert not fit.jacobian(q)[2].any()
        q[3] = 40.0                          # a huge core: x < 1e-4 everywhere
        assert_close(ref, fit, q)
        q[3] = -40.0                         # a vanishing core: exp(-x) underflows
        assert_close(ref, fit, q)
        for bad in (np.nan, np.inf):         # what a diverging step may try
            q = p.copy()
            q[0] = bad
            assert_close(ref, fit, q)
            q = p.copy()
            q[2] = bad
            assert_close(ref, fit, q)
    # a single element, at the centre
    ref, fit = both(np.zeros(1), np.zeros(1), np.ones(1), np.ones(1), rc0)
    assert_close(ref, fit, np.zeros(9))
    assert_close(ref, fit, np.ones(9))


@compiled
def test_the_cache_of_the_vortex_terms_follows_the_parameters():
    """residual and jacobian at alternating points (MINPACK asks for the Jacobian where it
    last evaluated the residual, but nothing may depend on it); each residual a new array
    (scipy's wrapper keeps the first one as MINPACK's fvec), the Jacobian's constant rows
    kept."""
    rng = np.random.default_rng(8)
    ref, fit = both(*problem(n=90, seed=4))
    ps = [params(rng) for _ in range(4)]
    first = fit.residual(ps[0])
    kept = first.copy()
    for p in (ps[1], ps[0], ps[2], ps[2], ps[3], ps[1]):
        assert_close(ref, fit, p)
        q = p.copy()
        q[4:] += 1.0                         # the background only: the cached terms stay
        assert_close(ref, fit, q)
    assert np.array_equal(first, kept)
    assert fit.residual(ps[0]) is not fit.residual(ps[0])


def fits(seed):
    """A few vortex fits like measure_vortex's: start at the guess, the guess moved, and a
    start from which the fit gives up (max_nfev)."""
    dx, dy, u, v, rc0 = problem(n=160, seed=seed)
    p0 = [0.0, 0.0, 2 * np.pi * rc0 * 40 / 0.6382, 0.0, u.mean(), v.mean(), 0.0, 0.0, 0.0]
    xs = [1.5e-6, 1.5e-6, p0[2], 1.0, 40.0, 40.0] + [40.0 / 4e-6] * 3
    moved = list(p0)
    moved[:4] = 1.2e-6, -0.9e-6, -0.5 * p0[2], 1.5
    return (dx, dy, u, v, rc0), [(p0, xs, {}), (moved, xs, {}), (moved, xs, {"max_nfev": 2})]


@compiled
@pytest.mark.parametrize("seed", range(4))
def test_a_whole_fit_is_the_same_within_its_tolerance(seed):
    data, starts = fits(seed)
    vmax = np.abs(np.concatenate(data[2:4])).max()
    for p0, xs, kw in starts:
        p, res, ok = _LambOseenFit(*data, compiled=False).fit(p0, xs, **kw)
        pc, resc, okc = _LambOseenFit(*data, compiled=True).fit(p0, xs, **kw)
        assert ok == okc
        assert np.all(np.abs(p - pc) <= FIT_RTOL * np.abs(xs)), (p - pc) / np.abs(xs)
        assert np.all(np.abs(res - resc) <= FIT_RES_RTOL * vmax)
    assert not _LambOseenFit(*data).fit(*starts[2][:2], max_nfev=2)[2]


def test_a_whole_fit_is_the_same_in_one_implementation():
    """Within one implementation and one process the fit is deterministic: bit for bit."""
    data, starts = fits(1)
    for compiled_ in ([False, True] if vortices._lamboseen is not None else [False]):
        for p0, xs, kw in starts:
            a = _LambOseenFit(*data, compiled=compiled_).fit(p0, xs, **kw)
            b = _LambOseenFit(*data, compiled=compiled_).fit(p0, xs, **kw)
            assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1]) and a[2] == b[2]


def test_without_the_module_the_numpy_code_fits(monkeypatch):
    data, starts = fits(0)
    monkeypatch.setattr(vortices, "_lamboseen", None)
    fit = _LambOseenFit(*data)
    assert not fit.compiled
    assert fit.residual.__func__ is _LambOseenFit.residual_numpy
    assert fit.jacobian.__func__ is _LambOseenFit.jacobian_numpy
    with pytest.raises(ImportError):
        _LambOseenFit(*data, compiled=True)
    p, res, ok = fit.fit(*starts[0][:2])
    assert ok and 1e-6 < 1.3e-6 * np.exp(p[3]) < 2e-6


def test_the_package_imports_and_finds_vortices_without_the_module():
    """As where tools/setup.py could not compile it: the import of _lamboseen fails, the
    vortex search runs on the numpy code (and finds the vortex of a synthetic field)."""
    code = """
import sys
sys.modules["dm2tools.analysis._lamboseen"] = None     # import fails, as when not built
import numpy as np
from dm2tools.analysis import vortices
from dm2tools.synthetic import hex_lattice, lamb_oseen_field
assert vortices._lamboseen is None
pos = hex_lattice(60, 30)
vel = lamb_oseen_field(pos, [(15.3e-6, 20.7e-6, 2.0e-6, 40.0, 1)], background=(20.0, -89.0),
                       width=60e-6)
vel += np.random.default_rng(0).normal(0, 2.0, vel.shape)
found, _, _, _ = vortices.find_vortices(pos, vel, 0.0, 60e-6, 0.0, pos[:, 1].max())
assert len(found) == 1 and abs(found[0]["x"] - 15.3e-6) < 1e-6, found
print("ok")
"""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(TOOLS)] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]))
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env=env, timeout=300)
    assert proc.returncode == 0 and proc.stdout.strip() == "ok", proc.stderr[-3000:]

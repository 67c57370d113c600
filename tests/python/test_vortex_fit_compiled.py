"""The vortex fit's compiled residual and Jacobian (dm2tools.analysis._lamboseen, built from
tools/dm2tools/analysis/_lamboseen.c by tools/setup.py) against the numpy code they replace
(_LambOseenFit.residual_numpy, jacobian_numpy): equal bit for bit (np.array_equal, no
tolerance) on random and degenerate inputs and through whole fits, so that the analysis'
metrics do not depend on which one ran; and the numpy code takes over when the module is
missing.

The premise of the bit identity: numpy's float64 exp and expm1 are the C library's (numpy
has its own vectorised float64 exp only with AVX-512), checked first here, so that a machine
where it does not hold fails on that and not on a puzzling difference of the fits.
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


def test_numpy_exp_and_expm1_are_the_c_library_s():
    libm = ctypes.CDLL(ctypes.util.find_library("m"))
    rng = np.random.default_rng(3)
    x = np.concatenate([-rng.exponential(2.0, 4000), -rng.uniform(0, 1e-4, 1000),
                        rng.uniform(-745, 709, 1000), [0.0, -0.0, -1e-300, 1e-300]])
    for name in ("exp", "expm1"):
        fn = getattr(libm, name)
        fn.restype, fn.argtypes = ctypes.c_double, [ctypes.c_double]
        ref = np.array([fn(float(t)) for t in x])
        assert np.array_equal(getattr(np, name)(x), ref), name
        assert all(getattr(np, name)(t) == r for t, r in zip(x[::50], ref[::50])), name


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


def assert_same(ref, fit, p):
    r, rc = ref.residual(p), fit.residual(p)
    J, Jc = ref.jacobian(p), fit.jacobian(p)
    assert rc.dtype == r.dtype and rc.shape == r.shape and Jc.shape == J.shape
    assert np.array_equal(r, rc, equal_nan=True), np.flatnonzero(r != rc)[:5]
    for col in range(9):
        assert np.array_equal(J[col], Jc[col], equal_nan=True), (col, np.flatnonzero(
            J[col] != Jc[col])[:5])


@compiled
def test_residual_and_jacobian_bit_for_bit_on_random_points():
    rng = np.random.default_rng(11)
    for seed in range(6):
        ref, fit = both(*problem(n=int(rng.integers(12, 400)), seed=seed))
        for _ in range(40):
            assert_same(ref, fit, params(rng))


@compiled
def test_residual_and_jacobian_bit_for_bit_at_degenerate_points():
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
        assert_same(ref, fit, p)
        q = p.copy()
        q[2] = 0.0                           # gam = 0: column 2 is 0 (after one that is not)
        assert_same(ref, fit, q)
        assert not fit.jacobian(q)[2].any()
        q[3] = 40.0                          # a huge core: x < 1e-4 everywhere
        assert_same(ref, fit, q)
        q[3] = -40.0                         # a vanishing core: exp(-x) underflows
        assert_same(ref, fit, q)
        for bad in (np.nan, np.inf):         # what a diverging step may try
            q = p.copy()
            q[0] = bad
            assert_same(ref, fit, q)
            q = p.copy()
            q[2] = bad
            assert_same(ref, fit, q)
    # a single element, at the centre
    ref, fit = both(np.zeros(1), np.zeros(1), np.ones(1), np.ones(1), rc0)
    assert_same(ref, fit, np.zeros(9))
    assert_same(ref, fit, np.ones(9))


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
        assert_same(ref, fit, p)
        q = p.copy()
        q[4:] += 1.0                         # the background only: the cached terms stay
        assert_same(ref, fit, q)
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
def test_a_whole_fit_is_the_same_bit_for_bit(seed):
    data, starts = fits(seed)
    for p0, xs, kw in starts:
        p, res, ok = _LambOseenFit(*data, compiled=False).fit(p0, xs, **kw)
        pc, resc, okc = _LambOseenFit(*data, compiled=True).fit(p0, xs, **kw)
        assert ok == okc
        assert np.array_equal(p, pc) and np.array_equal(res, resc)
    assert not _LambOseenFit(*data).fit(*starts[2][:2], max_nfev=2)[2]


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

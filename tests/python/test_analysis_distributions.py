"""Grain velocity distributions and their relaxation to a Maxwellian (R10).

* The per-grain statistics, computed for all grains at once from sums of powers, equal
  scipy.stats' skew, kurtosis and normaltest (to 1e-9).
* Maxwellian (Gaussian) samples of a grain's size (113 elements, the paper's grains) pass the
  test at the 5 % level about 95 % of the time (we require >= 88 % of 400 grains: the binomial
  3-sigma band); skewed ones (a gamma law of shape 2, skewness 1.4, and a two-valued
  "partly-accelerated" mixture as in the rising front) fail it >= 90 % of the time.
* A synthetic specimen whose grains are skewed within l = 20 um behind a front and Gaussian
  farther: the relaxation length comes out within one 6 um bin of 20 um (the binning's
  resolution).
"""

import numpy as np
import pytest
from scipy import stats

from dm2tools.analysis.distributions import (GrainVelocityDistributions, grain_moments,
                                             normality_k2, relaxation_length)
from dm2tools.rundir import RunDir
from dm2tools.synthetic import (MATERIAL_KEYS, hex_lattice, voronoi_grains, write_dump,
                                write_run_json)

N = 113


def grain_stats(samples):
    """grain_moments + normality_k2 on a (G, N) array of samples, as 1-D inputs."""
    g = np.repeat(np.arange(samples.shape[0]), samples.shape[1])
    n, mean, std, g1, g2 = grain_moments(g, samples.ravel(), samples.shape[0])
    k2, p = normality_k2(n, g1, g2)
    return mean, std, g1, g2, k2, p


def test_moments_and_k2_equal_scipy():
    rng = np.random.default_rng(0)
    samples = rng.gamma(3.0, 2.0, size=(50, N))
    mean, std, g1, g2, k2, p = grain_stats(samples)
    assert np.allclose(mean, samples.mean(axis=1))
    assert np.allclose(std, samples.std(axis=1))
    assert np.allclose(g1, stats.skew(samples, axis=1), rtol=1e-9)
    assert np.allclose(g2, stats.kurtosis(samples, axis=1), rtol=1e-9)
    ref = stats.normaltest(samples, axis=1)
    assert np.allclose(k2, ref.statistic, rtol=1e-9)
    assert np.allclose(p, ref.pvalue, rtol=1e-7, atol=1e-300)


def test_maxwellian_samples_pass_and_skewed_fail():
    rng = np.random.default_rng(1)
    gauss = rng.normal(89.0, 5.0, size=(400, N))
    skewed = 89.0 + 5.0 * rng.gamma(2.0, 1.0, size=(400, N))
    # in the front: part of the elements already at ~v, the others still near 0
    front = np.where(rng.random((400, N)) < 0.6, rng.normal(80, 5, (400, N)),
                     rng.normal(10, 5, (400, N)))
    assert np.mean(grain_stats(gauss)[5] >= 0.05) >= 0.88
    assert np.mean(grain_stats(skewed)[5] < 0.05) >= 0.90
    assert np.mean(grain_stats(front)[5] < 0.05) >= 0.90


def test_relaxation_length_from_pooled_grains():
    d = np.repeat(np.arange(-3, 60, 3.0), 20) * 1e-6
    maxwellian = d > 20e-6
    length, centres, frac, counts = relaxation_length(d, maxwellian, 6e-6)
    # bins of 6 um: [18, 24) is half relaxed (0.5), [24, 30) all; 0.2 is crossed at
    # 21 + (0.5 - 0.2) / 0.5 x 6 = 24.6 um, within a bin of the true 20 um
    assert length == pytest.approx(24.6e-6)
    assert np.all(frac[centres < 18e-6] == 1.0)
    # never relaxing: undefined
    assert np.isnan(relaxation_length(d, np.zeros_like(maxwellian), 6e-6)[0])


@pytest.fixture(scope="module")
def relaxing_run(tmp_path_factory):
    """Front at 48 um (frames 0-5, moving 2 um per frame); within 20 um behind it each grain's
    u_y is skewed (v + 4 (Exp(1) - 1) m/s), farther it is Gaussian (v, 4 m/s)."""
    path = tmp_path_factory.mktemp("relax")
    rng = np.random.default_rng(5)
    pos = hex_lattice(60, 36, y0=0.5e-6)
    width = 60e-6
    mol = voronoi_grains(pos, 40, width, rng)
    v, l_true = 89.0, 20e-6
    frames = []
    for k in range(6):
        front = 48e-6 + 2e-6 * k
        grains = np.unique(mol)
        cy = np.array([pos[mol == g, 1].mean() for g in grains])
        skewed_grain = dict(zip(grains, (front - cy) < l_true))
        skew = np.array([skewed_grain[g] for g in mol])
        u = np.where(skew, v + 4.0 * (rng.exponential(1.0, len(pos)) - 1.0),
                     rng.normal(v, 4.0, len(pos)))
        u = np.where(pos[:, 1] < front, u, 0.0)
        frames.append((k * 50, {"x": pos[:, 0], "y": pos[:, 1], "vx": np.zeros(len(pos)),
                                "vy": u - v, "mol": mol}))
    write_dump(path / "dump.lammpstrj.gz", frames, (0, width, 0, pos[:, 1].max() + 1e-9))
    write_run_json(path / "run.json", v=v, dt=1e-11, dump_every=50, y_wall=-1e-6, width=width,
                   **MATERIAL_KEYS)
    return path, l_true


def test_relaxation_length_of_a_synthetic_specimen(relaxing_run):
    path, l_true = relaxing_run
    run = RunDir(path)
    gd = GrainVelocityDistributions(run.universe, run.params, run.reference, time=1e-9).run()
    r = gd.results
    assert np.all(np.isfinite(r.front))
    assert r.relaxation_length == pytest.approx(l_true, abs=6e-6)
    s = gd.summary(shock_speed=4000.0)
    assert s["relaxation_time"] == pytest.approx(r.relaxation_length / 4000.0)
    # grain A straddles the front (not Maxwellian), C is beyond l (Maxwellian)
    assert not s["grains"]["A"]["maxwellian"]
    assert s["grains"]["C"]["maxwellian"]
    assert s["grains"]["C"]["distance_behind_front"] > l_true - 6e-6
    assert len(r.samples["C"]) == s["grains"]["C"]["n"]


def test_chosen_grains(relaxing_run):
    path, _ = relaxing_run
    run = RunDir(path)
    gd0 = GrainVelocityDistributions(run.universe, run.params, run.reference, time=1e-9).run()
    chosen = [int(g) for g in gd0.results.grains[[0, 5, 10]]]
    gd = GrainVelocityDistributions(run.universe, run.params, run.reference, time=1e-9,
                                    grains=chosen).run()
    s = gd.summary()
    assert [s["grains"][k]["grain"] for k in "ABC"] == chosen
    with pytest.raises(ValueError, match="three molecule ids"):
        GrainVelocityDistributions(run.universe, run.params, run.reference, grains=[1, 2])
    with pytest.raises(ValueError, match="grain 999"):
        GrainVelocityDistributions(run.universe, run.params, run.reference,
                                   grains=[chosen[0], chosen[1], 999]).run()


# ---------------------------------------------------------------------------------------------
# the grain's own flow removed before the test (lammps-pkg-dm2/doc/model.md §8, R10)

WIDTH = 96e-6


def grain_patch(n=N, angle=0.5, aspect=1.5):
    """The n elements of a hexagonal packing nearest its centre in the metric of an ellipse
    (axes ratio ``aspect``, turned by ``angle``): an oblique grain, whose positions are
    correlated in x and y (so the fit's cross terms matter). Offsets from the patch's centre."""
    lat = hex_lattice(24, 14)
    d = lat - lat.mean(axis=0)
    c, s = np.cos(angle), np.sin(angle)
    a, b = c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]
    return d[np.argsort((a / aspect) ** 2 + b * b)[:n]]


def grains(kind, count, rng):
    """``count`` grains of N elements, alternately across the periodic edge x = 0 and inside:
    positions (count N, 2) wrapped into [0, WIDTH), velocities (count N, 2), grain index, and
    the positions unwrapped (count, N, 2), relative to each grain's centre.

    gradient: u = (10, 89) m/s + G (x - x_c) with G = [[1.5, -2], [2.5, -1]] 1e6 1/s (24 m/s
    across a grain: strain and rotation) + 1 m/s of Gaussian noise; maxwell: Gaussian, 3 m/s;
    two-peak: each element (at random, spatially mixed) at 89 - 6 or 89 + 6 m/s, + 3 m/s
    Gaussian."""
    patch = grain_patch()
    G = np.array([[1.5e6, -2.0e6], [2.5e6, -1.0e6]])
    pos, vel = [], []
    for g in range(count):
        centre = np.array([0.0 if g % 2 == 0 else 40e-6, 30e-6 + 13e-6 * (g % 5)])
        p = patch + centre
        p[:, 0] = np.mod(p[:, 0], WIDTH)
        u = np.column_stack([rng.normal(0, 3, N), rng.normal(89, 3, N)])
        if kind == "gradient":
            u = np.array([10.0, 89.0]) + patch @ G.T + rng.normal(0, 1.0, (N, 2))
        elif kind == "two-peak":
            u[:, 1] = np.where(rng.random(N) < 0.5, 83.0, 95.0) + rng.normal(0, 3, N)
        pos.append(p)
        vel.append(u)
    return (np.concatenate(pos), np.concatenate(vel), np.repeat(np.arange(count), N),
            np.broadcast_to(patch, (count, N, 2)))


def known_normal_rate(kind, count, rng):
    """The fraction of ``count`` fresh grains of ``kind`` whose u_y less its least-squares
    affine field passes the normality test at 5 %, by an independent implementation: numpy's
    lstsq on the unwrapped positions and scipy.stats.normaltest."""
    _, vel, _, rel = grains(kind, count, rng)
    u = vel[:, 1].reshape(count, N)
    a = np.concatenate([np.ones((count, N, 1)), rel], axis=2)
    res = np.array([u[g] - a[g] @ np.linalg.lstsq(a[g], u[g], rcond=None)[0]
                    for g in range(count)])
    return np.mean(stats.normaltest(res, axis=1).pvalue >= 0.05)


def test_affine_residual_removes_a_linear_field_exactly():
    """Oblique grains, half of them across the periodic edge, whose velocity is exactly
    u0 + G (x - x_c) with a different G per grain (both rows, strain and rotation): the
    residual is zero to round-off (1e-9 m/s of ~100 m/s) and G comes back to 1e-9. Slips it
    catches (each tried): the x positions not unwrapped across the edge, the mean removed but
    not the gradient, the x column of G left out, a sign of the 2x2 solve's cross term."""
    from dm2tools.analysis.distributions import grain_affine_residual

    rng = np.random.default_rng(6)
    patch = grain_patch()
    count = 20
    Gs = rng.normal(0, 2e6, (count, 2, 2))
    pos, vel = [], []
    for g in range(count):
        p = patch + [0.0 if g % 2 == 0 else 40e-6, 30e-6]
        p[:, 0] = np.mod(p[:, 0], WIDTH)
        pos.append(p)
        vel.append(rng.normal(0, 50, 2) + [0, 89] + patch @ Gs[g].T)
    group = np.repeat(np.arange(count), N)
    res, G = grain_affine_residual(group, np.concatenate(pos), np.concatenate(vel), count,
                                   WIDTH)
    assert np.max(np.abs(res)) < 1e-9
    np.testing.assert_allclose(G, Gs, rtol=1e-9, atol=1e-9 * 2e6)


def test_classification_rates_after_the_affine_removal():
    """400 synthetic grains of 113 elements of each kind (see ``grains``) classified by the
    criterion of R10 (the test of u_y less the grain's affine field): a pure linear gradient
    plus small Gaussian noise and a Maxwellian are normal (Maxwellian) at the test's acceptance
    rate 1 - size (~0.95), a two-peaked distribution is non-normal at the test's power (~0.997);
    the former criterion (the raw u_y) calls the gradient's grains non-normal.

    Known rates: measured on 5000 fresh grains of each kind by an independent implementation
    (known_normal_rate: lstsq on the unwrapped positions, scipy.stats.normaltest). Tolerance:
    both counts are binomial; the module's rate over 400 grains must lie within 3 standard
    deviations of their difference, 3 sqrt(p (1 - p) (1/400 + 1/5000)), plus half a grain
    (+- 0.037 for the acceptance rates; at most 5 of the 400 two-peaked grains accepted).

    Slips it catches (each tried): only the mean removed (the former test: the gradient's
    grains all non-normal), the x column of the gradient left out, no unwrapping across the
    periodic edge (the half of the grains there non-normal), a sign of the 2x2 solve's cross
    term (the oblique grains' gradient half removed)."""
    from dm2tools.analysis.distributions import grain_affine_residual

    rng = np.random.default_rng(3)
    count, fresh = 400, 5000
    for kind in ("gradient", "maxwell", "two-peak"):
        want = known_normal_rate(kind, fresh, rng)
        pos, vel, group, _ = grains(kind, count, rng)
        res, _ = grain_affine_residual(group, pos, vel, count, WIDTH)
        n, _, _, g1, g2 = grain_moments(group, res[:, 1], count)
        got = np.mean(normality_k2(n, g1, g2)[1] >= 0.05)
        tol = 3 * np.sqrt(want * (1 - want) * (1 / count + 1 / fresh)) + 0.5 / count
        assert got == pytest.approx(want, abs=tol), (kind, want)
        assert (want > 0.9) if kind != "two-peak" else (want < 0.01)      # as designed
        if kind == "gradient":             # the raw u_y: the flat histogram of the gradient
            n, _, _, g1, g2 = grain_moments(group, vel[:, 1], count)
            assert np.mean(normality_k2(n, g1, g2)[1] >= 0.05) < 0.05


@pytest.fixture(scope="module")
def flowing_run(tmp_path_factory):
    """relaxing_run with each grain's own flow on top: every grain behind the front moves with
    its own random velocity gradient (strain and rotation, 3e6 1/s: ~30 m/s across a grain)
    about its centroid; within 20 um behind the front its scatter is skewed, farther it is
    Gaussian (4 m/s)."""
    path = tmp_path_factory.mktemp("flow")
    rng = np.random.default_rng(7)
    pos = hex_lattice(60, 36, y0=0.5e-6)
    width = 60e-6
    mol = voronoi_grains(pos, 40, width, rng)
    grains_ = np.unique(mol)
    gi = np.searchsorted(grains_, mol)
    first = np.unique(gi, return_index=True)[1]
    dx = np.mod(pos[:, 0] - pos[first[gi], 0] + width / 2, width) - width / 2
    rel = np.column_stack([dx, pos[:, 1]])
    for c in range(2):
        rel[:, c] -= (np.bincount(gi, rel[:, c]) / np.bincount(gi))[gi]
    G = rng.normal(0, 3e6, (len(grains_), 2, 2))
    flow = np.einsum("nij,nj->ni", G[gi], rel)
    v, l_true = 89.0, 20e-6
    cy = np.array([pos[mol == g, 1].mean() for g in grains_])
    frames = []
    for k in range(6):
        front = 48e-6 + 2e-6 * k
        skew = ((front - cy) < l_true)[gi]
        u = np.where(skew, v + 4.0 * (rng.exponential(1.0, len(pos)) - 1.0),
                     rng.normal(v, 4.0, len(pos))) + flow[:, 1]
        ux = rng.normal(0, 4.0, len(pos)) + flow[:, 0]
        behind = pos[:, 1] < front
        u, ux = np.where(behind, u, 0.0), np.where(behind, ux, 0.0)
        frames.append((k * 50, {"x": pos[:, 0], "y": pos[:, 1], "vx": ux, "vy": u - v,
                                "mol": mol}))
    write_dump(path / "dump.lammpstrj.gz", frames, (0, width, 0, pos[:, 1].max() + 1e-9))
    write_run_json(path / "run.json", v=v, dt=1e-11, dump_every=50, y_wall=-1e-6, width=width,
                   **MATERIAL_KEYS)
    return path, l_true


def test_relaxation_length_with_the_grains_own_flow(flowing_run):
    """With every grain in its own velocity gradient, the relaxation length still comes out
    within one 6 um bin of the true 20 um (as test_relaxation_length_of_a_synthetic_specimen
    without the flow), while the former criterion finds none (the gradients' flat histograms
    fail the test however far behind). Slips it catches (each tried): the mean removed but not
    the gradient (no l), the x column of the gradient left out, the analysis testing the
    residual of vx instead of that of u_y (l at the front)."""
    path, l_true = flowing_run
    run = RunDir(path)
    gd = GrainVelocityDistributions(run.universe, run.params, run.reference, time=1e-9).run()
    r = gd.results
    assert r.relaxation_length == pytest.approx(l_true, abs=6e-6)
    assert np.isnan(r.relaxation_length_raw)
    s = gd.summary(shock_speed=4000.0)
    assert s["relaxation_time_raw"] != s["relaxation_time_raw"]          # NaN
    assert s["grains"]["C"]["maxwellian"] and not s["grains"]["C"]["p_normal_raw"] >= 0.05
    assert len(r.residual_samples["C"]) == s["grains"]["C"]["n"]

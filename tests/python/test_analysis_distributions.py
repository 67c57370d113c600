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

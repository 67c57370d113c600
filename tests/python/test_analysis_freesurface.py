"""Free-surface dispersion (R5-R8) and the grain Reynolds number (R9) with known answers.

Synthetic free-surface histories: u_g(t) = 2v S((t - t0)/w) + delta_g h(t), S a tanh step
(S(0) = 1/2, so the mean crosses v exactly at t0), h a Gaussian bump peaking at t_h, and the
grains' delta_g scaled to a sample standard deviation of exactly sigma. Then
du_FS(t0) = sigma h(t0) and the largest dispersion is at t_h. Tolerances: 1 % on du_FS (linear
interpolation between samples 0.1 ns apart on a 3 ns bump), 0.02 ns on the times (the
sampling is 0.1 ns; the median time is interpolated, the time of the largest is a sample).
"""

import numpy as np
import pytest

from dm2tools.analysis.freesurface import (FreeSurfaceVelocity, first_crossing,
                                           from_grain_histories, surface_dispersion)
from dm2tools.hugoniot import COPPER, grain_reynolds
from dm2tools.rundir import MissingRunFile, RunDir, RunParams, read_fs_grains
from dm2tools.synthetic import MATERIAL_KEYS, demo_run, write_fs_grains

V = 89.0
T0, TH, SIGMA = 20e-9, 20.6e-9, 7.0     # TH inside the rise (10-90 %: T0 +- 1.1 ns)


def histories(ngrains=12, dt=1e-10, seed=0):
    t = np.arange(0, 40e-9, dt)
    rng = np.random.default_rng(seed)
    delta = rng.normal(0, 1, ngrains)
    delta = (delta - delta.mean()) / delta.std(ddof=1) * SIGMA
    h = np.exp(-((t - TH) / 3e-9) ** 2)
    u = 2 * V * 0.5 * (1 + np.tanh((t - T0) / 1e-9))[:, None] + delta[None, :] * h[:, None]
    return t, u, float(np.exp(-((T0 - TH) / 3e-9) ** 2))


def test_dispersion_at_the_median_point():
    t, u, h0 = histories()
    s = surface_dispersion(t, u, V)
    assert s.t_median == pytest.approx(T0, abs=2e-11)
    assert s.du_fs == pytest.approx(SIGMA * h0, rel=0.01)
    assert s.du_p == pytest.approx(0.5 * SIGMA * h0, rel=0.01)
    assert s.ratio == pytest.approx(0.5 * SIGMA * h0 / V, rel=0.01)
    assert s.t_max == pytest.approx(TH, abs=0.5e-10)
    assert s.du_fs_max == pytest.approx(SIGMA, rel=0.01)
    # the deviations at the median point have zero mean and that spread
    assert np.mean(s.deviations) == pytest.approx(0.0, abs=1e-9)


def test_a_larger_spread_gives_a_larger_dispersion():
    t, u, h0 = histories()
    mean = u.mean(axis=1, keepdims=True)
    s = surface_dispersion(t, mean + 2.0 * (u - mean), V)
    assert s.du_fs == pytest.approx(2 * SIGMA * h0, rel=0.01)


def test_first_crossing_interpolates():
    assert first_crossing([0, 1, 2], [0, 10, 20], 15) == pytest.approx(1.5)
    assert np.isnan(first_crossing([0, 1], [0, 1], 5))


def test_fs_grains_file_round_trip(tmp_path):
    t, u, h0 = histories(dt=1e-10)
    steps = np.round(t / 1e-11).astype(int)
    grains = np.arange(101, 113)
    write_fs_grains(tmp_path / "fs_grains.txt", steps, grains, u - V)
    hist = read_fs_grains(tmp_path / "fs_grains.txt")
    assert list(hist.grains) == list(grains)             # the OrigID column, not the chunk
    assert hist.values.shape == (len(t), 12)
    assert hist.column == "vy"
    s = from_grain_histories(hist, RunParams(v=V, dt=1e-11, dump_every=50, width=48e-6,
                                             y_wall=0.0, **MATERIAL_KEYS))
    assert s.du_fs == pytest.approx(SIGMA * h0, rel=0.01)


def test_fs_grains_empty_chunks_are_nan(tmp_path):
    path = tmp_path / "fs_grains.txt"
    write_fs_grains(path, [0, 10], [1, 2, 3], np.array([[1.0, 2.0, 0.0], [1.5, 2.5, 0.0]]),
                    counts=np.array([4, 5, 0]))
    hist = read_fs_grains(path)
    assert list(hist.grains) == [1, 2]                   # grain 3 never had an element


def test_missing_fs_grains_names_the_file(tmp_path):
    with pytest.raises(MissingRunFile, match="fs_grains.txt"):
        read_fs_grains(tmp_path / "fs_grains.txt")


def test_free_surface_from_the_dump(tmp_path):
    """The demo run's surface elements follow the same law: the dump path gives the answer."""
    truth = demo_run(tmp_path / "demo", write_fs=False)
    run = RunDir(tmp_path / "demo")
    fs = FreeSurfaceVelocity(run.universe, run.params, run.reference).run()
    d = fs.results.dispersion
    assert len(d.grains) == truth["n_surface_grains"]
    # dump frames are 0.5 ns apart: interpolation of the bump costs ~1 %
    assert d.du_fs == pytest.approx(truth["du_fs"], rel=0.02)
    assert d.t_median == pytest.approx(truth["t_median"], abs=0.05e-9)
    assert d.t_max == pytest.approx(truth["t_max_dispersion"], abs=0.5e-9)


def test_reynolds_numbers_of_the_paper():
    """Eq. (19) with the paper's inputs gives its 0.029 and 0.87 (the check of R9 in
    lammps-pkg-dm2/doc/model.md §8)."""
    assert grain_reynolds(9130.0, 12e-6, 6.75, 25.2) == pytest.approx(0.029, abs=0.001)
    assert grain_reynolds(9480.0, 12e-6, 22.3, 2.9) == pytest.approx(0.87, abs=0.01)


def test_jump_conditions_of_copper():
    """lammps-pkg-dm2/doc/model.md §7: U_s, p, rho and Grady's eta at 89 and 250 m/s."""
    assert COPPER.shock_speed(89.0) == pytest.approx(4073, abs=1)
    assert COPPER.pressure(89.0) / 1e9 == pytest.approx(3.24, abs=0.01)
    assert COPPER.pressure(250.0) / 1e9 == pytest.approx(9.63, abs=0.01)
    assert COPPER.density(250.0) / 1e3 == pytest.approx(9.48, abs=0.01)
    assert COPPER.grady_viscosity(COPPER.pressure(89.0)) == pytest.approx(25.9, abs=0.1)


# ---------------------------------------------------------------------------------------------
# the sampling error of du_FS (R5-R9: one measurement; lammps-pkg-dm2/doc/model.md §8)


@pytest.mark.parametrize("n", [5, 6])
def test_the_sampling_error_covers_at_its_stated_rate(n):
    """du_FS is a standard deviation s over n grains; its stated error is s / sqrt(2 (n - 1)).
    On R = 20000 samples of n normal values (sigma 10), the interval s +- error holds sigma in
    a fraction that must equal the exact one for a normal population -- (n - 1) s^2 / sigma^2
    is chi^2 with n - 1 degrees of freedom, and sigma is inside when s / sigma is in
    [1/(1 + k), 1/(1 - k)], k = 1/sqrt(2 (n - 1)) -- within 4 binomial standard deviations
    (sqrt(p (1 - p) / R) = 0.0034: 0.013). That exact fraction (0.654 at n = 5, 0.660 at n = 6)
    is itself within 0.03 of the nominal one standard deviation, 0.683: the first-order error
    is what it says at these n.

    Slips this catches (tried): the error written s / sqrt(2 n) (coverage 0.62 at n = 6) or
    s / sqrt(n - 1) (0.85)."""
    from scipy.stats import chi2, norm

    from dm2tools.analysis.freesurface import std_standard_error

    reps, sigma = 20000, 10.0
    rng = np.random.default_rng(12345 + n)
    s = rng.normal(0.0, sigma, size=(reps, n)).std(axis=1, ddof=1)
    err = np.array([std_standard_error(x, n) for x in s])
    covered = float(np.mean(np.abs(s - sigma) <= err))
    k = 1.0 / np.sqrt(2.0 * (n - 1))
    exact = (chi2.cdf((n - 1) / (1 - k) ** 2, n - 1) - chi2.cdf((n - 1) / (1 + k) ** 2, n - 1))
    assert covered == pytest.approx(exact, abs=4 * np.sqrt(exact * (1 - exact) / reps))
    assert exact == pytest.approx(norm.cdf(1) - norm.cdf(-1), abs=0.03)


def test_the_metrics_carry_the_sampling_error():
    """summary(): n_median the grains with a velocity at the median point (one grain's history
    set to NaN: n falls by one), du_fs_se = du_FS / sqrt(2 (n - 1)), du_p_over_up_se = that / (2
    v), R9's re_se = Re x the same relative error, exactly. The bootstrap beside it: on n = 200
    values at the normal's quantiles (kurtosis ~3) it is the first-order error within 6 % (its
    own Monte Carlo error with 2000 resamples is 1/sqrt(2 x 2000) = 1.6 %, x 3, plus the 1 %
    the quantiles' kurtosis puts between the two); on n = 5 such values it is lower (a resample
    of 5 values repeats some), as the report says.

    Slips this catches (tried): n taken as all the grains (the NaN one counted); du_p_over_up_se
    without the 1/2 of du_p = du_FS / 2; re_se from the absolute error."""
    from scipy.stats import norm

    from dm2tools.analysis.freesurface import (bootstrap_std_error, reynolds_summary,
                                               std_standard_error)

    t, u, _ = histories(ngrains=7)
    u[:, 3] = np.nan
    s = surface_dispersion(t, u, V)
    m = s.summary()
    assert m["n_grains"] == 7 and m["n_median"] == 6
    assert m["du_fs_se"] == pytest.approx(s.du_fs / np.sqrt(10.0), rel=1e-12)
    assert m["du_fs_rse"] == pytest.approx(1 / np.sqrt(10.0), rel=1e-12)
    assert m["du_p_over_up_se"] == pytest.approx(s.du_fs / np.sqrt(10.0) / (2 * V), rel=1e-12)
    params = RunParams(v=V, dt=1e-11, dump_every=50, width=48e-6, y_wall=0.0, eta=25.9,
                       **MATERIAL_KEYS)

    class NoReference:
        specimen = np.zeros(0, dtype=bool)

    re = reynolds_summary(s, params, NoReference())
    assert re["re_se"] == pytest.approx(re["re"] / np.sqrt(10.0), rel=1e-12)
    x = norm.ppf((np.arange(200) + 0.5) / 200)
    assert bootstrap_std_error(x) == pytest.approx(std_standard_error(x.std(ddof=1), 200),
                                                   rel=0.06)
    x5 = norm.ppf((np.arange(5) + 0.5) / 5)
    assert bootstrap_std_error(x5) < std_standard_error(x5.std(ddof=1), 5)
    assert np.isnan(std_standard_error(3.0, 1)) and np.isnan(bootstrap_std_error([1.0]))

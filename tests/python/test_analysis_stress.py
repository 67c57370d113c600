"""R1, the steady stress behind the front (dm2tools.analysis.stress), on synthetic fields of
known stress: a plateau behind a linear ramp, a wall layer, correlated velocity-stress
fluctuations; the specimen's unloaded density as the builder measures it; the momentum check.

The field (hexagonal packing of 1 um elements, 24 um wide, ~80 um long, not moving): a front
going up from the impact end at a known lab speed; from the top of the ramp down, over RAMP,
u_y = vy + v rises linearly from 0 to v and -syy from 0 to the plateau SIGMA; below it the
plateau (u_y = v, -syy = SIGMA, sxx = -SXX_RATIO SIGMA); within 3 um of the impact end a wall
layer at -syy = 2 SIGMA. Tolerances are derived in each test's docstring.
"""

import math

import numpy as np
import pytest
from scipy.stats import norm

from dm2tools.analysis.stress import ShockStress, builder_density, unloaded_density
from dm2tools.rundir import RunDir
from dm2tools.synthetic import MATERIAL_KEYS, hex_lattice, write_dump, write_run_json

UM = 1e-6
V = 250.0
SIGMA = 9.0e9                  # the plateau's -syy (Pa)
SXX_RATIO = 0.5                # sxx = -0.5 SIGMA on the plateau: p = 0.75 SIGMA there
RAMP = 6e-6                    # length of the linear rise behind the front's top (m)
LAB_SPEED = 4000.0             # the front's lab speed (m/s)
RHO_C = 8930.0 * 4000.0        # acoustic impedance of the fluctuations (Pa s/m)
NX, NY = 24, 46                # 24 um x 46 cells of sqrt(3) um (92 element rows, ~80 um)
DT, EVERY = 1e-11, 50          # 0.5 ns between frames: the front moves 2 um
OFFSET = 3.4e-6                # the ramp's top at t = 0: the fronts at 2k + 0.4 um


def ramp_field(path, fluct=0.0, seed=7, nframes=42):
    """The synthetic run (module docstring) in ``path``; ``fluct``: the standard deviation
    (m/s) of independent per-element fluctuations du of u_y, with -syy fluctuating by
    RHO_C du (a forward wave's relation), plus 1 % independent stress noise. Returns
    (RunDir, y_impact, the ramp top's height per frame)."""
    rng = np.random.default_rng(seed)
    pos = hex_lattice(NX, NY, y0=0.5 * UM)
    n = len(pos)
    y_impact = pos[:, 1].min() - 0.5 * UM
    h = pos[:, 1] - y_impact
    frames, tops = [], []
    for k in range(nframes):
        t = k * EVERY * DT
        top = LAB_SPEED * t + OFFSET                      # the ramp's top above the impact end
        tops.append(top)
        frac = np.clip((top - h) / RAMP, 0.0, 1.0)        # 0 ahead, 1 on the plateau
        du = rng.normal(0.0, fluct, n) if fluct else np.zeros(n)
        on = frac > 0
        u = frac * V + np.where(on, du, 0.0)
        syy_c = frac * SIGMA + np.where(on, RHO_C * du, 0.0)
        syy_c *= 1.0 + 0.01 * rng.standard_normal(n)
        syy_c = np.where(on & (h < 3 * UM), 2 * SIGMA, syy_c)      # the wall layer
        sxx = -SXX_RATIO * syy_c
        syy = -syy_c
        frames.append((k * EVERY, {"x": pos[:, 0], "y": pos[:, 1], "vx": np.zeros(n),
                                   "vy": u - V, "sxx": sxx, "syy": syy,
                                   "press": -0.5 * (sxx + syy)}))
    columns = ("id", "mol", "type", "x", "y", "z", "vx", "vy", "vz", "sxx", "syy", "press")
    write_dump(path / "dump.lammpstrj.gz", frames, (0, NX * UM, 0, pos[:, 1].max() + 1e-9),
               columns)
    write_run_json(path / "run.json", v=V, dt=DT, dump_every=EVERY, y_wall=-1e-6,
                   width=NX * UM, **MATERIAL_KEYS)
    return RunDir(path), y_impact, np.array(tops)


def expected_frames(run, tops, lo=15e-6, until=0.8):
    """The frames whose mean front (the v/2 crossing, RAMP/2 below the ramp's top) is in the
    steady window; the frames' fronts (2k + 0.4 um) are kept 0.5 um from its edges (the
    measured front is good to ~0.2 um: tests/python/test_analysis_front.py)."""
    front = tops - 0.5 * RAMP
    L = run.reference.length
    inside = (front >= lo) & (front <= until * L)
    near = (np.abs(front - lo) < 0.5e-6) | (np.abs(front - until * L) < 0.5e-6)
    assert not near.any(), "a frame's front is within 0.5 um of the window's edge"
    return int(inside.sum())


@pytest.fixture(scope="module")
def plateau(tmp_path_factory):
    run, y_impact, tops = ramp_field(tmp_path_factory.mktemp("ramp"))
    return run, tops, ShockStress(run.universe, run.params, run.reference).run()


def test_steady_stress_is_the_plateau_not_the_ramp(plateau):
    """The steady-state mean is the plateau's -syy and p, and the frames are the window's.

    Tolerance 0.5 %: the stress noise (1 % per element, ~10^4 element-frames) is 1e-4 of the
    mean; the only other departure is the part of the ramp in the last cell counted, whose
    mean u is >= 0.97 v (at most 0.6 um of a 6 um ramp, stress within 10 % of the plateau,
    against a steady region 10-60 um tall: < 0.3 %). Including the ramp -- the same mean from
    the front itself down (a cut at 0.5 v), which takes in the ramp's lower half, 3 um of
    stresses from 0.5 to 1 SIGMA, against 13-60 um of region: a deficit of 0.75 um / (front -
    3 um), 1.3-5.6 % per frame -- falls by more than 1 %, outside the tolerance.

    Slips this catches (each tried: the test fails): the steady level 0.97 written 0.5 or the
    cut taken on cells above the front (``yc > front``): the ramp counted; the wall margin's
    sign reversed (the 2 SIGMA wall layer counted); the frames' upper limit 0.8 L taken as
    0.8 um or as L (the frame count differs); -syy taken as +syy."""
    run, tops, st = plateau
    r = st.results
    assert r.available
    assert len(r.frames_steady) == expected_frames(run, tops)
    assert r.stress_yy_steady == pytest.approx(SIGMA, rel=5e-3)
    assert r.pressure_steady == pytest.approx(0.5 * (1 + SXX_RATIO) * SIGMA, rel=5e-3)
    # the steady frames are steady: their spread is the noise, far below the ramp's range
    assert r.stress_yy_steady_std < 5e-3 * SIGMA
    # including the ramp would not give the plateau
    low = ShockStress(run.universe, run.params, run.reference, steady_level=0.5).run()
    assert low.results.stress_yy_steady < (1 - 0.01) * SIGMA
    s = st.summary()
    assert s["stress_yy_steady"] == r.stress_yy_steady and s["n_steady"] > 1000
    assert s["steady_until"] == pytest.approx(0.8 * run.reference.length)


def test_the_column_cut_is_not_biased_by_fluctuations(tmp_path):
    """Behind the front each element's u_y fluctuates by du (20 m/s, 8 % of v, the paper's
    Delta u_p / u_p scale) and its -syy by RHO_C du (a forward wave). The steady state, cut
    on the columns' cell means, keeps every element below the end of the rise whatever its own
    du: its mean is the plateau within 0.5 % (the noise: 0.7 GPa per element over ~10^4
    element-frames is 1e-3 of SIGMA; the rise's end moves with the cell means' noise by a
    cell at most: < 0.3 %). A cut on each element's own u_y >= 0.97 v keeps du > -0.03 v,
    whose mean is s phi(a) / (1 - Phi(a)), a = -0.03 v / s: the elementwise mean is above the
    plateau by RHO_C times that, which the test checks within 25 % (the ramp's elements that
    pass the cut pull it down by < 0.2 % of SIGMA).

    Slip this catches: the steady state taken with the element's own u_y (``frame.u`` in the
    cut instead of the cell means) -- the headline then shows the bias."""
    run, _, _ = ramp_field(tmp_path, fluct=20.0)
    st = ShockStress(run.universe, run.params, run.reference).run()
    r = st.results
    assert r.stress_yy_steady == pytest.approx(SIGMA, rel=5e-3)
    s = 20.0
    a = -0.03 * V / s
    bias = RHO_C * s * norm.pdf(a) / (1 - norm.cdf(a))
    assert bias > 0.03 * SIGMA                      # a bias the 0.5 % tolerance would see
    assert r.stress_yy_steady_elementwise - SIGMA == pytest.approx(bias, rel=0.25)


def test_unloaded_density_as_the_builder_measures_it(plateau, tmp_path):
    """A full hexagonal packing of nx x ny cells (2 nx ny elements of area (sqrt 3/2) d^2,
    height (2 ny - 1)(sqrt 3/2) d + d between the mean top and bottom centres, + d) has the
    density 2 ny (sqrt 3/2) / ((2 ny - 1)(sqrt 3/2) + 1), exactly; with every 20th element
    taken out of its interior the element count falls by that much and the height stays.

    Slips this catches: the element's area taken as the disk's pi d^2/4 (9 % off); the d
    added to the height left out (~1 % off)."""
    run, _, st = plateau
    c = math.sqrt(3.0) / 2.0
    full = 2 * NY * c / ((2 * NY - 1) * c + 1)
    assert builder_density(run.reference, run.params) == pytest.approx(full, rel=1e-6)
    ref = run.reference
    h = ref.pos0[:, 1] - ref.y_impact
    interior = (h > 2 * UM) & (h < h.max() - 2 * UM)
    hole = interior & (np.arange(len(h)) % 20 == 0)
    ref.specimen = ref.specimen & ~hole
    try:
        holed = builder_density(ref, run.params)
    finally:
        ref.specimen = ref.specimen | hole
    assert holed == pytest.approx(full * (1 - hole.sum() / len(h)), rel=1e-6)
    # run.json's density_unloaded wins over the measurement; a specimen summary in the folder
    run.params.raw["density_unloaded"] = 0.951
    try:
        assert unloaded_density(run.params, ref)[0] == 0.951
    finally:
        del run.params.raw["density_unloaded"]
    (tmp_path / "specimen_summary.json").write_text('{"density_unloaded": 0.9493}')
    value, source = unloaded_density(run.params, ref, tmp_path)
    assert value == 0.9493 and "specimen_summary.json" in source
    assert "measured" in unloaded_density(run.params, ref, tmp_path / "none")[1]


def test_the_momentum_check(plateau):
    """-syy = rho00 U_s v with the given U_s and rho00 = fraction x rho0, exactly; the porous
    Hugoniot beside it at that fraction (dm2tools.anchors), below the solid's jump conditions.

    Slip this catches: rho0 in the check instead of rho00 (5 % off at 0.95)."""
    run, _, st = plateau
    s = st.summary(shock_speed=4100.0, density=(0.95, "given"))
    rho0 = run.params.rho0
    assert s["rho00"] == pytest.approx(0.95 * rho0, rel=1e-12)
    assert s["stress_momentum_jump"] == pytest.approx(0.95 * rho0 * 4100.0 * V, rel=1e-12)
    assert s["density_unloaded"] == 0.95 and s["density_unloaded_source"] == "given"
    assert s["porous_hugoniot_pressure"] < s["pressure_jump"]
    assert s["solid_speed_porous_density_pressure"] == pytest.approx(0.95 * s["pressure_jump"])

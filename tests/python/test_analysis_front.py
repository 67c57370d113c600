"""The shock front (R2) and the stress behind it (R1) on synthetic fronts of known speed.

A dump of a hexagonal packing whose particle velocity rises from 0 to v across a front at
y = (U_s - v) t + A sin(2 pi x / width) in the lab (tanh rise 1.5 um wide, 2 m/s of noise):
the front analysis must give U_s (relative to the material ahead) within 1 % (the fit is over
~10 frames of 0.5 ns, and the per-frame position is good to ~0.2 um), the mean position within
0.5 um each frame, and the roughness (std over the columns) within 15 % of A / sqrt(2) (the
std of a sine; 2 um columns, 1 um cells).
"""

import numpy as np
import pytest

from dm2tools.analysis.front import ShockFront, column_fronts
from dm2tools.analysis.stress import ShockStress
from dm2tools.rundir import RunDir
from dm2tools.synthetic import (MATERIAL_KEYS, hex_lattice, step_front_run, write_dump,
                                write_run_json)


@pytest.fixture(scope="module")
def wavy_front(tmp_path_factory):
    path = step_front_run(tmp_path_factory.mktemp("front"), v=89.0, us=4000.0, nx=24, ny=40,
                          wobble=3e-6, nframes=14)
    run = RunDir(path)
    return run, ShockFront(run.universe, run.params, run.reference).run()


def test_shock_speed_and_mean_position(wavy_front):
    run, front = wavy_front
    r = front.results
    assert r.shock_speed == pytest.approx(4000.0, rel=0.01)
    ok = np.isfinite(r.mean_position)
    assert ok.sum() >= 10
    # the synthetic front is at y = (U_s - v) t in the lab (the material ahead comes down at
    # v); heights are from the impact end
    expected = (4000.0 - 89.0) * r.time[ok] - run.reference.y_impact
    assert r.front_speed == pytest.approx(4000.0 - 89.0, rel=0.01)
    assert np.max(np.abs(r.mean_position[ok] - expected)) < 0.5e-6


def test_roughness_of_a_sine_front(wavy_front):
    _, front = wavy_front
    r = front.results
    ok = np.isfinite(r.roughness)
    assert np.median(r.roughness[ok]) == pytest.approx(3e-6 / np.sqrt(2), rel=0.15)
    # the 5-95 % range spans most of the 2A = 6 um peak to peak
    assert np.median(r.p95[ok] - r.p05[ok]) == pytest.approx(6e-6, rel=0.2)


def test_front_stops_at_the_free_surface(wavy_front):
    _, front = wavy_front
    r = front.results
    assert not r.inside[0]                         # t = 0: not in the specimen yet
    last = np.nonzero(r.inside)[0][-1]
    assert r.mean_position[last] < front.reference.length


def test_front_at_time(wavy_front):
    _, front = wavy_front
    at = front.front_at(3.0e-9)
    assert at is not None and at["time"] == pytest.approx(3.0e-9)
    assert at["p05"] < at["mean"] < at["p95"]
    assert front.front_at(100e-9) is None          # no frame near 100 ns


def test_column_front_ignores_fluctuations_behind_it():
    """Behind the front the velocity dips below half the jump (a vortex): the front, found
    scanning from the undisturbed side, is still the leading crossing."""
    yc = (np.arange(40) + 0.5) * 1e-6
    prof = np.where(yc < 30e-6, 89.0, 0.0)
    prof[10:14] = 20.0                             # a slow patch 20 um behind the front
    front = column_fronts(prof[None, :], yc, 44.5)
    assert front[0] == pytest.approx(30e-6, abs=0.6e-6)
    assert np.isnan(column_fronts(np.zeros((1, 40)), yc, 44.5)[0])


def stress_run(path, with_stress=True, p0=3.0e9, us=4000.0):
    """Front at us t in the lab; behind it u = 89 m/s and press = p0 (+ noise), syy = -p0;
    ahead 0."""
    rng = np.random.default_rng(2)
    pos = hex_lattice(24, 40, y0=0.5e-6)
    frames = []
    for k in range(12):
        t = k * 5e-10
        behind = pos[:, 1] < us * t
        vy = np.where(behind, 0.0, -89.0) + rng.normal(0, 1.0, len(pos))
        cols = {"x": pos[:, 0], "y": pos[:, 1], "vx": rng.normal(0, 1.0, len(pos)), "vy": vy}
        if with_stress:
            p = np.where(behind, p0, 0.0) + rng.normal(0, 0.05 * p0, len(pos))
            cols.update(press=p, syy=-p, sxx=-p)
        frames.append((k * 50, cols))
    columns = ("id", "mol", "type", "x", "y", "z", "vx", "vy", "vz")
    if with_stress:
        columns += ("sxx", "syy", "press")
    write_dump(path / "dump.lammpstrj.gz", frames, (0, 24e-6, 0, pos[:, 1].max() + 1e-9),
               columns)
    write_run_json(path / "run.json", v=89.0, dt=1e-11, dump_every=50, y_wall=-1e-6,
                   width=24e-6, **MATERIAL_KEYS)
    return RunDir(path)


def test_pressure_behind_the_front(tmp_path):
    run = stress_run(tmp_path)
    st = ShockStress(run.universe, run.params, run.reference, min_distance=12e-6).run()
    r = st.results
    assert r.available
    assert len(r.frames_used) >= 5
    # only shocked elements were averaged: the mean is p0 to the noise (5 %/sqrt(n))
    assert r.pressure_mean == pytest.approx(3.0e9, rel=0.01)
    assert r.stress_yy_mean == pytest.approx(3.0e9, rel=0.01)
    assert r.up_mean == pytest.approx(89.0, abs=0.5)
    assert r.pressure_jump == pytest.approx(8930 * (3940 + 1.489 * 89) * 89)
    # density: elements x mass / shocked area = the dense packing's rho0 (within the cut)
    assert r.density_mean == pytest.approx(8930.0, rel=0.05)


def test_missing_stress_columns_are_reported(tmp_path):
    run = stress_run(tmp_path, with_stress=False)
    st = ShockStress(run.universe, run.params, run.reference).run()
    assert not st.results.available
    assert "sxx" in st.results.reason or "press" in st.results.reason
    assert np.isnan(st.results.pressure_mean)


@pytest.mark.parametrize("delay", [0.0, 1.5e-9])
def test_when_the_front_leaves_the_wall(tmp_path, delay):
    """A flat front that leaves the wall ``delay`` after the impact: the intercept of the fit
    over its first 15 um (t0_start) is the delay within 0.1 ns (positions good to ~0.2 um at
    3.9 km/s: 0.05 ns); every column's front is above its first 1 um cell within one dump
    interval (0.5 ns) after delay + 1 um / 3.9 km/s."""
    path = step_front_run(tmp_path / "run", v=89.0, us=4000.0, nx=24, ny=40, wobble=0.0,
                          nframes=14, delay=delay)
    run = RunDir(path)
    front = ShockFront(run.universe, run.params, run.reference).run()
    r = front.results
    assert r.t0_start == pytest.approx(delay, abs=0.1e-9)
    first = delay + 1e-6 / (4000.0 - 89.0)
    assert np.all(r.column_start >= first - 1e-12)
    assert np.all(r.column_start <= first + 0.5e-9 + 1e-12)
    summary = front.summary()
    assert summary["column_start_max"] == pytest.approx(np.max(r.column_start))

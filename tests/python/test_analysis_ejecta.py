"""Ejecta (R11) and breaks in compression (R12) on synthetic runs with known answers.

The demo run (dm2tools.synthetic.demo_run) lifts three top elements off the free surface from
t_arrival + 4 ns on, moving at 1.3 times the mean free-surface velocity (in the specimen's
initial frame), and its breaks.dump holds exactly the links of those three to the rest.
"""

import numpy as np
import pytest

from dm2tools.analysis.ejecta import Ejecta, compression_breaks, detached
from dm2tools.rundir import RunDir, read_breaks
from dm2tools.synthetic import demo_run, hex_lattice, write_breaks


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    path = tmp_path_factory.mktemp("ejecta") / "demo"
    truth = demo_run(path)
    run = RunDir(path)
    ej = Ejecta(run.universe, run.params, run.reference, breaks=run.breaks()).run()
    return truth, run, ej


def test_ejecta_found_with_their_velocity(demo):
    truth, run, ej = demo
    r = ej.results
    assert sorted(r.ejected_ids.tolist()) == truth["ejected_ids"]
    assert r.ratio[-1] == pytest.approx(truth["ejecta_ratio"], rel=1e-3)
    assert r.angle[-1] == pytest.approx(0.0, abs=1.0)          # straight up
    # none before they are lifted: detachment needs a gap beyond r_max
    first = min(r.first_ejected.values())
    assert first > truth["t_arrival"] + 4e-9


def test_freeing_breaks(demo):
    truth, run, ej = demo
    f = ej.results.freeing
    assert len(f["index"]) == truth["n_breaks"]
    s = ej.summary()
    assert s["freeing_breaks"] == truth["n_breaks"]
    assert 0.0 <= s["freeing_gb_fraction"] <= 1.0
    assert np.all(np.isfinite(f["cos_y"]))


def test_no_ejecta_before_the_free_surface_moves(demo):
    truth, run, ej = demo
    r = ej.results
    early = r.time < truth["t_arrival"]
    assert np.all(r.n_ejecta[early] == 0)
    assert np.all(r.n_detached[early] == 0)


def test_detached_uses_the_link_distance():
    pos = hex_lattice(10, 5)
    width = 10e-6
    lifted = pos[:, 1] > pos[:, 1].max() - 1e-9
    moved = pos.copy()
    moved[lifted, 1] += 0.2e-6          # a gap: nearest distance sqrt(1 + 0.2^2 + ...) > 1.01
    det, _, n = detached(moved, 0.0, width, 1.01e-6)
    assert det[lifted].all() and not det[~lifted].any()
    det, _, _ = detached(pos, 0.0, width, 1.01e-6)
    assert not det.any()


def test_breaks_in_compression(tmp_path):
    """A front from the wall at 4000 m/s (lab), reaching the top (40 um) at 10 ns: a break
    behind it before 10 ns is in compression; ahead of it, or after 10 ns, it is not."""
    ev = {"time": np.array([2e-9, 2e-9, 12e-9]), "id1": np.array([1, 2, 3]),
          "id2": np.array([4, 5, 6]), "x": np.zeros(3), "y": np.array([4e-6, 20e-6, 4e-6]),
          "z": np.zeros(3), "gb": np.array([0, 0, 1]), "kind": np.array([1, 2, 1])}
    write_breaks(tmp_path / "breaks.dump", [(0, None), (200, ev)])
    br = read_breaks(tmp_path / "breaks.dump")
    assert br["kind"].tolist() == [1, 2, 1] and br["step"].tolist() == [200] * 3
    comp = compression_breaks(br, t0=0.0, front_speed=4000.0, t_arrival=10e-9, y_impact=0.0)
    assert comp.tolist() == [True, False, False]

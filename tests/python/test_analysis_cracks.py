"""Cracks among broken links (R12; dm2tools.analysis.cracks) on breaks of known layout, and
the crack metrics of a run (pipeline) from a breaks.dump with a known crack in compression."""

import math

import numpy as np
import pytest

from dm2tools.analysis.cracks import (break_clusters, cause_sentence, crack_summary,
                                      find_cracks, orientation_stats)
from dm2tools.rundir import RunDir
from dm2tools.synthetic import demo_run, write_breaks

UM = 1e-6
WIDTH = 48 * UM


def known_breaks():
    """Midpoints (um) of: crack A, 6 breaks 1 um apart along x (5 um long); crack B, 4 breaks
    1 um apart across the periodic boundary (3 um long); a chain of 3 breaks 1.4 um apart
    diagonally (2.8 um: a small cluster); a pair 1 um apart (small cluster); a pair 1.6 um
    apart (two isolated: not connected); 4 isolated breaks."""
    pts = [(10 + k, 20) for k in range(6)]                      # crack A
    pts += [(46.5, 30), (47.5, 30), (0.5, 30), (1.5, 30)]       # crack B, across x = 0
    d = 1.4 / math.sqrt(2)
    pts += [(20 + k * d, 5 + k * d) for k in range(3)]          # small cluster, 2.8 um
    pts += [(30, 10), (31, 10)]                                 # small cluster, 1 um
    pts += [(38, 40), (39.6, 40)]                               # 1.6 um apart: isolated
    pts += [(5, 45), (25, 45), (35, 25), (42, 3)]               # isolated
    xy = np.array(pts) * UM
    return xy[:, 0], xy[:, 1]


def test_crack_and_isolated_counts():
    x, y = known_breaks()
    cr = find_cracks(x, y, WIDTH)
    assert cr["n_breaks"] == len(x)
    assert cr["n_cracks"] == 2
    assert cr["crack_lengths"] == pytest.approx([5 * UM, 3 * UM])
    assert cr["crack_sizes"] == [6, 4]
    assert cr["n_isolated"] == 6
    assert cr["n_small_clusters"] == 2
    assert cr["n_in_cracks"] == 10
    assert set(cr["crack_of"][:6]) == {0} and set(cr["crack_of"][6:10]) == {1}
    assert np.all(cr["crack_of"][10:] == -1)


def test_the_thresholds_are_the_stated_ones():
    x, y = known_breaks()
    # with breaks connected up to 1.7 um the 1.6 um pair joins (a small cluster)
    cr = find_cracks(x, y, WIDTH, link=1.7 * UM)
    assert cr["n_isolated"] == 4 and cr["n_small_clusters"] == 3
    # a crack needs 3 um: with 2.5 um the diagonal chain (2.8 um) is one too
    cr = find_cracks(x, y, WIDTH, min_extent=2.5 * UM)
    assert cr["n_cracks"] == 3


def test_clusters_are_periodic_and_unwrapped():
    x = np.array([47.6, 0.4, 1.4]) * UM
    y = np.full(3, 10 * UM)
    labels, n, xu = break_clusters(x, y, WIDTH)
    assert n == 1
    assert np.ptp(xu) == pytest.approx(1.8 * UM)
    assert find_cracks(x, y, WIDTH)["n_cracks"] == 0           # 1.8 um: not a crack
    assert find_cracks(np.zeros(0), np.zeros(0), WIDTH)["n_cracks"] == 0


def test_orientation_and_the_reading():
    # 6 links across the wave (|cos| ~ 0.1: 84 deg) broken in tension, 2 along it in shear
    cos = np.array([0.1] * 6 + [0.95, 0.99, np.nan])
    kind = np.array([1] * 6 + [2, 2, 1])
    o = orientation_stats(cos, kind)
    assert o["counts"] == [2, 0, 6] and o["n_oriented"] == 8
    assert o["fractions"][2] == pytest.approx(0.75)
    assert o["tension_fraction_by_bin"] == [0.0, None, 1.0]
    assert o["kinds"] == {"tension": 7, "shear": 2}
    text = cause_sentence(o)
    assert "60–90°" in text and "tension" in text and "lateral tension" in text
    assert cause_sentence(orientation_stats(np.full(2, np.nan), np.ones(2, int))) is None


def test_crack_summary_of_a_mask():
    x, y = known_breaks()
    n = len(x)
    breaks = {"x": x, "y": y, "kind": np.ones(n, int), "gb": np.zeros(n, int)}
    mask = np.zeros(n, bool)
    mask[:6] = True                                             # crack A only
    s = crack_summary(breaks, mask, np.zeros(n), WIDTH)
    assert s["n_cracks"] == 1 and s["n_isolated"] == 0 and s["n_breaks"] == 6
    assert s["orientation"]["counts"] == [0, 0, 6]
    assert s["orientation_in_cracks"]["n_oriented"] == 6
    s = crack_summary(breaks, mask, None, WIDTH)                # orientation unknown
    assert s["orientation"]["n_oriented"] == 0 and s["cause"] is None


def test_run_metrics_of_a_crack_in_compression(tmp_path):
    """The demo run with a breaks.dump of its own: at 8 ns (the front ~31 um in), 5 interior
    links side by side along x at ~15 um (a 4 um crack across the wave, in tension), 3 links
    far apart (isolated), and breaks that do not count: ahead of the front, on grain
    boundaries, after the front reached the surface."""
    from dm2tools.pipeline import analyze_run

    path = tmp_path / "demo"
    truth = demo_run(path)
    run = RunDir(path)
    ref = run.reference
    pos, ids = ref.pos0, ref.ids
    h = pos[:, 1] - ref.y_impact
    spec = ref.specimen

    def row_pairs(height, x_from, count):
        """``count`` pairs of x-neighbours in the row nearest ``height``, from ``x_from``."""
        row = np.nonzero(spec & (np.abs(h - height * UM) < 0.45 * UM))[0]
        row = row[np.argsort(pos[row, 0])]
        row = row[pos[row, 0] >= x_from * UM]
        return [(row[k], row[k + 1]) for k in range(count)]

    crack = row_pairs(15, 10, 5)
    isolated = row_pairs(12, 2, 1) + row_pairs(22, 30, 1) + row_pairs(8, 40, 1)
    ahead = row_pairs(45, 10, 2)                 # the front is at ~31 um at 8 ns
    ev = {c: [] for c in ("time", "id1", "id2", "x", "y", "z", "gb", "kind")}

    def add(pairs, t, gb=0, kind=1):
        for a, b in pairs:
            ev["time"].append(t)
            ev["id1"].append(ids[a])
            ev["id2"].append(ids[b])
            ev["x"].append(0.5 * (pos[a, 0] + pos[b, 0]))
            # the demo's material below the front is at rest where the front left it
            ev["y"].append(0.5 * (pos[a, 1] + pos[b, 1]) - 89.0 * (h[a] / truth["shock_speed"]))
            ev["z"].append(0.0)
            ev["gb"].append(gb)
            ev["kind"].append(kind)

    add(crack, 8.1e-9)
    add(isolated, 8.2e-9)
    add(ahead, 8.1e-9)
    add(row_pairs(18, 20, 2), 8.1e-9, gb=1)
    add(row_pairs(20, 5, 2), truth["t_arrival"] + 2e-9)
    ev = {k: np.array(v) for k, v in ev.items()}
    write_breaks(path / "breaks.dump", [(1700, ev)], every=50, n_steps=3000)
    a = analyze_run(path, ["front", "ejecta"])
    b = a.metrics["breaks"]
    assert b["in_compression_interior"] == 8
    cc = b["compression_cracks"]
    assert cc["n_breaks"] == 8 and cc["n_cracks"] == 1 and cc["n_isolated"] == 3
    assert cc["crack_lengths"] == pytest.approx([4 * UM], abs=0.05 * UM)
    # links along x: across the wave; the positions from the dump frame nearest 8.1 ns
    assert cc["orientation"]["counts"] == [0, 0, 8]
    assert "lateral tension" in cc["cause"]

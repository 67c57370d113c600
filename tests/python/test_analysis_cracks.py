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
    # the chance floor, from the run's own frames: 8 breaks at random rarely make a crack, so
    # L* is the 3 um of a crack and the planted one is above it
    ch = cc["chance"]
    assert ch["draws"] == 20 and ch["n_breaks"] == 8 and ch["n_placed"] == 8
    assert cc["floor_length"] == pytest.approx(3e-6) and cc["n_cracks_above_floor"] == 1
    assert ch["excess"] == pytest.approx(1 - ch["random_mean"])


# ---------------------------------------------------------------------------------------------
# the chance floor (lammps-pkg-dm2/doc/model.md §8, "R12: cracks above the chance floor")


class Params:
    """What chance_floor reads of a run's parameters."""
    impact_time, dt, rmax = 0.0, 1e-11, 1.01 * UM


class Frames:
    """A FrameStore's ``steps`` and ``frame(i, params).pos``: a lattice at rest, 0.5 ns apart."""

    def __init__(self, pos, n=31):
        self.pos, self.steps = pos, np.arange(n) * 50

    def frame(self, i, params):
        from types import SimpleNamespace
        return SimpleNamespace(pos=self.pos)


FRONT = {"t0": 0.0, "front_speed": 4000.0}          # the front 4 um above the impact end per ns


@pytest.fixture(scope="module")
def grains():
    return make_grains()


def make_grains():
    """A 48 x 60 um hexagonal packing with 30 Voronoi grains; its reference state; the
    interior link sites, found here by brute force (same grain, closer than 1.01 um, minimum
    image across x): their midpoints."""
    from types import SimpleNamespace

    from dm2tools.synthetic import hex_lattice, voronoi_grains

    pos = hex_lattice(48, 35, y0=0.5 * UM)
    mol = voronoi_grains(pos, 30, WIDTH, np.random.default_rng(4))
    ref = SimpleNamespace(mol=mol, specimen=np.ones(len(pos), bool), width=WIDTH, x0=0.0,
                          y_impact=0.0)
    sites = []
    for i in range(len(pos)):
        d = pos - pos[i]
        d[:, 0] -= WIDTH * np.round(d[:, 0] / WIDTH)
        near = np.nonzero((np.hypot(d[:, 0], d[:, 1]) < 1.01 * UM) & (mol == mol[i])
                          & (np.arange(len(pos)) > i))[0]
        for j in near:
            sites.append((np.mod(pos[i, 0] + 0.5 * d[j, 0], WIDTH), pos[i, 1] + 0.5 * d[j, 1]))
    return pos, ref, np.array(sites)


def random_breaks(sites, n, seed, t_range=(5e-9, 12e-9)):
    """``n`` breaks at random interior link sites behind the front at random times (the
    test's own sampler): a breaks dict of interior tension breaks."""
    rng = np.random.default_rng(seed)
    t = rng.uniform(*t_range, n)
    xy = []
    for tb in t:
        ok = np.nonzero((sites[:, 1] > 3 * UM) & (sites[:, 1] < FRONT["front_speed"] * tb))[0]
        xy.append(sites[rng.choice(ok)])
    xy = np.array(xy)
    return {"time": t, "x": xy[:, 0], "y": xy[:, 1], "gb": np.zeros(n, int),
            "kind": np.ones(n, int)}


def floor_of(breaks, pos, ref):
    from dm2tools.analysis.cracks import chance_floor

    mask = np.ones(len(breaks["time"]), bool)
    real = find_cracks(breaks["x"], breaks["y"], WIDTH)
    return real, chance_floor(breaks, mask, Frames(pos), Params, ref, FRONT,
                              real["crack_lengths"])


def test_interior_sites_are_the_grains_link_midpoints(grains):
    """interior_sites gives the brute-force list of the fixture: the same number of sites (every
    same-grain neighbour pair once) at the same midpoints (each within 1e-12 m of one of the
    brute force's, across the periodic boundary too).

    Slips this catches (tried): the minimum image left out of the midpoint (the pairs across
    x = 0 put at the width's middle); the grain test left out (grain-boundary pairs counted)."""
    from scipy.spatial import cKDTree

    from dm2tools.analysis.cracks import interior_sites

    pos, ref, sites = grains
    got = interior_sites(pos, ref.mol, ref.specimen, WIDTH, 0.0, 1.01 * UM)
    assert len(got) == len(sites)
    d, _ = cKDTree(np.mod(sites, [WIDTH, 1.0]), boxsize=[WIDTH, 1.0]).query(
        np.mod(got, [WIDTH, 1.0]))
    assert d.max() < 1e-12


def test_floor_length_is_the_first_grid_length_below_one_random_crack():
    """4 draws whose cracks are, pooled, 5.05, 4.3, 4.0, 3.5, 3.2 and 3.0 um: at 3.5 um the draws
    give 4/4 = 1 crack on average (not fewer than one), at 3.6 um 3/4: L* = 3.6 um. With fewer
    cracks than draws, L* is the 3 um of a crack itself.

    Slips this catches (tried): the N-th longest taken as L* itself (3.5 um: one crack on
    average, not fewer); the (N+1)-th longest instead of the N-th."""
    from dm2tools.analysis.cracks import floor_length

    draws = [[5.05e-6, 3.0e-6], [4.3e-6], [4.0e-6, 3.2e-6], [3.5e-6]]
    ell, mean = floor_length(draws)
    assert ell == pytest.approx(3.6e-6) and mean == pytest.approx(0.75)
    assert floor_length([[4e-6], [], [], []]) == (pytest.approx(3e-6), pytest.approx(0.25))


def test_random_breaks_give_no_crack_above_the_floor(grains):
    """300 breaks placed at random (the test's own sampler, 8 independent sets) over the same
    sites as the floor's: chance alone makes several cracks of >= 3 um (the floor's random mean
    is well above one), but above L* a random set has on average fewer than one -- as the floor
    says of its own draws (random_mean_at_floor < 1). Over the 8 sets the mean count above the
    floor must be below 1 + 3 sqrt(1/8) = 2.06 (a count of mean < 1 has a standard deviation
    <= 1, and the mean of 8 of them 1/sqrt 8), and the mean excess at 3 um (real minus the
    random mean) within 3 standard errors of 0 (the draws' std / sqrt 8 each way, doubled for
    the floor's own 20 draws being a sample too).

    Slip this catches (tried): the random sites taken anywhere in the specimen above 3 um,
    not behind the front at the break's time: a sparser random set, a floor too low, real
    random sets above it."""
    pos, ref, sites = grains
    counts, excess, spread = [], [], []
    for seed in range(8):
        real, ch = floor_of(random_breaks(sites, 300, seed), pos, ref)
        assert ch["n_placed"] == 300 and ch["random_mean"] > 2
        assert ch["random_mean_at_floor"] < 1 and ch["floor_length"] > 3e-6
        counts.append(ch["n_cracks_above_floor"])
        excess.append(ch["excess"])
        spread.append(ch["random_std"])
    assert np.mean(counts) < 1 + 3 * np.sqrt(1 / 8)
    assert abs(np.mean(excess)) < 3 * np.sqrt(2) * np.mean(spread) / np.sqrt(8)


def test_a_planted_crack_is_found_above_the_floor(grains):
    """The same 300 random breaks and a line of 11 breaks 1 um apart across the wave (a 10 um
    crack): it is a crack longer than L* (which, on 311 random breaks, stays below 10 um), so
    the count above the floor is at least one and its longest crack at least 10 um.

    Slip this catches (tried): every random break placed below one front, the earliest
    break's, instead of its own time's: the random breaks crammed into the lower region
    cluster more, L* rises above the 10 um crack, which is then lost."""
    pos, ref, sites = grains
    br = random_breaks(sites, 300, 0)
    line_x = (10.0 + np.arange(11)) * UM
    for key, extra in (("time", np.full(11, 10e-9)), ("x", line_x),
                       ("y", np.full(11, 25.3 * UM)), ("gb", np.zeros(11, int)),
                       ("kind", np.ones(11, int))):
        br[key] = np.concatenate([br[key], extra])
    real, ch = floor_of(br, pos, ref)
    assert ch["floor_length"] < 10e-6
    assert ch["n_cracks_above_floor"] >= 1
    assert real["crack_lengths"][0] >= 10e-6 - 1e-12

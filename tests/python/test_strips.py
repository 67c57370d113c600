"""The strip generators of tools/dm2tools/strips.py (dm2 strips, doc/polycrystal.md "Strips").

Each check is a function that lists what is wrong with a generated strip; every test shows it
passes on the generator's output and fails on a plausible slip of that generator (a period
rounded to the asked width, the lattice built with the wrong spacing, a distance that forgets
the periodic x, a diameter taken for a radius, the Voronoi assignment without periodic
images). Small strips only; one tiny LAMMPS read and build of a generated data file.
"""

import json
import math
import re
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial import cKDTree

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "tools"))
from dm2tools import strips  # noqa: E402

D = 1.0e-6
AE = math.sqrt(3.0) / 2.0 * D * D


# ---------------------------------------------------------------------------------------------
# single crystals

def crystal_problems(x, y, width, ij, d=D):
    """What is wrong with a single crystal of period ``width``: every element more than d from
    the bottom and top rows must have exactly six neighbours within 1.01 d, all at d (1e-9
    relative), across the periodic x too; and the number of elements in the band from the
    lowest to the highest row, of height H, must be W H / Ae plus 0 to gcd(i, j) (the lattice
    lines parallel to x are Ae gcd / W apart, with gcd elements per period each)."""
    problems = []
    tree, _ = strips.periodic_tree(x, y, width)
    dist, _ = tree.query(tree.data, k=8)
    inner = (y > y.min() + 1.01 * d) & (y < y.max() - 1.01 * d)
    near = dist[inner, 1:] < 1.01 * d
    if not np.all(near.sum(axis=1) == 6):
        problems.append(f"{np.sum(near.sum(axis=1) != 6)} inner elements without six "
                        "neighbours within 1.01 d")
    six = dist[inner, 1:7]
    if not np.allclose(six, d, rtol=1e-9, atol=0):
        problems.append(f"neighbour distances {six.min():.6g} to {six.max():.6g}, not d")
    n_expected = width * (y.max() - y.min()) / AE
    extra = len(x) - n_expected
    g = math.gcd(*ij)
    if not (-1e-6 <= extra <= g + 1e-6):
        problems.append(f"{len(x)} elements, W H / Ae = {n_expected:.3f}: {extra:.3f} more, "
                        f"not 0 to {g}")
    return problems


@pytest.mark.parametrize("angle", [0.0, 15.0, 30.0])
def test_single_crystal_spacing_and_closure(angle):
    """At 0, 15 and 30 deg: the lattice vector laid along x gives a period whose crystal closes
    on itself (six neighbours at d across x), its nearest bond at the angle asked as nearly as a
    ~12 um period allows (16.1 deg for 15: (10, 4); within 1.5 deg) and d/2 under the lowest
    row."""
    ij = strips.lattice_vector(angle, 12e-6)
    c = strips.single_crystal(ij, 12e-6)
    assert c["width"] == pytest.approx(D * math.sqrt(ij[0] ** 2 + ij[0] * ij[1] + ij[1] ** 2))
    assert abs(c["angle"] - angle) < 1.5
    assert c["y"].min() == pytest.approx(0.5 * D, abs=1e-15)
    assert c["x"].min() >= 0.0 and c["x"].max() < c["width"]
    assert crystal_problems(c["x"], c["y"], c["width"], ij) == []


def test_single_crystal_angles_at_48um():
    """The study's crystals: 48 um at 0 deg (48, 0), 50.2 um at 14.99 deg (41, 15) and 48.5 um
    at 30 deg (28, 28), a bond along y."""
    assert strips.lattice_vector(0.0, 48e-6) == (48, 0)
    assert strips.lattice_vector(15.0, 48e-6) == (41, 15)
    assert strips.lattice_vector(30.0, 48e-6) == (28, 28)
    assert strips.single_crystal((41, 15), 4e-6)["angle"] == pytest.approx(14.9943, abs=1e-4)
    assert strips.bond_angle(-60.0 + 14.0) == pytest.approx(14.0)
    assert strips.bond_angle(44.0) == pytest.approx(16.0)


def test_single_crystal_check_fails_on_slips():
    """The check rejects a crystal whose period is the asked width rounded (12 um for the
    15 deg lattice, whose vector (10, 4) is 12.49 um long) and one built at 1.01 d (rmax
    taken for r0)."""
    ij = strips.lattice_vector(15.0, 12e-6)
    c = strips.single_crystal(ij, 12e-6)
    assert abs(c["width"] - 12e-6) > 0.1 * D
    cut = c["x"] < 12e-6
    assert crystal_problems(c["x"][cut], c["y"][cut], 12e-6, ij)
    wide = strips.single_crystal(ij, 12e-6, d=1.01 * D)
    assert crystal_problems(wide["x"], wide["y"], wide["width"], ij)


# ---------------------------------------------------------------------------------------------
# voids

def void_problems(n_removed, voids, fraction, area, rmin_last=1.0e-6):
    """What is wrong with the voids cut from a crystal: the elements removed must lie within
    the bounds the void count and radii give (:func:`strips.void_count_bounds`), and the voids'
    area must be the fraction asked of the strip's, less at most a last void too small to
    cut (radius below ``rmin_last``)."""
    problems = []
    low, high = strips.void_count_bounds(voids)
    if not (low <= n_removed <= high):
        problems.append(f"{n_removed} elements removed, outside [{low:.1f}, {high:.1f}] "
                        f"for {len(voids)} voids")
    total = float(np.sum(np.pi * np.asarray(voids)[:, 2] ** 2))
    if not (fraction * area - np.pi * rmin_last ** 2 - 1e-18 <= total <= fraction * area
            + 1e-18):
        problems.append(f"voids cover {total / area:.4f} of the area, asked {fraction}")
    return problems


def test_void_fraction_within_count_tolerance():
    """5 % of a 24 x 40 um crystal in voids of 1.5-3.5 um: the removed elements within the
    bounds of the count of each void (pi (r -+ d/sqrt 3)^2 / Ae), their fraction of the
    crystal within the same tolerance of 5 %, no void within 4 um of the face."""
    c = strips.single_crystal((24, 0), 40e-6)
    e = strips.cut_voids(c, 0.05, seed=7)
    assert e["area"] == pytest.approx(c["width"] * (c["y"].max() - c["y"].min() + D))
    assert void_problems(e["removed"], e["voids"], 0.05, e["area"]) == []
    low, high = strips.void_count_bounds(e["voids"])
    assert low / e["n_before"] - 1e-6 <= e["void_fraction"] <= high / e["n_before"] + 1e-6
    assert (high - low) / e["n_before"] < 0.05          # the tolerance is tighter than the value
    assert np.all(e["voids"][:, 1] - e["voids"][:, 2] >= 4e-6 + 0.5 * D - 1e-12)
    assert len(e["voids"]) >= 2


def test_void_check_fails_on_slips():
    """A void across x = 0: without the periodic distance it removes only the elements on
    one side (below the bound); with its diameter taken for its radius, four times too many."""
    c = strips.single_crystal((24, 0), 40e-6)
    voids = np.array([[0.3e-6, 20e-6, 3.0e-6]])
    area = np.pi * 9e-12 / 0.05                 # so that this one void is 5 % of it
    right = strips.in_voids(c["x"], c["y"], voids, c["width"]).sum()
    assert void_problems(right, voids, 0.05, area) == []
    flat = strips.in_voids(c["x"], c["y"], voids, c["width"], periodic=False).sum()
    assert void_problems(flat, voids, 0.05, area)
    doubled = voids * [1.0, 1.0, 2.0]
    assert void_problems(strips.in_voids(c["x"], c["y"], doubled, c["width"]).sum(), voids,
                         0.05, area)


# ---------------------------------------------------------------------------------------------
# the Voronoi polycrystal

def voronoi_problems(p, d=D, density_range=(0.85, 1.0)):
    """What is wrong with a Voronoi filling: two elements closer than rmin_gap d (periodic in
    x); a density n Ae / (W L) outside ``density_range``; an element farther from its grain's
    seed than from the nearest seed by more than the overlap allows (2 overlap d: a grain
    reaches overlap d past its cell's edge), distances periodic in x."""
    problems = []
    md, _ = strips.min_distance(p["x"], p["y"], p["width"])
    if md < p["rmin_gap"] * d * (1 - 1e-12):
        problems.append(f"two elements {md / d:.4f} d apart")
    dens = len(p["x"]) * AE / (p["width"] * p["length"])
    if not (density_range[0] <= dens <= density_range[1]):
        problems.append(f"density {dens:.4f}")
    seeds, w = p["seeds"], p["width"]
    pts = np.column_stack([p["x"], p["y"]])
    dx = pts[:, None, 0] - seeds[None, :, 0]
    dx -= w * np.round(dx / w)
    dist = np.hypot(dx, pts[:, None, 1] - seeds[None, :, 1])
    own = dist[np.arange(len(pts)), p["mol"] - 1]
    far = own - dist.min(axis=1) > 2.0 * p["overlap"] * d + 1e-12
    if far.any():
        problems.append(f"{int(far.sum())} elements far from their grain's seed")
    return problems


def test_voronoi_one_lattice_is_the_crystal():
    """Every grain with the same lattice (a1 along x, no shift) in a 24 um strip (a period of
    that lattice): the filling is the perfect crystal, nothing removed, and the crystal check
    holds."""
    p = strips.voronoi_polycrystal(24e-6, 30e-6, 8e-6, seed=5, phi=0.0, shift=(0.0, 0.0))
    assert len(p["seeds"]) > 5
    assert p["removed"] == 0
    assert crystal_problems(p["x"], p["y"], 24e-6, (24, 0)) == []
    assert voronoi_problems(p, density_range=(0.96, 1.0)) == []


def test_voronoi_random_orientations():
    """Random orientations, 24 x 36 um, 8 um grains: no two elements closer than 0.9 d across
    boundaries and across x, a density of 0.85-1 (measured 0.90-0.93: the misfit of two
    lattices at a boundary), the grains' mean equivalent diameter within 15 % of 8 um."""
    p = strips.voronoi_polycrystal(24e-6, 36e-6, 8e-6, seed=3)
    assert voronoi_problems(p) == []
    n = np.bincount(p["mol"])[1:]
    assert math.sqrt(4 * n.mean() * AE / math.pi) == pytest.approx(8e-6, rel=0.15)
    assert len(np.unique(p["mol"])) == len(p["seeds"])
    assert 0.0 <= p["angle"].min() and p["angle"].max() <= 30.0


def test_voronoi_checks_fail_on_slips(monkeypatch):
    """Without the periodic distance in the removal of close pairs, two elements across x = 0
    are left closer than 0.9 d; without the seeds' periodic images in the cells, the grains
    on either side of x = 0 both fill the band there (elements far from their seed)."""
    def flat_pairs(x, y, width, r):
        return cKDTree(np.column_stack([x, y])).query_pairs(r, output_type="ndarray")
    with monkeypatch.context() as m:
        m.setattr(strips, "close_pairs", flat_pairs)
        p = strips.voronoi_polycrystal(24e-6, 36e-6, 8e-6, seed=3)
    assert any("apart" in s for s in voronoi_problems(p))

    def flat_depth(points, seeds, width, own):
        dist = np.hypot(points[:, None, 0] - seeds[None, :, 0],
                        points[:, None, 1] - seeds[None, :, 1])
        d_own = dist[np.arange(len(points)), own]
        dist[np.arange(len(points)), own] = np.inf
        return dist.min(axis=1) - d_own
    with monkeypatch.context() as m:
        m.setattr(strips, "seed_depth", flat_depth)
        q = strips.voronoi_polycrystal(24e-6, 36e-6, 8e-6, seed=3)
    assert any("far from" in s for s in voronoi_problems(q))


# ---------------------------------------------------------------------------------------------
# the data file in LAMMPS, and inputs/build_strip.in on a tiny strip

def test_data_file_reads_and_builds(lmp, dm2_env, tmp_path):
    """A generated data file of two grains is read with the props section (molecule IDs, the
    box's periodic width), and build_strip.in (a few ns) links it and writes the restart and a
    summary with the fields of build_polycrystal.in's that impact.in and the analysis use."""
    from dm2decks import run_deck
    p = strips.voronoi_polycrystal(12e-6, 10e-6, 6e-6, seed=2, hard_core=0.6)
    data = tmp_path / "tiny_generated.data"
    strips.write_data(data, p["x"], p["y"], p["mol"], 12e-6)
    screen = run_deck(lmp, dm2_env, tmp_path, REPO / "inputs" / "build_strip.in",
                      {"data": data, "prefix": tmp_path / "tiny", "t_link": "2e-9",
                       "t_settle": "1e-9", "relax_width": "yes"}, cwd=REPO / "inputs")
    assert re.search(rf"elements +{len(p['x'])} in {len(p['seeds'])} grains", screen)
    s = json.loads((tmp_path / "tiny_summary.json").read_text())
    assert (tmp_path / "tiny.restart").is_file()
    assert s["n_elements"] == len(p["x"])
    assert s["n_grains"] == len(p["seeds"])
    assert s["width_m"] == pytest.approx(12e-6, rel=0.02)
    assert s["gb_links"] > 0 and s["links"] > 2.0 * len(p["x"])
    for key in ("height_m", "density_unloaded", "gb_pairs_linked", "gb_pairs_open",
                "void_fraction", "n_elements_unlinked", "mean_pxx_Pa"):
        assert key in s
    from plot_specimen import read_data
    box, atoms = read_data(tmp_path / "tiny.data")
    assert box["xhi"] - box["xlo"] == pytest.approx(s["width_m"], rel=1e-9)
    assert sorted(np.unique(atoms["mol"])) == sorted(np.unique(p["mol"]))

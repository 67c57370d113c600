"""The polycrystal build, inputs/build_polycrystal.in, on a small specimen (24 x 36 um, ~9 grains).

- it builds to the target density, 0.95 +- 0.01 (n_elm / N of the unloaded specimen, N = its area
  over (sqrt(3)/2) d^2), recomputed here from the data file;
- grain orientations are uniform: Kolmogorov-Smirnov test of the orientation angles mod 60 deg
  measured from the elements of ~270 grains (two seeds, placement only, no compaction), p > 0.01;
  the same test rejects a non-uniform set of the same size (power check);
- every grain is one molecule ID, with its elements linked to each other (one connected cluster of
  interior links), and keeps its lattice (orientational order);
- grain-boundary links exist after compaction, every grain is linked to its neighbours;
- the data file and the restart load back; the restart keeps the link count (c_X[4] after run 0,
  on 1 and on 2 MPI ranks); pair_coeff keeps the link history.

One build of the small specimen is shared by the tests of this module (a module fixture, ~15 s).
"""

import json
import math
import re
import sys
from pathlib import Path

import numpy as np
import pytest

from dm2decks import run_deck

REPO = Path(__file__).resolve().parents[2]
DECK = REPO / "inputs" / "build_polycrystal.in"
sys.path.insert(0, str(REPO / "tools"))
from plot_specimen import grain_orientations, read_data  # noqa: E402

D = 1.0e-6
AE = math.sqrt(3.0) / 2.0 * D * D
SMALL = {"width": "24e-6", "length": "36e-6", "seed": "12345"}


def build(lmp_exe, env, workdir, variables, np_=1, timeout=600):
    """Run the builder deck in workdir with -var NAME VALUE for each item; the screen text."""
    return run_deck(lmp_exe, env, workdir, DECK, variables, np_=np_, timeout=timeout)


@pytest.fixture(scope="module")
def small(lmp, dm2_env, tmp_path_factory):
    """The small specimen, built once: dict with the folder, summary, data, grains table."""
    work = tmp_path_factory.mktemp("polycrystal_small")
    screen = build(lmp, dm2_env, work, dict(SMALL, prefix="small"))
    summary = json.loads((work / "small_summary.json").read_text())
    box, atoms = read_data(work / "small.data")
    grains = np.loadtxt(work / "small_grains.txt", ndmin=2)
    return {"dir": work, "screen": screen, "summary": summary, "box": box, "atoms": atoms,
            "grains": grains}


@pytest.fixture(scope="module")
def placed(lmp, dm2_env, tmp_path_factory):
    """Two placements without compaction (stop_after place) of the default 96 x 144 um size."""
    out = []
    for seed in (11, 12):
        work = tmp_path_factory.mktemp(f"polycrystal_place{seed}")
        build(lmp, dm2_env, work, {"seed": seed, "prefix": "p", "stop_after": "place"})
        box, atoms = read_data(work / "p.data")
        out.append((box, atoms, np.loadtxt(work / "p_grains.txt", ndmin=2)))
    return out


def printed(log, key):
    """The number after `key` in the last line LAMMPS printed as `key <number>` (the echo of the
    print command itself, with its unexpanded $(...), does not match)."""
    values = re.findall(rf"^{key} ([-+0-9.eE]+)", log, flags=re.M)
    assert values, f"no '{key} <number>' line in the log"
    return float(values[-1])


def ks_uniform(x, lo, hi):
    """Kolmogorov-Smirnov statistic D and asymptotic p-value of x against uniform(lo, hi)."""
    u = np.sort((np.asarray(x) - lo) / (hi - lo))
    n = len(u)
    i = np.arange(1, n + 1)
    d = max(np.max(i / n - u), np.max(u - (i - 1) / n))
    lam = (math.sqrt(n) + 0.12 + 0.11 / math.sqrt(n)) * d
    p = 2.0 * sum((-1) ** (k - 1) * math.exp(-2.0 * k * k * lam * lam) for k in range(1, 101))
    return d, min(1.0, max(0.0, p))


# ---------------------------------------------------------------------------------------------
# density


def mean_surface_height(box, atoms):
    """Height of the specimen between its mean top and bottom surfaces, as the deck defines it:
    floor(width / 2d) columns of equal width; per column the highest and the lowest element
    centre; the difference of their means, + d."""
    width = box["xhi"] - box["xlo"]
    nb = int(math.floor(width / (2.0 * D) + 1e-9))
    col = np.minimum(np.floor((atoms["x"] - box["xlo"]) / width * nb).astype(int), nb - 1)
    y = atoms["y"]
    top = [y[col == k].max() for k in range(nb)]
    bottom = [y[col == k].min() for k in range(nb)]
    return float(np.mean(top) - np.mean(bottom) + D)


def test_builds_to_target_density(small):
    """Unloaded density 0.95 +- 0.01, recomputed from the data file: n_elm (sqrt(3)/2) d^2 over
    width x mean-surface height. The terminal density under load is higher (spring-back)."""
    s, box, atoms = small["summary"], small["box"], small["atoms"]
    n = len(atoms["id"])
    width = box["xhi"] - box["xlo"]
    density = n * AE / (width * mean_surface_height(box, atoms))
    assert n == s["n_elements"]
    assert density == pytest.approx(s["density_unloaded"], rel=1e-6)
    assert abs(density - 0.95) <= 0.01, f"unloaded density {density:.4f}"
    assert s["density_compacted"] > density, "no spring-back: was it unloaded?"
    # by the extent of all centres the rough surfaces count as specimen: lower, but close
    extent = n * AE / (width * (atoms["y"].max() - atoms["y"].min() + D))
    assert extent == pytest.approx(s["density_unloaded_extent"], rel=1e-6)
    assert density - 0.03 < extent <= density
    # the specimen sits on y = 0 (its bottom edge), ready for the impact deck
    assert atoms["y"].min() == pytest.approx(0.5 * D, abs=1e-12)


def test_summary_reports(small):
    """The reports: grains, elements per grain (~113 for 12 um grains), residual stress."""
    s = small["summary"]
    assert s["n_grains"] == len(small["grains"]) == len(np.unique(small["atoms"]["mol"]))
    assert s["elements_per_grain"] == pytest.approx(s["n_elements"] / s["n_grains"])
    assert 80 <= s["elements_per_grain"] <= 150
    for kind in ("eq1", "virial"):
        for key in ("gb_abs_sxx_max_GPa", "gb_abs_syy_max_GPa", "gb_abs_sxy_max_GPa",
                    "gb_pressure_min_GPa", "gb_pressure_max_GPa", "gb_stress_rms_GPa",
                    "all_stress_rms_GPa"):
            assert math.isfinite(s[f"{kind}_{key}"]), key
        assert s[f"{kind}_gb_pressure_min_GPa"] <= s[f"{kind}_gb_pressure_max_GPa"]
        assert 0 < s[f"{kind}_gb_stress_rms_GPa"] <= max(s[f"{kind}_gb_abs_sxx_max_GPa"],
                                                         s[f"{kind}_gb_abs_syy_max_GPa"])
    assert 0 < s["n_gb_elements"] < s["n_elements"]
    # unloaded: the mean stresses are small next to the local ones
    assert abs(s["mean_pxx_Pa"]) < 0.05e9 and abs(s["mean_pyy_Pa"]) < 0.05e9
    assert "build_polycrystal summary" in small["screen"]


# ---------------------------------------------------------------------------------------------
# orientations


def test_orientation_measurement_matches_placement(placed):
    """The orientation measured from the elements (plot_specimen.grain_orientations) is the
    random angle each particle was rotated by (placement only: no deformation), within 1e-6 deg."""
    for box, atoms, grains in placed:
        meas = grain_orientations(box, atoms)
        for row in grains:
            g, theta, n_placed = int(row[0]), row[4], int(row[5])
            cx, cy, th, n, order = meas[g]
            assert n == n_placed
            assert abs((th - theta + 30.0) % 60.0 - 30.0) < 1e-6, (g, th, theta)
            assert order == pytest.approx(1.0, abs=1e-9)


def test_orientations_uniform(placed):
    """KS test of the measured orientations mod 60 deg against uniform [0, 60), pooled over two
    seeds (~270 grains): p > 0.01. Power check: the same test rejects (p < 1e-4) the same angles
    squeezed into [0, 45) deg, a non-uniform set of the same size."""
    theta = np.array([v[2] for box, atoms, _ in placed
                      for v in grain_orientations(box, atoms).values()])
    assert len(theta) >= 200
    d, p = ks_uniform(theta, 0.0, 60.0)
    assert p > 0.01, f"orientations not uniform: D = {d:.3f}, p = {p:.2g}, n = {len(theta)}"
    d_bad, p_bad = ks_uniform(theta * 0.75, 0.0, 60.0)
    assert p_bad < 1e-4, f"the KS test cannot tell a 25 % squeeze: D = {d_bad:.3f}"


def test_compacted_grains_keep_their_lattice(small):
    """After compaction each grain is still a lattice: the median orientational order
    |mean exp(6 i phi)| over the grains is > 0.7 (1 for a perfect lattice, ~0 for no order)."""
    meas = grain_orientations(small["box"], small["atoms"])
    order = np.array([v[4] for v in meas.values()])
    assert np.median(order) > 0.7, f"grain order {np.round(order, 2)}"


#: the grains at their own lattice spacing (geometry of the data file, dm2tools.specimen): the
#: same-grain pairs within 1.01 d at a mean r/d of at most 1.0002 (a residual strain of 2e-4,
#: ~0.03 GPa of copper's lattice modulus 1.4e11 Pa: the size the residual-stress bound allows)
#: and fewer than 1 % of them beyond 1.005 d (half-way to rmax). Measured (dm2 specimen): the
#: small specimen 1.00008 / 0.26 %, the default one of seed 12345 1.00012 / 0.51 %; with the
#: first version's anneal (anneal all, every link yielding) 1.00284 / 24 % and 1.00242 / 19.6 %
PRESTRETCH_MEAN_MAX, PRESTRETCH_BEYOND_MAX = 1.0002, 0.01


def test_grains_are_not_pre_stretched(small):
    """The anneal relieves the boundaries, not the grain interiors: the grains' lattices are
    at their natural spacing (the bounds above), from the data file alone."""
    from dm2tools import specimen

    stats, _ = specimen.lattice_stretch(*specimen.specimen_arrays(small["dir"] / "small.data"))
    # the lattice is what is measured: a perfect one has 3 nearest-neighbour pairs per element,
    # the grains here ~2.25 (boundaries, defects of the compaction); fewer than 2 would mean the
    # pairs of the lattice were missed
    assert stats["pairs"] > 2 * small["summary"]["n_elements"]
    assert stats["mean_r_over_d"] <= PRESTRETCH_MEAN_MAX, stats
    assert stats["fraction_beyond_1.005d"] < PRESTRETCH_BEYOND_MAX, stats


def test_the_first_anneal_alone_pre_stretches_the_grains(lmp, dm2_env, tmp_path):
    """The same specimen with the first stage of the anneal alone (-var anneal all: the
    temporary yield on every link, the slip of leaving the interior links yielding): the
    grains keep the plastic stretch of their links, beyond both bounds, so the test above
    can fail; its residual stress is within the bound all the same."""
    from dm2tools import specimen

    build(lmp, dm2_env, tmp_path, dict(SMALL, prefix="all", anneal="all"))
    stats, _ = specimen.lattice_stretch(*specimen.specimen_arrays(tmp_path / "all.data"))
    assert stats["mean_r_over_d"] > PRESTRETCH_MEAN_MAX + 5e-4, stats
    assert stats["fraction_beyond_1.005d"] > 5 * PRESTRETCH_BEYOND_MAX, stats
    summary = json.loads((tmp_path / "all_summary.json").read_text())
    assert summary["anneal_stages"] == 1
    assert summary["eq1_gb_abs_syy_max_GPa"] <= RESIDUAL_BOUND_GPA


# ---------------------------------------------------------------------------------------------
# grains and links, from the restart


def open_specimen(restart):
    """A LAMMPS instance (Python module) with the specimen restart read back as the decks do."""
    import lammps

    lmp = lammps.lammps(cmdargs=["-nocite", "-log", "none", "-screen", "none"])
    lmp.commands_string(f"""
        read_restart {restart}
        fix props all property/atom mol temperature ghost yes
        neighbor 2.0e-7 bin
        comm_modify vel yes
    """)
    return lmp


@pytest.fixture(scope="module")
def links(small, dm2_env):
    """From the restart, through the LAMMPS Python module: ids, mol, and the linked pairs."""
    lmp = open_specimen(small["dir"] / "small.restart")
    try:
        lmp.commands_string("""
            compute X all pair dm2
            compute pl all pair/local dist p1
            compute ids all property/local patom1 patom2
            thermo_style custom step c_X[4]
            run 0
        """)
        from lammps import LMP_STYLE_GLOBAL, LMP_STYLE_LOCAL, LMP_TYPE_ARRAY, LMP_TYPE_VECTOR
        nlinks = lmp.numpy.extract_compute("X", LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR)[3]
        pl = np.array(lmp.numpy.extract_compute("pl", LMP_STYLE_LOCAL, LMP_TYPE_ARRAY))
        ids = np.array(lmp.numpy.extract_compute("ids", LMP_STYLE_LOCAL, LMP_TYPE_ARRAY))
        tag = np.array(lmp.numpy.extract_atom("id"))[: lmp.extract_global("nlocal")]
        mol = np.array(lmp.numpy.extract_atom("molecule"))[: lmp.extract_global("nlocal")]
    finally:
        lmp.close()
    linked = pl[:, 1] > 0.5
    mol_of = dict(zip(tag.tolist(), mol.tolist()))
    pairs = ids[linked].astype(int)
    return {"nlinks": int(round(nlinks)), "pairs": pairs, "mol_of": mol_of, "tag": tag,
            "mol": mol}


def pieces(nodes, edges):
    """Sizes of the connected pieces of the graph (nodes, edges), largest first."""
    parent = {v: v for v in nodes}

    def find(v):
        while parent[v] != v:
            parent[v] = parent[parent[v]]
            v = parent[v]
        return v

    for a, b in edges:
        ra, rb = find(a), find(b)
        if ra != rb:
            parent[ra] = rb
    roots = [find(v) for v in nodes]
    return sorted(np.unique(roots, return_counts=True)[1].tolist(), reverse=True)


def test_every_grain_is_one_linked_molecule(small, links):
    """Each grain keeps its elements (one molecule ID, the placed count) and they are one
    cluster through links between elements of that grain, except for a few elements whose
    interior links all broke in the compaction and which bonded to a neighbouring grain instead:
    every other piece has at most 3 elements, at most 1 % of all elements are outside their
    grain's main piece, and the single-element pieces are exactly the elements the deck reports
    as linked only to other grains or as unlinked. An unlinked element is one whose links all
    broke in the compaction and that sits free in a pore (a rattler of the 95 % dense packing):
    the deck counts them (the default specimen has 2 of 15,212), the restart's links give the
    same ones, and they are at most 0.5 % of the elements (this small specimen of copper.in's
    values: 1 of ~800; it had none only while the builder took another alpha when run away
    from inputs/)."""
    mol_of, pairs = links["mol_of"], links["pairs"]
    counts = dict(zip(*np.unique(links["mol"], return_counts=True)))
    for row in small["grains"]:
        assert counts[int(row[0])] == int(row[5]), f"grain {int(row[0])} lost or gained elements"
    assert len(counts) == len(small["grains"])
    members = {}
    for t, m in mol_of.items():
        members.setdefault(m, []).append(t)
    by_grain = {}
    for a, b in pairs:
        if mol_of[a] == mol_of[b]:
            by_grain.setdefault(mol_of[a], []).append((a, b))
    outside = singles = 0
    for g, elems in members.items():
        sizes = pieces(elems, by_grain.get(g, []))
        rest = sizes[1:]
        assert all(k <= 3 for k in rest), f"grain {g} is split into pieces {sizes}"
        outside += sum(rest)
        singles += rest.count(1)
    assert outside <= 0.01 * len(mol_of), f"{outside} elements outside their grain's main piece"
    unlinked = set(mol_of) - set(pairs.ravel().tolist())
    assert len(unlinked) == small["summary"]["n_elements_unlinked"]
    assert len(unlinked) <= 0.005 * len(mol_of), f"{len(unlinked)} elements without a link"
    assert singles == small["summary"]["n_elements_linked_only_to_other_grains"] + len(unlinked)


def test_grain_boundary_links_exist(small, links):
    """Links between different grains exist after compaction (the summary's count, recounted
    from the restart) and every grain is linked to at least one other grain."""
    mol_of, pairs = links["mol_of"], links["pairs"]
    gb = [(mol_of[a], mol_of[b]) for a, b in pairs if mol_of[a] != mol_of[b]]
    assert len(gb) == small["summary"]["gb_links"]
    assert len(gb) >= 10 * small["summary"]["n_grains"]
    linked_grains = {g for pair in gb for g in pair}
    assert linked_grains == set(mol_of.values())


# ---------------------------------------------------------------------------------------------
# the files load back


@pytest.mark.parametrize("np_", [1, 2])
def test_restart_keeps_links(small, run_lmp, np_):
    """read_restart + run 0 gives the link count of the build (c_X[4]), on 1 and 2 ranks, and
    forms no link (rmin = 0.9 r0 is what the restart holds)."""
    restart = small["dir"] / "small.restart"
    run = run_lmp(f"""
        read_restart {restart}
        fix props all property/atom mol temperature ghost yes
        neighbor 2.0e-7 bin
        comm_modify vel yes
        compute X all pair dm2
        thermo_style custom step c_X[3] c_X[4]
        run 0
        print "LINKS $(c_X[4])"
        print "FORMED $(c_X[3])"
    """, np=np_).check()
    assert printed(run.log, "LINKS") == small["summary"]["links"]
    assert printed(run.log, "FORMED") == 0


def test_data_file_loads(small, run_lmp):
    """read_data with the props section (molecule IDs, temperatures) restores the elements, their
    grains, mass and diameter."""
    data = small["dir"] / "small.data"
    s, atoms = small["summary"], small["atoms"]
    last = int(atoms["id"].max())
    run = run_lmp(f"""
        units si
        dimension 2
        boundary p s p
        atom_style sphere
        atom_modify map array
        fix props all property/atom mol temperature ghost yes
        read_data {data} fix props NULL props
        print "ATOMS $(count(all))"
        print "MASS $(mass[1])"
        print "DIAM $(2*radius[1])"
        print "MOLFIRST $(mol[1])"
        print "MOLLAST $(mol[{last}])"
    """).check()
    assert printed(run.log, "ATOMS") == s["n_elements"]
    assert printed(run.log, "MASS") == pytest.approx(8930.0 * math.sqrt(3.0) / 2.0 * D * D,
                                                     rel=1e-9)
    assert printed(run.log, "DIAM") == pytest.approx(D, rel=1e-9)
    assert printed(run.log, "MOLFIRST") == atoms["mol"][0]
    assert printed(run.log, "MOLLAST") == atoms["mol"][-1]
    assert atoms["mol"].min() >= 1 and len(np.unique(atoms["mol"])) == s["n_grains"]


def test_pair_coeff_keeps_link_history(run_lmp):
    """The build relies on it: re-issuing pair_coeff (rmin r0 -> 0.9 r0) keeps every link. A
    compressed lattice (r = 0.95 r0 < r0: links form at rmin = r0 but not at 0.9 r0) without
    link/init: the links formed with rmin = r0 survive the change and a further run."""
    from dm2decks import ALPHA, CN, RMAX, hex_lattice

    r0 = D
    run = run_lmp(hex_lattice(6, 4, link=False) + f"""
        pair_coeff 1 1 {ALPHA} 1 2 {r0} {r0} {RMAX} {CN}
        timestep 1.0e-11
        change_box all x scale 0.95 y scale 0.95 remap
        thermo_style custom step c_dm2[4]
        run 0
        print "BEFORE $(c_dm2[4])"
        pair_coeff 1 1 {ALPHA} 1 2 {r0} {0.9 * r0} {RMAX} {CN}
        run 0
        print "AFTER $(c_dm2[4])"
        run 50
        print "LATER $(c_dm2[4])"
    """).check()
    before, after, later = (printed(run.log, k) for k in ("BEFORE", "AFTER", "LATER"))
    assert before == 3 * 6 * 4 * 2, "a compressed lattice at rmin = r0: every neighbour linked"
    assert after == before and later == before


# ---------------------------------------------------------------------------------------------
# what the builder guarantees: the paper's residual stress, a flat face, the boundary states

RESIDUAL_BOUND_GPA = 0.05     # the paper's bound on the residual stress of grain-boundary elements


def residual_stress(restart):
    """Residual stress of every element of a specimen restart, recomputed here through the LAMMPS
    Python module, and the grain-boundary elements (those with a link to another grain, the
    builder's definition): (eq1 components sxx sxy syx syy [Pa], virial pressure / Ae [Pa],
    grain-boundary mask)."""
    from lammps import LMP_STYLE_ATOM, LMP_TYPE_ARRAY

    lmp = open_specimen(restart)
    try:
        lmp.commands_string("""
            run 0 post no
            compute E all dm2/stress/atom
            compute S all stress/atom NULL virial
            compute A all dm2/atom
            run 0 post no
        """)
        eq1 = np.array(lmp.numpy.extract_compute("E", LMP_STYLE_ATOM, LMP_TYPE_ARRAY))[:, :4]
        virial = np.array(lmp.numpy.extract_compute("S", LMP_STYLE_ATOM, LMP_TYPE_ARRAY))
        pressure = -0.5 * (virial[:, 0] + virial[:, 1]) / AE
        eq1 = eq1.copy()
        lmp.commands_string("neigh_modify exclude molecule/intra all\nrun 0 post no")
        gb_links = np.array(lmp.numpy.extract_compute("A", LMP_STYLE_ATOM, LMP_TYPE_ARRAY))[:, 0]
        gb = gb_links > 0
    finally:
        lmp.close()
    return eq1, pressure, gb


def test_residual_stress_within_the_papers_bound(small):
    """After unloading and the anneal every grain-boundary element carries less than 0.05 GPa
    (the paper's bound), in every Eq. (1) component and in the virial pressure; recomputed here
    from the restart, and equal to the builder's own report (same state, same computes: to
    round-off, 1e-6 relative)."""
    s = small["summary"]
    eq1, pressure, gb = residual_stress(small["dir"] / "small.restart")
    assert gb.sum() == s["n_gb_elements"]
    eq1_max = np.abs(eq1[gb]).max() * 1e-9
    assert eq1_max == pytest.approx(max(s["eq1_gb_abs_sxx_max_GPa"], s["eq1_gb_abs_syy_max_GPa"],
                                        s["eq1_gb_abs_sxy_max_GPa"]), rel=1e-6)
    assert pressure[gb].max() * 1e-9 == pytest.approx(s["virial_gb_pressure_max_GPa"], rel=1e-6)
    assert eq1_max <= RESIDUAL_BOUND_GPA, f"Eq. (1) residual stress {eq1_max:.3f} GPa"
    assert np.abs(pressure[gb]).max() * 1e-9 <= RESIDUAL_BOUND_GPA
    for kind in ("eq1", "virial"):
        assert max(abs(s[f"{kind}_gb_pressure_min_GPa"]),
                   abs(s[f"{kind}_gb_pressure_max_GPa"])) <= RESIDUAL_BOUND_GPA


def test_without_the_anneal_the_residual_stress_exceeds_the_bound(lmp, dm2_env, tmp_path):
    """The same specimen built without the anneal (-var anneal no): the springback leaves
    grain-boundary elements at several times the bound, so the test above can fail."""
    build(lmp, dm2_env, tmp_path, dict(SMALL, prefix="raw", anneal="no"))
    eq1, pressure, gb = residual_stress(tmp_path / "raw.restart")
    assert np.abs(eq1[gb]).max() * 1e-9 > 2 * RESIDUAL_BOUND_GPA


FACE_MEAN_UM, FACE_MAX_UM = 0.03, 0.15


def face_offsets(box, atoms):
    """Over 2 um columns, the height of each column's lowest element centre above the
    specimen's lowest (m): dm2tools.specimen's, what `dm2 specimen` reports."""
    from dm2tools.specimen import face_offsets as offsets

    return offsets(box, atoms, D)


def test_impact_face_is_flat(small):
    """The face that meets the impact wall (the bottom) is flat: the lowest element centre of
    every 2 um column lies within 0.15 um of the specimen's lowest, 0.03 um on average
    (measured: 0.009 and 0.10 on this specimen, 0.001 and 0.015 on the default one; at 89 m/s
    0.1 um is 1.1 ns of delay)."""
    lowest = face_offsets(small["box"], small["atoms"])
    assert lowest.mean() <= FACE_MEAN_UM * 1e-6, f"mean {lowest.mean() * 1e6:.3f} um"
    assert lowest.max() <= FACE_MAX_UM * 1e-6, f"max {lowest.max() * 1e6:.3f} um"


def test_a_free_bottom_leaves_the_face_rough(lmp, dm2_env, tmp_path):
    """The same specimen relaxed with a free bottom (-var face free) is rough beyond both
    bounds (measured: 0.26 um on average, 0.61 at most), so the test above can fail."""
    build(lmp, dm2_env, tmp_path, dict(SMALL, prefix="free", face="free"))
    lowest = face_offsets(*read_data(tmp_path / "free.data"))
    assert lowest.mean() > FACE_MEAN_UM * 1e-6 and lowest.max() > FACE_MAX_UM * 1e-6


def test_boundary_state_counts_add_up(small):
    """The grain-boundary pairs within 1.1 d (the pair cutoff) by state: linked, touching
    unlinked (r <= r0), open (r > r0). Each pair of the builder's list has exactly one state;
    the touching ones are at r <= r0 and the open ones beyond; the linked count is the summary's
    grain-boundary link count; and the number of pairs of different grains within 1.1 d,
    counted here from the data file (periodic in x), is the length of the list."""
    s = small["summary"]
    lines = (small["dir"] / "small_gbpairs.txt").read_text().splitlines()
    head = next(i for i, line in enumerate(lines) if line.startswith("ITEM: ENTRIES"))
    assert lines[head].split()[2:] == ["id1", "id2", "dist", "linked", "touching", "open"]
    pairs = np.loadtxt(lines[head + 1:], ndmin=2)
    id1, id2, dist, linked, touching, open_ = pairs.T
    assert np.all(linked + touching + open_ == 1)
    assert np.all(dist[touching == 1] <= D) and np.all(dist[open_ == 1] > D)
    assert linked.sum() == s["gb_pairs_linked"] == s["gb_links"]
    assert touching.sum() == s["gb_pairs_touching_unlinked"]
    assert open_.sum() == s["gb_pairs_open"]
    assert np.all(dist <= 1.1 * D)
    box, atoms = small["box"], small["atoms"]
    width = box["xhi"] - box["xlo"]
    x, y, mol = atoms["x"], atoms["y"], atoms["mol"]
    dx = x[:, None] - x[None, :]
    dx -= width * np.round(dx / width)
    r = np.hypot(dx, y[:, None] - y[None, :])
    iu = np.triu_indices(len(x), 1)
    near = (r[iu] < 1.1 * D) & (mol[iu[0]] != mol[iu[1]])
    assert near.sum() == len(dist)
    # the same pairs: each listed pair is of two grains at the listed distance
    index = {int(t): k for k, t in enumerate(atoms["id"])}
    a, b = [np.array([index[int(t)] for t in ids]) for ids in (id1, id2)]
    assert np.all(mol[a] != mol[b])
    assert np.allclose(r[a, b], dist, rtol=1e-8, atol=0.0)    # written with 10 digits
    assert 0.0 < s["void_fraction"] == pytest.approx(1.0 - s["density_unloaded"])

"""compute dm2/stress/atom (Eq. 1) and dm2/strain/atom (Eqs. 3-4) in 3D, against values computed
here: a uniformly strained FCC lattice of spheres (12 neighbours at r0) has the Eq. 1 sum over its
bonds, written out with numpy; a uniform velocity gradient gives Eq. 4's average over the 12 bond
directions (a third of the strain rate, with fabric yes the strain rate itself). And newton on and
off give the same stress (ghost pairs are then computed by both owners, each tallying its own
element).
"""

import itertools
import math

import numpy as np
import pytest

from dm2decks import D, central_force, hex_lattice, read_dump

ALPHA3 = 53.4e-3 * D      # the 3D decks' alpha (per element, dm2decks.hex_lattice)


def gather(lmp, name, count=1):
    a = np.ctypeslib.as_array(lmp.gather_atoms(name, 1, count)).copy()
    return a.reshape(-1, count) if count > 1 else a


def gather_compute(lmp, cid, ncol):
    return np.ctypeslib.as_array(lmp.gather(f"c_{cid}", 1, ncol)).copy().reshape(-1, ncol)


FCC_BONDS = np.array([v for v in itertools.product((-1.0, 0.0, 1.0), repeat=3)
                      if sum(abs(c) for c in v) == 2]) / math.sqrt(2.0)    # 12 unit vectors


def eq1_fcc_stress(strain):
    """Eq. (1) for an element of an FCC lattice strained by diag(1 + strain): sigma_ab =
    (1/2A) sum_k sign(b_a) f_b over the 12 bonds b, f = -F_P(|b|) b/|b| the force on the element,
    A = pi d^2 / 4 (a neighbour in the section plane, b_a = 0, counts on neither side)."""
    area = math.pi * D * D / 4
    sig = np.zeros((3, 3))
    for n in FCC_BONDS:
        b = n * D * (1.0 + np.asarray(strain))
        r = np.linalg.norm(b)
        f = -central_force(r, alpha=ALPHA3) * b / r
        for a in range(3):
            s = 0.0 if abs(b[a]) < 1e-6 * r else math.copysign(1.0, b[a])
            sig[a] += s * f / (2 * area)
    return sig


def strained_fcc(make_lammps, strain, newton="on"):
    lmp = make_lammps()
    lmp.commands_string(hex_lattice(4, 4, dim=3, newton=newton))
    lmp.command("run 0")    # links at r0, then strain the box
    ex, ey, ez = (1.0 + e for e in strain)
    lmp.command(f"change_box all x scale {ex} y scale {ey} z scale {ez} remap")
    lmp.command("compute s all dm2/stress/atom")
    lmp.command("dump d all custom 1 /dev/null c_s[1]")    # a consumer on this step
    lmp.command("run 0")
    s = gather_compute(lmp, "s", 10)
    nlinks = lmp.extract_compute("dm2", 0, 1)[3]
    natoms = lmp.get_natoms()
    lmp.close()
    return s, nlinks, natoms


STRAIN = (0.003, -0.002, 0.001)


@pytest.mark.parametrize("newton", ["on", "off"])
def test_stress_3d_strained_fcc_equals_eq1(make_lammps, newton):
    """Every element of a periodic FCC lattice strained by (0.3 %, -0.2 %, 0.1 %) has the
    stress of the Eq. (1) sum over its 12 bonds (all linked), each of the 9 components and the
    pressure -(sxx + syy + szz)/3. Measured: 3.6e-13 (newton on), 4.4e-13 (off) of the
    largest component: the positions scaled by change_box carry round-off of 1e-16 x (box
    length 5.7 d), 2e-13 of the strain displacement; bound 2e-12. Tension positive along x."""
    s, nlinks, natoms = strained_fcc(make_lammps, STRAIN, newton)
    assert nlinks == 6 * natoms, "every element must keep its 12 links"
    expected = eq1_fcc_stress(STRAIN)
    scale = np.abs(expected).max()
    err = np.max(np.abs(s[:, :9] - expected.reshape(1, 9)))
    assert err < 2e-12 * scale, (s[:2], expected)
    # the three normal stresses differ (the test tells the columns apart)
    assert expected[0, 0] > expected[2, 2] > expected[1, 1] and expected[0, 0] > 0
    np.testing.assert_allclose(s[:, 9], -(s[:, 0] + s[:, 4] + s[:, 8]) / 3, rtol=1e-12,
                               atol=1e-15 * scale)


def stress_deck(strain, newton, dump):
    ex, ey, ez = (1.0 + e for e in strain)
    return (hex_lattice(4, 4, dim=3, newton=newton) + "run 0\n"
            f"change_box all x scale {ex} y scale {ey} z scale {ez} remap\n"
            "compute s all dm2/stress/atom\n"
            f"dump d all custom 1 {dump} id c_s[*]\n"
            "dump_modify d sort id format float %.17g\nrun 0\n")


@pytest.mark.parametrize("np_", [1, 2])
def test_stress_newton_off_equals_newton_on(run_lmp, tmp_path, np_):
    """The same strained lattice with newton on (each pair once, the partner's share sent back
    by reverse communication) and off (a pair with a ghost computed on both sides, each side
    tallying its own element), on 1 and 2 MPI ranks: the same per-element stress. The force of a
    pair through the periodic boundary is computed from the two sides' image positions, which
    differ by round-off (x + L): measured differences 1.1e-13 of the largest component (1 rank);
    bound 1e-12. (With newton off, a tally that gave a local partner j no share of the pair
    loses about half of each element's bonds and fails here.)"""
    res = {}
    for newton in ("on", "off"):
        dump = tmp_path / f"s_{newton}_{np_}.dump"
        run_lmp(stress_deck(STRAIN, newton, dump), np=np_).check()
        res[newton] = read_dump(dump)
    on, off = res["on"], res["off"]
    assert np.array_equal(on[:, 0], off[:, 0]) and len(on) == 256
    scale = np.abs(on[:, 1:]).max()
    assert np.max(np.abs(on[:, 1:] - off[:, 1:])) <= 1e-12 * scale
    expected = eq1_fcc_stress(STRAIN).reshape(9)
    assert np.max(np.abs(off[:, 1:10] - expected)) < 2e-12 * scale


@pytest.mark.parametrize("fabric,factor", [("no", 1.0 / 3.0), ("yes", 1.0)])
def test_strain_rate_3d_of_uniform_flow(make_lammps, fabric, factor):
    """Velocity field v = L x (a full 3 x 3 gradient, spins zero) on a periodic FCC lattice: each
    interacting pair has v_s = L b, so Eq. (4)'s average over the 12 bond directions is
    sym(L <n (x) n>) = sym(L) / 3 for the strain rate and asym(L) / 3 for the spin (the FCC
    fabric <n (x) n> is I/3, computed here too); with `fabric yes` sym(L) and asym(L). Columns
    exx eyy ezz exy exz eyz wxy wxz wyz. Elements within d of a periodic seam are left out (their
    relative velocity jumps). Measured: 3.5e-16 of the largest entry of L (63 elements);
    bound 5e-15."""
    grad = np.array([[2.0, 1.0, -0.5], [-3.0, -1.0, 0.7], [0.4, 1.5, 0.3]]) * 1e6
    fab = np.einsum("ka,kb->ab", FCC_BONDS, FCC_BONDS) / len(FCC_BONDS)
    assert np.allclose(fab, np.eye(3) / 3, atol=1e-15)
    lmp = make_lammps()
    lmp.commands_string(hex_lattice(4, 4, dim=3))
    lmp.command("run 0")
    for a, comp in enumerate("xyz"):
        lmp.command(f"variable v{comp} atom " + "+".join(
            f"({grad[a, b]})*{c}" for b, c in enumerate("xyz")))
    lmp.command("velocity all set v_vx v_vy v_vz units box")
    lmp.command(f"compute e all dm2/strain/atom fabric {fabric}")
    lmp.command("dump d all custom 1 /dev/null c_e[1]")
    lmp.command("run 0")
    e = gather_compute(lmp, "e", 9)
    x = gather(lmp, "x", 3)
    box = lmp.extract_box()
    lmp.close()
    lo, hi = np.array(box[0]), np.array(box[1])
    inner = np.all((x > lo + 1.05 * D) & (x < hi - 1.05 * D), axis=1)
    sym, asym = 0.5 * (grad + grad.T), 0.5 * (grad - grad.T)
    expected = factor * np.array([sym[0, 0], sym[1, 1], sym[2, 2], sym[0, 1], sym[0, 2],
                                  sym[1, 2], asym[0, 1], asym[0, 2], asym[1, 2]])
    scale = np.abs(grad).max()
    assert inner.sum() >= 8
    err = np.max(np.abs(e[inner] - expected))
    assert err < 5e-15 * scale, (e[inner][:2], expected)

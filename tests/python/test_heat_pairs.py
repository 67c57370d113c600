"""fix dm2/heat on two or three elements, against values computed here by hand: the split of a
pair's heat between its two elements (Eq. 12: half each), the exchange of Eq. 13 between two
elements at T1, T2 (2D area d x 1 m, 3D pi d^2 / 4, d the mean diameter), only over linked or
contacting pairs (a neighbour inside the cutoff, neither linked nor touching, does not conduct),
and with the ghost temperatures kept current every step (the pair that conducts across a
periodic boundary sees its partner through a ghost).
"""

import math

import numpy as np
import pytest

from dm2decks import ALPHA, CN, D, MASS, MASS3, RMAX, RMIN

DT = 1.0e-11
CV, LAMBDA = 385.0, 401.0      # copper, lammps-pkg-dm2/doc/model.md §5
FULL = "ct 5.0 kt 5.0e10"      # 2D full model: shear spring and tangential damping on the link


def gather(lmp, name, count=1):
    a = np.ctypeslib.as_array(lmp.gather_atoms(name, 1, count)).copy()
    return a.reshape(-1, count) if count > 1 else a


def temperatures(lmp):
    return np.ctypeslib.as_array(lmp.gather("c_pT", 1, 1)).copy()


# ----------------------------------------------------------------------------------------------
# the heat of a pair goes half to each element


def split_deck(fastpath, model, cv2):
    """Two free elements linked at r0, element 2 of 1.7 times the mass of element 1, moving apart
    and sideways with a spin: the link's damping (and, full model, its shear spring and tangential
    damping) turns the relative motion into heat. Element 1 in fix heat1 (cv), element 2 in fix
    heat2 (cv2), no conduction: each temperature rise is de_i / (cv_i M_i)."""
    extra = FULL if model == "full" else ""
    return (
        "units si\ndimension 2\nboundary f f p\natom_style sphere\natom_modify map array\n"
        "comm_modify vel yes\nnewton on\nfix T all property/atom temperature ghost yes\n"
        "region box block -3e-6 4e-6 -3e-6 3e-6 -0.5 0.5 units box\ncreate_box 1 box\n"
        f"create_atoms 1 single 0 0 0 units box\ncreate_atoms 1 single {D} 0 0 units box\n"
        f"set type 1 diameter {D}\nset atom 1 mass {MASS}\nset atom 2 mass {1.7 * MASS}\n"
        "set group all temperature 0\n"
        f"pair_style dm2 1.1e-6 fastpath {fastpath} link/init {1.005 * D}\n"
        f"pair_coeff 1 1 {ALPHA} 1 2 {D} {RMIN} {RMAX} {CN} {extra}\n"
        "neighbor 2e-7 bin\ngroup one id 1\ngroup two id 2\n"
        "velocity two set 4.0 3.0 0 units box\nset atom 2 omega 0 0 2e6\n"
        "fix nve all nve/sphere disc\nfix 2d all enforce2d\n"
        f"fix heat1 one dm2/heat {CV} 0 tref 0 conduction no\n"
        f"fix heat2 two dm2/heat {cv2} 0 tref 0 conduction no\n"
        "compute dm2 all pair dm2\ncompute pT all property/atom temperature\n"
        f"timestep {DT}\nthermo_style custom step c_dm2[1] c_dm2[4]\nrun 300\n"
    )


@pytest.mark.parametrize("model", ["paper", "full"])
@pytest.mark.parametrize("fastpath", ["yes", "no"])
def test_pair_heat_is_split_equally(make_lammps, fastpath, model):
    """Eq. (12): each element of a pair takes half its dissipated energy. With masses M, 1.7 M
    and cv, 2 cv the temperature rises are in the ratio 1 / (cv M) : 1 / (2 cv 1.7 M), i.e.
    cv_1 M_1 dT_1 = cv_2 M_2 dT_2, and together they are what the pair dissipated (c_dm2[1]).
    Both the inline loop (fastpath yes: elastic links, the paper's model and the full model's)
    and the general law (no). Exact but for round-off of 300 sums (T starts at 0 K, so nothing
    cancels): measured relative differences <= 5.5e-16 (split) and 9e-16 (total); bound 1e-14. (Giving the whole heat to one element keeps the total and fails the
    split by 100 %.)"""
    lmp = make_lammps()
    lmp.commands_string(split_deck(fastpath, model, 2.0 * CV))
    t = temperatures(lmp)
    mass = gather(lmp, "rmass")
    diss = lmp.extract_compute("dm2", 0, 1)[0]
    links = lmp.extract_compute("dm2", 0, 1)[3]
    lmp.close()
    assert links == 1.0, "the link must hold: the test is of the elastic link's damping"
    heat = np.array([CV, 2.0 * CV]) * mass * t
    ke_rel = 0.5 * (1.7 / 2.7) * MASS * (4.0 ** 2 + 3.0 ** 2)    # of the relative motion
    assert heat.sum() > 0.3 * ke_rel, "too little heat to test the split"
    assert abs(heat[0] - heat[1]) < 1e-14 * heat.sum(), heat
    assert heat.sum() == pytest.approx(diss, rel=1e-14)


# ----------------------------------------------------------------------------------------------
# Eq. (13) between two elements, across a periodic boundary; a third one near but not touching


def conduction_deck(dim, t1, t2, t3, diam2=1.0, fastpath="yes"):
    """Elements A at x = 0.5 d and B at 1.5 d in a box periodic in x of length 2 d: A and B are
    linked twice, directly and through the periodic boundary (B's image at -0.5 d), each bond at
    r = d. Element C at 1.05 d from B (no link: link/init links only below 1.005 d; no contact:
    beyond r0), inside the cutoff 1.1 d + skin, more than 1.4 d from A. At rest, no damping:
    the temperatures change by conduction alone."""
    yc = 1.05 * D
    if dim == 3:
        mass, alpha = MASS3, ALPHA * D
        head = ("units si\ndimension 3\nboundary p f f\natom_style sphere\n"
                f"region box block 0 {2 * D} -2e-6 3e-6 -2e-6 2e-6 units box\n")
        integrate = "fix nve all nve/sphere\n"
    else:
        mass, alpha = MASS, ALPHA
        head = ("units si\ndimension 2\nboundary p f p\natom_style sphere\n"
                f"region box block 0 {2 * D} -2e-6 3e-6 -0.5 0.5 units box\n")
        integrate = "fix nve all nve/sphere disc\nfix 2d all enforce2d\n"
    return (
        head + "atom_modify map array\ncomm_modify vel yes\n"
        "fix T all property/atom temperature ghost yes\ncreate_box 1 box\n"
        f"create_atoms 1 single {0.5 * D} 0 0 units box\n"
        f"create_atoms 1 single {1.5 * D} 0 0 units box\n"
        f"create_atoms 1 single {1.5 * D} {yc} 0 units box\n"
        f"set type 1 mass {mass}\nset type 1 diameter {D}\nset atom 2 diameter {diam2 * D}\n"
        f"set atom 1 temperature {t1}\nset atom 2 temperature {t2}\n"
        f"set atom 3 temperature {t3}\n"
        f"pair_style dm2 1.1e-6 fastpath {fastpath} link/init {1.005 * D}\n"
        f"pair_coeff 1 1 {alpha} 1 2 {D} {RMIN} {RMAX} 0.0\n"
        "neighbor 2e-7 bin\nneigh_modify delay 0 every 1 check yes\n" + integrate +
        f"fix heat all dm2/heat {CV} {LAMBDA} tref 300\n"
        "compute dm2 all pair dm2\ncompute pT all property/atom temperature\n"
        f"timestep {DT}\nthermo_style custom step c_dm2[4]\n"
    )


@pytest.mark.parametrize("fastpath", ["yes", "no"])
@pytest.mark.parametrize("dim,diam2", [(2, 1.0), (2, 0.8), (3, 1.0), (3, 0.8)])
def test_two_element_conduction_follows_eq13(make_lammps, dim, diam2, fastpath):
    """Two elements at rest at T1 = 400 K, T2 = 300 K, joined by two bonds at r = d (one across
    the periodic boundary): each step (forward Euler) T1 += 2 g dt (T2 - T1) / (cv M) and T2 the
    opposite, g = lambda A / r, A = d_m x 1 m (2D) or pi d_m^2 / 4 (3D), d_m = R_1 + R_2 the mean
    diameter (element 2 of diameter 0.8 d in two cases), so T1 - T2 falls by (1 - 4 g dt /
    (cv M)) per step. The recurrence written out here against 200 steps, to 1e-12 relative
    (measured 1e-15: the same arithmetic in another order); the sum of the heat is conserved.
    The bond through the boundary uses element 2's ghost: with the ghost temperatures left stale
    at the end of a step (no reneighbouring happens at rest) that bond conducts with element 2's
    initial temperature and the recurrence fails.
    Element 3, 1.05 d from element 2, neither linked nor in contact, keeps its temperature
    exactly (it is in the neighbour list: it must not conduct)."""
    t1, t2, t3 = 400.0, 300.0, 700.0
    nsteps = 200
    lmp = make_lammps()
    lmp.commands_string(conduction_deck(dim, t1, t2, t3, diam2, fastpath))
    lmp.command("run 0")
    assert lmp.extract_compute("dm2", 0, 1)[3] == 2.0, "A and B must be linked twice, C not"
    mass = gather(lmp, "rmass")
    lmp.command(f"run {nsteps}")
    t = temperatures(lmp)
    x = gather(lmp, "x", 3)
    lmp.close()
    assert np.all(mass == mass[0])
    d_m = 0.5 * D + 0.5 * diam2 * D
    area = math.pi * d_m * d_m / 4 if dim == 3 else d_m
    g = LAMBDA * area / D
    k = 4.0 * g * DT / (CV * mass[0])
    assert 1e-4 < k * nsteps < 5.0, "the decay must be measurable and stable"
    expected = (t1 - t2) * (1.0 - k) ** nsteps
    assert (t[0] - t[1]) == pytest.approx(expected, rel=2e-13), (t, expected)
    assert t[0] + t[1] == pytest.approx(t1 + t2, rel=1e-14)
    assert t[2] == t3, "a neighbour neither linked nor in contact conducted"
    assert np.max(np.abs(x[:, 1] - [0.0, 0.0, 1.05 * D])) < 1e-20, "the elements must stay"

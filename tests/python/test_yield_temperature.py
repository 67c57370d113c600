"""The tension yield of a link whose two elements are at different temperatures, inside LAMMPS.

Fig. 3b of Yano & Horie (1999) as lammps-pkg-dm2/doc/pair_dm2.rst states it (Tension yield): the
yield force is F_y = f(rs) (1 - T / tmelt), f(rs) the tension of Eq. 5 at rs, with the pair's
temperature the mean of its elements', T = (T_i + T_j) / 2. Two copper elements, linked, at
200 K and 800 K (fix property/atom temperature), tmelt = 1000 K: the yield force is f(rs) / 2,
against 0.8 f(rs) at the colder element's temperature and 0.2 f(rs) at the hotter's, the values
of a pair temperature taken from one element, the min or the max. The expected values are
computed here from Eq. 5 and that rule (dm2decks.central_force), not from the C++.

The two places where pair dm2 makes a pair's temperature are both reached:
  run 0 -- the link held at 1.006 r0 (past rs = 1.004 r0): the setup of a run goes through the
           general law for every pair (pair_state()), and compute pair/local through single()
           (pair_state() too);
  run 50 -- element 2 then moves away at 1 m/s (fix move, element 1 held): in each step the
           link is stretched beyond its yield length, the pair loop's inline case must send it
           to the general law (its yield test uses the pair loop's temperature_ij) and the
           force stays at the cap. A pair temperature too low in that test keeps the link
           elastic: at step 50 its tension is ~0.62 f(rs) instead of 0.5 f(rs).
           (One too high there only sends the link to the general law, which gives the
           same force: a slip of speed, not of physics, that no force can show.)
The elements' order is swapped (which one is i of the neighbour list decides what a rule taking
one element's temperature picks), in 2D and 3D, and on 2 MPI ranks with one element on each
(the partner's temperature is a ghost's).

Tolerance: 1e-12 f(rs). On the plateau the style returns its yield force itself, fys (1 - T /
tmelt); fys and the f(rs) of the test are Eq. 5 at rs = 1.004 r0 in two forms, each losing ~2.5
digits to the cancellation in (r0/r - 1) (~1e-13 relative at most; measured 1.4e-14); the wrong
rules are 0.3 f(rs) away, 3e11 tolerances. Newton's third law: the force on element 2 is minus
that on element 1 to 1e-14 f(rs) (round-off only: the style subtracts from j what it adds to i;
measured 0).
"""

import numpy as np
import pytest
from scipy.optimize import brentq

from dm2decks import ALPHA, D, MASS, MASS3, RMAX, RMIN, central_force, read_dump, thermo_blocks

DT = 1.0e-11
TMELT = 1000.0
RS = 1.004 * D
R_START = 1.006 * D        # past rs, short of rmax = 1.01 r0
SPEED, NSTEP = 1.0, 50     # then stretched by 5e-4 r0 in 50 steps
TOL = 1.0e-12              # of f(rs)
DUMP = "write_dump all custom {f} id proc x y z fx fy fz modify sort id format float %.17g\n"


def deck(dim, np_, ti, tj, dump0, dump1):
    alpha = ALPHA if dim == 2 else ALPHA * D    # 2D: per metre of depth; 3D: per element
    mass = MASS if dim == 2 else MASS3
    z = "-0.5 0.5" if dim == 2 else "-2e-6 2e-6"
    half = 0.5 * R_START
    return (
        f"units si\ndimension {dim}\nboundary f p p\natom_style sphere\natom_modify map array\n"
        "comm_modify vel yes\nnewton on\n"
        + ("processors 2 1 1\n" if np_ == 2 else "")
        + "fix T all property/atom temperature ghost yes\n"
        f"region box block -3e-6 3e-6 -2e-6 2e-6 {z} units box\ncreate_box 1 box\n"
        f"create_atoms 1 single {-half} 0 0 units box\ncreate_atoms 1 single {half} 0 0 units box\n"
        f"set type 1 mass {mass}\nset type 1 diameter {D}\n"
        f"set atom 1 temperature {ti}\nset atom 2 temperature {tj}\n"
        f"pair_style dm2 1.5e-6 link/init {1.008 * D}\n"
        f"pair_coeff 1 1 {alpha} 1 2 {D} {RMIN} {RMAX} 0.0 rs {RS} tmelt {TMELT}\n"
        "neighbor 2.0e-7 bin\n"
        "group one id 1\ngroup two id 2\n"
        f"timestep {DT}\n"
        "compute dm2 all pair dm2\n"
        "compute pl all pair/local dist force\n"
        "compute fpl all reduce sum c_pl[2] inputs local\n"
        "compute npl all reduce sum c_pl[1] inputs local\n"
        "thermo_style custom step c_fpl c_npl c_dm2[4]\nthermo_modify format float %.17g\n"
        f"thermo {NSTEP}\n"
        "run 0\n" + DUMP.format(f=dump0)
        + "fix m1 one move linear 0 0 0 units box\n"
        f"fix m2 two move linear {SPEED} 0 0 units box\n"
        f"run {NSTEP}\n" + DUMP.format(f=dump1)
    )


def check_forces(rows, fys, cap, wrong, what):
    """rows of the dump (id proc x y z fx fy fz) of the two elements: a tension of the cap along
    x, equal and opposite, and not any of the wrong values."""
    f1, f2 = rows[0, 5:8], rows[1, 5:8]
    # element 1 (at the smaller x) is pulled towards element 2: +x
    assert abs(f1[0] - cap) <= TOL * fys, f"{what}: f1x {f1[0]!r}, expected {cap!r}"
    for w in wrong:
        assert abs(f1[0] - w) > 0.1 * fys, f"{what}: the yield force of a wrong rule, {w}"
    np.testing.assert_allclose(f1 + f2, 0.0, rtol=0, atol=1e-14 * fys, err_msg=what)
    np.testing.assert_allclose(f1[1:], 0.0, rtol=0, atol=1e-14 * fys, err_msg=what)


@pytest.mark.parametrize("dim,np_", [(2, 1), (3, 1), (2, 2)])
@pytest.mark.parametrize("ti,tj", [(200.0, 800.0), (800.0, 200.0)])
def test_link_of_two_temperatures_yields_at_their_mean(run_lmp, tmp_path, dim, np_, ti, tj):
    alpha = ALPHA if dim == 2 else ALPHA * D
    fys = -central_force(RS, alpha=alpha)           # f(rs), Eq. 5
    cap = fys * (1.0 - 0.5 * (ti + tj) / TMELT)     # at the mean temperature: fys / 2
    # one element's temperature (either), which covers the colder's (min) and the hotter's (max)
    wrong = [fys * (1.0 - t / TMELT) for t in (ti, tj)]
    assert min(abs(w - cap) for w in wrong) > 1e11 * TOL * fys

    dump0, dump1 = tmp_path / "held.dump", tmp_path / "pulled.dump"
    run = run_lmp(deck(dim, np_, ti, tj, dump0, dump1), np=np_).check()
    held, pulled = read_dump(dump0), read_dump(dump1)
    assert held[:, 0].tolist() == pulled[:, 0].tolist() == [1.0, 2.0]
    if np_ == 2:    # one element on each rank: the partner's temperature is a ghost's
        assert held[:, 1].tolist() == [0.0, 1.0], held[:, 1]
        assert pulled[:, 1].tolist() == [0.0, 1.0], pulled[:, 1]

    # run 0: held past rs, yielded at the setup of the run
    assert held[1, 2] - held[0, 2] == pytest.approx(R_START, rel=1e-15)
    check_forces(held, fys, cap, wrong, "run 0 (held at 1.006 r0)")
    blocks = thermo_blocks(run.log)
    assert len(blocks) == 2
    cols, rows = blocks[0]
    fpl, npl, links = (rows[-1][cols.index(k)] for k in ("c_fpl", "c_npl", "c_dm2[4]"))
    assert links == 1.0
    assert npl == pytest.approx(R_START, rel=1e-15), "pair/local lists the one pair once"
    # single() (compute pair/local): the signed force, tension negative
    assert abs(-fpl - cap) <= TOL * fys, (fpl, cap)

    # run 50: pulled further by 5e-4 r0, the force stays at the cap (the pair loop)
    r_end = pulled[1, 2] - pulled[0, 2]
    assert r_end == pytest.approx(R_START + SPEED * NSTEP * DT, rel=1e-13)
    check_forces(pulled, fys, cap, wrong, f"run {NSTEP} (pulled to {r_end / D:.5f} r0)")
    # a link kept elastic in the steps (what a too low pair temperature in the pair loop's
    # yield test gives) would carry more than the cap there: its elastic length would be
    # r_y + the stretch of the steps. The stretch is large enough to tell (~0.12 f(rs))
    r_y = brentq(lambda r: -central_force(r, alpha=alpha) - cap, D, RS, xtol=1e-24, rtol=1e-15)
    elastic = -central_force(r_y + (r_end - R_START), alpha=alpha)
    assert elastic - cap > 0.1 * fys, (elastic, cap)

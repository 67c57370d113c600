"""The central damping of an unlinked contact in LAMMPS (pair_style dm2 ... contact/damping).

Two copper elements, never linked (no link/init, rmin never reached), are thrown at each other
at 100 m/s from 1.02 r0, press into contact down to 0.991 r0 (the paper's cn = 25.9 kg/s is a
damping ratio of 0.67 for this contact) and come apart again. With `contact/damping limited`
(the default) the pair force on each element is never attractive; with `full` (the old law: the
damping cn vn of an opening contact is not limited) it is attractive on the steps where the
contact opens faster than F_P / cn, so the test tells the two apart. Either way kinetic +
potential + dissipated energy (compute dm2/energy) stays constant: the dissipation is tallied
with the damping force actually applied.
"""

import re

import numpy as np
import pytest

from dm2decks import ALPHA, CN, D, MASS, RMAX, RMIN

DT = 1.0e-11
V0 = 100.0            # relative speed of approach (m/s)
NSTEPS = 400          # ~20 steps to contact, ~60 in contact, then apart


def bounce_deck(mode, fastpath="yes", dt=DT, nsteps=NSTEPS):
    """Elements 1 at x = -0.51 r0 moving +V0/2 and 2 at +0.51 r0 moving -V0/2, unlinked.

    Thermo every step: r, the force along n = (x2 - x1)/r on element 1 (> 0: attraction) and on
    element 2 (< 0: attraction), the force of compute pair/local (> 0: repulsion), the energies
    of compute dm2/energy and the number of touching pairs (p2)."""
    kw = f" contact/damping {mode}" if mode else ""
    return (
        "units si\ndimension 2\nboundary f f p\natom_style sphere\natom_modify map array\n"
        "comm_modify vel yes\n"
        "region box block -3e-6 3e-6 -3e-6 3e-6 -0.5e-6 0.5e-6\ncreate_box 1 box\n"
        f"create_atoms 1 single {-0.51 * D} 0 0 units box\n"
        f"create_atoms 1 single {0.51 * D} 0 0 units box\n"
        f"set type 1 mass {MASS}\nset type 1 diameter {D}\n"
        f"pair_style dm2 1.1e-6 fastpath {fastpath}{kw}\n"
        f"pair_coeff 1 1 {ALPHA} 1 2 {D} {RMIN} {RMAX} {CN}\n"
        "neighbor 2.0e-7 bin\nneigh_modify delay 0 every 1 check yes\n"
        "group one id 1\ngroup two id 2\n"
        f"velocity one set {0.5 * V0} 0 0 units box\n"
        f"velocity two set {-0.5 * V0} 0 0 units box\n"
        "fix nve all nve/sphere disc\nfix 2d all enforce2d\n"
        "compute dm2 all pair dm2\ncompute en all dm2/energy\n"
        "compute pl all pair/local force p1 p2 p3\n"
        "compute fpl all reduce min c_pl[1] inputs local\n"
        "compute touching all reduce sum c_pl[3] inputs local\n"
        "compute linked all reduce sum c_pl[2] inputs local\n"
        "variable r equal sqrt((x[2]-x[1])^2+(y[2]-y[1])^2)\n"
        "variable f1 equal (fx[1]*(x[2]-x[1])+fy[1]*(y[2]-y[1]))/v_r\n"
        "variable f2 equal (fx[2]*(x[2]-x[1])+fy[2]*(y[2]-y[1]))/v_r\n"
        f"timestep {dt}\n"
        "thermo_style custom step v_r v_f1 v_f2 c_fpl c_touching c_linked "
        "c_en[1] c_en[2] c_en[3] c_en[4] c_en[5] c_dm2[2] c_dm2[3]\n"
        f"thermo_modify format float %.17g\nthermo 1\nrun {nsteps}\n"
    )


COLS = ["step", "r", "f1", "f2", "fpl", "touching", "linked", "ke", "kerot", "pe", "diss",
        "etot", "nbroken", "nformed"]


def thermo(log, which=0):
    """The columns of thermo block `which` of a log (0: the first run)."""
    block = re.findall(r"^\s*Step .*?\n(.*?)^Loop time", log, flags=re.M | re.S)[which]
    rows = np.array([[float(x) for x in line.split()] for line in block.strip().splitlines()])
    return {name: rows[:, k] for k, name in enumerate(COLS)}


def bounce(run_lmp, mode, **kw):
    t = thermo(run_lmp(bounce_deck(mode, **kw)).check().log)
    # the run is what the test needs: a contact that forms, is pressed and opens again, and
    # never links (rmin = 0.9 r0 is not reached) or leaves the box
    assert t["step"][-1] == kw.get("nsteps", NSTEPS)
    assert np.all(t["linked"] == 0) and np.all(t["nformed"] == 0)
    assert t["r"].min() < 0.995 * D and t["r"].min() > RMIN
    assert t["r"][0] > D and t["r"][-1] > D, "the contact must open again"
    return t


def in_contact(t):
    return t["r"] <= D


@pytest.mark.parametrize("fastpath", ["yes", "no"])
def test_limited_contact_never_pulls(run_lmp, fastpath):
    """(a) default = limited: on every step, the force of the pair on each element points away
    from the other element or is zero, and compute pair/local's normal force is >= 0; both the
    inline loop (fastpath yes) and the general law (no) apply the limit."""
    t = bounce(run_lmp, None, fastpath=fastpath)
    contact = in_contact(t)
    assert contact.sum() > 30
    assert np.array_equal(t["touching"][contact], np.ones(contact.sum()))
    # exactly: the limited normal force is fc - min(cn vn, fc) >= 0, and zero where limited
    assert np.all(t["f1"] <= 0.0), t["f1"].max()
    assert np.all(t["f2"] >= 0.0), t["f2"].min()
    assert np.all(t["fpl"][contact] >= 0.0), t["fpl"][contact].min()
    # the limit did act: steps in contact on which the contact force is exactly zero (the
    # damping held at F_P) while the elements separate
    assert np.sum((t["f1"] == 0.0) & contact) >= 3


def test_limited_is_the_default_and_fastpath_agrees(run_lmp):
    """`contact/damping limited` given explicitly gives the default's trajectory, and the
    inline loop gives the general law's (to round-off: the same law)."""
    a = bounce(run_lmp, None)
    b = bounce(run_lmp, "limited")
    c = bounce(run_lmp, "limited", fastpath="no")
    assert np.array_equal(a["r"], b["r"])
    np.testing.assert_allclose(c["r"], a["r"], rtol=0, atol=1e-12 * D)
    np.testing.assert_allclose(c["diss"], a["diss"], rtol=1e-10, atol=0)


def test_full_damping_pulls_an_opening_contact(run_lmp):
    """(b) full: the old law, the contact pulls while it opens (F_P - cn vn < 0), by up to a
    few hundred N/m here, and it is tallied as such by compute pair/local too."""
    t = bounce(run_lmp, "full")
    contact = in_contact(t)
    assert t["f1"].max() > 50.0, t["f1"].max()      # N/m, attraction on element 1
    assert t["f2"].min() < -50.0, t["f2"].min()
    assert t["fpl"][contact].min() < -50.0
    # the two modes differ: the full contact dissipates more (its damping does more work)
    lim = bounce(run_lmp, "limited")
    assert t["diss"][-1] > lim["diss"][-1] * 1.01


def energy_errors(t):
    """(max over the run, at the end) of |E(t) - E(0)| / E(0), E = kinetic + potential +
    dissipated (compute dm2/energy, element 5). At step 0 the elements are apart and at rest
    relative to nothing else: E(0) is their kinetic energy."""
    e0 = t["etot"][0]
    assert t["pe"][0] == 0.0 and t["diss"][0] == 0.0
    return np.max(np.abs(t["etot"] - e0)) / e0, abs(t["etot"][-1] - e0) / e0


@pytest.mark.parametrize("mode", ["limited", "full"])
def test_energy_balance_closes(run_lmp, mode):
    """(c) kinetic + potential + dissipated stays constant to the accuracy of velocity Verlet.

    The contact frequency is omega = sqrt(2 U''(r0) / M) = 5.55e9 /s, so the Verlet energy
    error in the contact is of order (omega dt)^2 / 4 = 7.7e-4 of the energy. Measured (both
    modes give the same largest error: it is reached in the compression, before the limit
    acts): 1.12e-3 of the initial kinetic energy at dt = 1e-11 s, 2.8e-4 at dt/2 (4.0x: second
    order); once the contact has opened, E is back to E(0) within 4e-6 (limited) and 9e-6
    (full) at dt, 6e-6 and 2e-6 at dt/2. Tolerances: 2e-3 for the largest error, a ratio of 3
    to 5 when dt halves, 1e-4 at the end. A damping tally that uses another force than the
    applied one (the mutant: limit applied, the unlimited force kept in the history) is off
    by 4e-2 (measured)."""
    t = bounce(run_lmp, mode)
    assert t["diss"][-1] > 0.5 * t["etot"][0], "the damping must take a good part of the energy"
    err, end = energy_errors(t)
    t2 = bounce(run_lmp, mode, dt=DT / 2, nsteps=2 * NSTEPS)
    err2, end2 = energy_errors(t2)
    assert err < 2.0e-3, (err, err2)
    assert 3.0 < err / err2 < 5.0, (err, err2)
    assert end < 1.0e-4 and end2 < 1.0e-4, (end, end2)


def test_keyword_is_checked(run_lmp):
    run = run_lmp("units si\npair_style dm2 1.1e-6 contact/damping maybe\n")
    assert run.returncode != 0
    assert "contact/damping must be limited or full" in run.text


@pytest.mark.parametrize("mode", ["limited", "full"])
def test_restart_keeps_the_setting(run_lmp, tmp_path, mode):
    """The setting is stored in the restart file: run 30 (into the contact), write_restart,
    run the rest of the bounce; and read_restart in a new process (no pair_style given) and
    the same rest: the same trajectory (1e-12 r0: the restart continues exactly), so the
    restarted run damps the opening contact as `mode` does. (Both have a run boundary at
    step 30: the setup of a run evaluates the damping from the full-step velocity.)"""
    rst = tmp_path / "bounce.restart"
    rest = f"run {NSTEPS - 30}"
    deck = bounce_deck(mode).replace(f"run {NSTEPS}\n", f"run 30\nwrite_restart {rst}\n{rest}\n")
    straight = thermo(run_lmp(deck).check().log, which=1)
    tail = bounce_deck(mode).split("compute dm2 all pair dm2\n")[1]
    deck2 = (f"read_restart {rst}\nneighbor 2.0e-7 bin\nneigh_modify delay 0 every 1 check yes\n"
             "group one id 1\ngroup two id 2\n"
             "fix nve all nve/sphere disc\nfix 2d all enforce2d\ncompute dm2 all pair dm2\n"
             + tail.replace(f"run {NSTEPS}", rest))
    t = thermo(run_lmp(deck2).check().log)
    assert t["step"][0] == straight["step"][0] == 30 and t["step"][-1] == NSTEPS
    np.testing.assert_allclose(t["r"], straight["r"], rtol=0, atol=1e-12 * D)
    assert np.max(np.abs(t["f1"] - straight["f1"])) <= 1e-9 * np.max(np.abs(straight["f1"]))
    if mode == "full":
        assert t["f1"].max() > 50.0
    else:
        assert np.all(t["f1"] <= 0.0)

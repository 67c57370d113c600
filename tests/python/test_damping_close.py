"""pair_coeff dm2 ... cn/close in LAMMPS: central damping only while a pair closes.

The bounce of test_contact_damping.py (two unlinked copper elements thrown at each other at
100 m/s, pressed to 0.991 r0, apart again) with `cn 0 cn/close CN`: the contact is damped while
it closes and not at all while it opens. So the dissipated energy (compute dm2/energy) grows
only up to the deepest compression and stays constant after it, kinetic + potential +
dissipated stays constant, and the pair never pulls. The keyword goes through the inline case
and the general law alike (fastpath yes / no), and through a restart file.
"""

import numpy as np
import pytest

from dm2decks import ALPHA, CN, D, RMAX, RMIN
from test_contact_damping import DT, NSTEPS, bounce_deck, energy_errors, thermo


def close_deck(fastpath="yes", nsteps=NSTEPS, cn=0.0, cn_close=CN):
    deck = bounce_deck("limited", fastpath=fastpath, nsteps=nsteps)
    old = f" {CN}\n"
    assert deck.count(old) == 1
    return deck.replace(old, f" {cn} cn/close {cn_close}\n")


def bounce_close(run_lmp, **kw):
    t = thermo(run_lmp(close_deck(**kw)).check().log)
    assert t["r"].min() < 0.995 * D and t["r"][0] > D and t["r"][-1] > D
    assert np.all(t["linked"] == 0)
    return t


@pytest.mark.parametrize("fastpath", ["yes", "no"])
def test_dissipates_only_while_closing(run_lmp, fastpath):
    """Dissipation grows while r falls and is constant (to 1e-12 of it) once r rises: the
    step of the deepest compression splits the run. The pair pushes or does nothing on every
    step (f1 <= 0: never an attraction). Kinetic + potential + dissipated stays constant to
    the accuracy of velocity Verlet: measured 1.12e-3 of the initial kinetic energy in the
    contact (as with cn) and 1.28e-4 once it has opened (the undamped rebound keeps the
    Verlet error of the contact, which damping on the way out takes away with cn:
    4.3e-6), 3.0e-5 at dt/2, 6.2e-6 at dt/4: second order (ratios 4.2, 4.9), so the
    dissipation tally is exact across the switch of the law at v_n = 0. Tolerances: 2e-3 in
    the contact, 3e-4 at the end, a ratio of 3 to 6 when dt halves."""
    t = bounce_close(run_lmp, fastpath=fastpath)
    k = int(np.argmin(t["r"]))
    diss = t["diss"]
    assert diss[k] > 0.05 * t["etot"][0], "closing must be damped"
    # after the turn (one step of margin: the step of the turn tallies half kicks of both)
    assert np.ptp(diss[k + 1:]) <= 1e-12 * diss[-1], np.ptp(diss[k + 1:])
    assert np.all(np.diff(diss[: k + 1]) >= -1e-12 * diss[-1])
    assert np.all(t["f1"] <= 0.0)
    err, end = energy_errors(t)
    deck2 = close_deck(fastpath=fastpath, nsteps=2 * NSTEPS).replace(f"timestep {DT}",
                                                                      f"timestep {DT / 2}")
    _, end2 = energy_errors(thermo(run_lmp(deck2).check().log))
    assert err < 2.0e-3 and end < 3.0e-4, (err, end)
    assert 3.0 < end / end2 < 6.0, (end, end2)


def test_fastpath_agrees_and_cn_damps_more(run_lmp):
    """The inline case and the general law give the same bounce (1e-12 r0); damping the
    opening too (cn = CN instead of cn/close = CN) dissipates more: the opening half, limited
    by contact/damping limited (measured 1.20 times as much; asserted > 1.1)."""
    fast, general = bounce_close(run_lmp, fastpath="yes"), bounce_close(run_lmp, fastpath="no")
    np.testing.assert_allclose(fast["r"], general["r"], rtol=0, atol=1e-12 * D)
    both = thermo(run_lmp(bounce_deck("limited")).check().log)
    assert both["diss"][-1] > 1.1 * fast["diss"][-1], (both["diss"][-1], fast["diss"][-1])


def test_restart_keeps_cn_close(run_lmp, tmp_path):
    """write_restart in the contact (step 30) and read_restart in a new process: the rest of
    the bounce is that of the straight run (1e-12 r0), so cn/close (the 15th coefficient,
    with the count now in the file) came back."""
    rst = tmp_path / "close.restart"
    rest = f"run {NSTEPS - 30}"
    deck = close_deck().replace(f"run {NSTEPS}\n", f"run 30\nwrite_restart {rst}\n{rest}\n")
    straight = thermo(run_lmp(deck).check().log, which=1)
    tail = close_deck().split("compute dm2 all pair dm2\n")[1]
    deck2 = (f"read_restart {rst}\nneighbor 2.0e-7 bin\nneigh_modify delay 0 every 1 check yes\n"
             "group one id 1\ngroup two id 2\n"
             "fix nve all nve/sphere disc\nfix 2d all enforce2d\ncompute dm2 all pair dm2\n"
             + tail.replace(f"run {NSTEPS}", rest))
    t = thermo(run_lmp(deck2).check().log)
    np.testing.assert_allclose(t["r"], straight["r"], rtol=0, atol=1e-12 * D)
    # the same restart with cn/close taken away (a pair_coeff without it): another bounce
    lost = deck2.replace("group one id 1\n",
                         f"pair_coeff 1 1 {ALPHA} 1 2 {D} {RMIN} {RMAX} 0\ngroup one id 1\n", 1)
    t_lost = thermo(run_lmp(lost).check().log)
    assert np.max(np.abs(t_lost["r"] - straight["r"])) > 1e-6 * D


def test_negative_cn_close_is_refused(run_lmp):
    run = run_lmp(close_deck(cn_close=-1.0))
    assert run.returncode != 0
    assert "cn/close must be >= 0" in run.text

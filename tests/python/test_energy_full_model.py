"""The energy balance of the full model in LAMMPS: translational + rotational kinetic +
potential + thermal energy (compute dm2/energy with fix dm2/heat) stays constant to second
order in dt with shear springs (kt), tangential damping (ct), shear yield and Coulomb friction
(mu) acting on spinning elements. Measured at two time steps: the error must fall ~4x.
"""

import numpy as np
import pytest

from dm2decks import CN, hex_lattice, temperature_for_vrms

DT = 1.0e-11
SEED = 4928459
CV, LAMBDA = 385.0, 401.0
# 2D full model: shear spring with yield (no shear break, an O(dt) event), tangential damping,
# friction of the unlinked contacts
FULL = "ct 5.0 kt 5.0e10 gammay 0.002 mu 0.3"


def energy_rows(make_lammps, dt, link, t_end, nsample, vrms=17.0, spin=2.0e7):
    """Rows (trans, rot, pot, thermal, sum) of compute dm2/energy at nsample + 1 times."""
    lmp = make_lammps()
    deck = hex_lattice(10, 6, cn=CN / 10, extra_coeff=FULL, link=link)
    deck = deck.replace("atom_modify map array\n", "atom_modify map array\n"
                        "fix T all property/atom temperature ghost yes\n")
    lmp.commands_string(deck)
    lmp.command("set group all temperature 300")
    lmp.command(f"velocity all create {temperature_for_vrms(vrms)} {SEED} dist gaussian")
    lmp.command(f"variable w atom normal(0,{spin},{SEED + 1})")
    lmp.command("set group all omega 0 0 v_w")
    lmp.command(f"fix heat all dm2/heat {CV} {LAMBDA} tref 300")
    lmp.command("compute en all dm2/energy")
    lmp.command(f"timestep {dt}")
    for k in range(5):
        lmp.command(f"variable e{k} equal c_en[{k + 1}]")
    lmp.command("variable nb equal c_dm2[2]")
    nsteps = int(round(t_end / dt))
    every = nsteps // nsample
    lmp.command(f"fix ev all vector {every} v_e0 v_e1 v_e2 v_e3 v_e4 v_nb")
    lmp.command(f"run {nsteps}")
    rows = np.array([[lmp.extract_fix("ev", 0, 2, i, j) for j in range(6)]
                     for i in range(nsample + 1)])
    lmp.close()
    return rows


def balance_error(rows):
    """max |E(t) - E(0)| / (KE + KE_rot)(0) over the samples after t = 0; E(0) without the
    setup's heat (the first half kick happens in step 1)."""
    e0 = rows[0, 0] + rows[0, 1] + rows[0, 2]
    return np.max(np.abs(rows[1:, 4] - e0)) / (rows[0, 0] + rows[0, 1])


def full_model_errors(make_lammps, link):
    errs, rows = [], []
    for dt in (DT, DT / 2):
        r = energy_rows(make_lammps, dt, link, 1.0e-9, 20)
        rows.append(r)
        errs.append(balance_error(r))
    r = rows[0]
    assert r[-1, 5] == 0, "a link broke: an O(dt) event, not what this test measures"
    assert r[0, 1] > 0.1 * r[0, 0], "the elements must spin"
    assert r[-1, 3] > 0.01 * (r[0, 0] + r[0, 1]), "the pairs must dissipate"
    return errs


def test_full_model_energy_balance_second_order(make_lammps):
    """A linked lattice of spinning elements (v_rms 17 m/s, spins 2e7 rad/s rms: rotational
    energy 0.19 of the translational) with shear springs yielding at gammay, tangential and
    central damping (C_n / 10) and conduction: E = trans + rot + pot + thermal, sampled every
    0.05 ns over 1 ns. Measured: max error 9.6e-4 (dt = 1e-11 s) and 2.4e-4 (dt / 2) of the
    initial kinetic energy, ratio 3.94. Bounds: 1.5e-3 (1.5x measured) and ratio 3 .. 5.5."""
    errs = full_model_errors(make_lammps, True)
    assert errs[0] < 1.5e-3, errs
    assert 3.0 < errs[0] / errs[1] < 5.5, errs


def test_friction_contacts_energy_balance(make_lammps):
    """The same lattice unlinked (contacts only): friction springs capped at mu F_n, contacts
    opening and closing. Measured: 1.85e-3 (dt) and 8.2e-4 (dt / 2), ratio 2.27: bounded by
    3e-3 (1.6x measured); the order is asserted by the next test."""
    errs = full_model_errors(make_lammps, False)
    assert errs[0] < 3e-3, errs


def test_friction_contacts_energy_balance_second_order(make_lammps):
    """The friction contacts' ledger is second order, as the links': the error falls ~4x when dt
    halves. Found by this test: the law booked the slip of a capped spring as kt lim (mag - lim),
    the force at the end of the step (ratio 2.27: first order where the cap mu F_n changes from
    step to step); it books the trapezoid 0.5 kt (|dt_old| + lim) (mag - lim) of the two half
    kicks now (errors 3.6e-4 and 8.8e-5 of KE0, ratio 4.07)."""
    errs = full_model_errors(make_lammps, False)
    assert 3.0 < errs[0] / errs[1] < 5.5, errs

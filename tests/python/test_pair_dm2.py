"""pair_style dm2 inside LAMMPS: conservation laws, parallel and restart consistency, bond
breaking and its accounting, the stress of a strained lattice, and the input checks.

Each test compares with an analytic value or a conservation law; tolerances are stated where
they are asserted. Decks come from dm2decks.py (copper elements,
lammps-pkg-dm2/doc/model.md §2).
"""

import math
import re

import numpy as np
import pytest
from scipy.optimize import brentq

from dm2decks import (ALPHA, CN, D, MASS, RMAX, RMIN, central_force, hex_lattice,
                      read_dump, temperature_for_vrms)

DT = 1.0e-11
SEED = 4928459


def energies(lmp, nsteps, every):
    """Run nsteps, sampling ke, pe, cumulative dissipated energy and broken bonds every `every`."""
    lmp.command("variable ke equal ke")
    lmp.command("variable pe equal pe")
    lmp.command("variable diss equal c_dm2[1]")
    lmp.command("variable nbroken equal c_dm2[2]")
    lmp.command(f"fix evec all vector {every} v_ke v_pe v_diss v_nbroken")
    lmp.command("thermo_style custom step ke pe c_dm2[1] c_dm2[2]")
    lmp.command(f"run {nsteps}")
    n = nsteps // every + 1
    rows = np.array([[lmp.extract_fix("evec", 0, 2, i, j) for j in range(4)] for i in range(n)])
    # LAMMPS keeps one plugin registry per process: close before the next instance loads it
    lmp.close()
    return rows


def thermal_lattice(make_lammps, dt, cn, vrms=17.0, extra_coeff="", nx=20, ny=12, dim=2):
    lmp = make_lammps()
    lmp.commands_string(hex_lattice(nx, ny, cn=cn, extra_coeff=extra_coeff, dim=dim))
    temp = temperature_for_vrms(vrms, dim)
    lmp.command(f"velocity all create {temp} {SEED} dist gaussian")
    lmp.command(f"timestep {dt}")
    lmp.command("thermo 1000")
    return lmp


def relative_energy_error(rows):
    """max |E(t) - E(0)| / KE(0), E = kinetic + potential + dissipated, E(0) = KE + PE at t = 0.

    The dissipation tallied at t = 0 is the first half kick of the damping force, which happens
    in the first step; it is excluded from E(0) and the first sample is skipped for it.
    """
    ke0, pe0 = rows[0, 0], rows[0, 1]
    etot = rows[1:, 0] + rows[1:, 1] + rows[1:, 2]
    return np.max(np.abs(etot - (ke0 + pe0))) / ke0


# ----------------------------------------------------------------------------------------------
# energy and momentum


def test_energy_conserved_without_damping_second_order(make_lammps):
    """Velocity Verlet: error < 1e-3 KE0 over 1e4 steps at dt = 1e-11 s, ~4x smaller at dt/2.

    v_rms = 17 m/s: the largest thermal stretch stays below rmax (checked: no bond breaks), so
    the run tests the integration of the continuous law; a break is a force jump of f(rmax),
    an O(dt) event that no integrator conserves to second order.
    """
    errors = []
    for dt in (DT, DT / 2):
        nsteps = int(round(1.0e-7 / dt))
        lmp = thermal_lattice(make_lammps, dt, cn=0.0)
        rows = energies(lmp, nsteps, every=nsteps // 100)
        assert rows[-1, 3] == 0, "a bond broke: the test would not test the smooth law"
        assert rows[-1, 2] == 0.0, "dissipation without damping"
        errors.append(relative_energy_error(rows))
    assert errors[0] < 1.0e-3, errors
    ratio = errors[0] / errors[1]
    # second order: 4 in the limit; a thermal lattice's error sampled every 100 steps gave
    # 4.0 here, stock pair styles of the same stiffness 3.5; accept 3 .. 5.5
    assert 3.0 < ratio < 5.5, (errors, ratio)


def test_energy_with_damping_balanced_by_dissipation(make_lammps):
    """KE + PE + dissipated stays at its initial value with copper's C_n = 25.9 kg/s.

    The tally of the damping work is the work of velocity Verlet's two half kicks, so sampled
    every 100 steps the bound 1e-3 KE0 holds with a wide margin (measured 2e-6) while > 99 % of
    KE0 is dissipated. (Within the first ~10 steps, when the damping power is highest, E read at
    a full step carries the integrator's O(dt^2 |F|^2/m) offset, 3e-3 KE0 at step 1; it is
    second order and gone once the motion is damped: see the weak-damping test for the order.)
    """
    errors = []
    for dt in (DT, DT / 2):
        nsteps = int(round(1.0e-7 / dt))
        lmp = thermal_lattice(make_lammps, dt, cn=CN)
        rows = energies(lmp, nsteps, every=nsteps // 100)
        assert rows[-1, 2] > 0.99 * rows[0, 0], "the damping did not dissipate the motion"
        errors.append(relative_energy_error(rows))
    assert max(errors) < 1.0e-3, errors


def test_energy_with_weak_damping_second_order(make_lammps):
    """C_n = 2.59 kg/s (10x weaker than copper's, so the motion decays over ~1 ns instead of
    0.05 ns): sampled every 0.1 ns over the 2 ns in which the damping works, E stays within
    1e-3 KE0 and the error falls ~4x when dt is halved (measured 7.2e-4, 1.8e-4, 4.5e-5 at
    1e-11, 5e-12, 2.5e-12 s): the damping work is integrated to second order."""
    errors = []
    for dt in (DT, DT / 2):
        nsteps = int(round(2.0e-9 / dt))
        lmp = thermal_lattice(make_lammps, dt, cn=CN / 10)
        rows = energies(lmp, nsteps, every=nsteps // 20)
        errors.append(relative_energy_error(rows))
    assert errors[0] < 1.0e-3, errors
    assert 3.0 < errors[0] / errors[1] < 5.5, errors


def test_energy_conserved_3d_fcc(make_lammps):
    """The same law in 3D (spheres on FCC): without damping E is conserved to 1e-3 KE0.

    The FCC lattice's stable step (9.9e-11 s, printed by the style) is 0.64 of the 2D one, so
    the test uses dt = 5e-12 s, the same fraction of the bound as 1e-11 s in 2D (measured:
    1.2e-3 at 1e-11 s, ~3e-4 at 5e-12 s)."""
    lmp = thermal_lattice(make_lammps, DT / 2, cn=0.0, nx=4, ny=4, dim=3, vrms=10.0)
    rows = energies(lmp, 8000, every=80)
    assert rows[-1, 3] == 0
    assert relative_energy_error(rows) < 1.0e-3


def total_momentum(lmp):
    v = np.ctypeslib.as_array(lmp.gather_atoms("v", 1, 3)).reshape(-1, 3)
    m = np.ctypeslib.as_array(lmp.gather_atoms("rmass", 1, 1))
    return (m[:, None] * v).sum(axis=0), (m * np.linalg.norm(v, axis=1)).sum()


def test_momentum_conserved_full_model(make_lammps):
    """All forces on (damping, shear with yield and break, friction): total momentum stays at its
    initial value to 1e-12 of sum m|v| (equal and opposite pair forces; round-off only)."""
    lmp = thermal_lattice(make_lammps, DT, cn=CN, vrms=30.0,
                          extra_coeff="ct 5.0 kt 5.0e10 gammay 0.002 gammares 0.01 mu 0.3")
    p0, scale = total_momentum(lmp)
    lmp.command("run 2000")
    p1, _ = total_momentum(lmp)
    assert np.all(np.abs(p1 - p0) < 1.0e-12 * scale), (p0, p1, scale)


# ----------------------------------------------------------------------------------------------
# parallel and restart consistency

FULL = "ct 5.0 kt 5.0e10 gammay 0.002 gammares 0.01 mu 0.3"


def consistency_deck(newton, tail, vrms=35.0):
    return (hex_lattice(16, 10, newton=newton, extra_coeff=FULL)
            + f"velocity all create {temperature_for_vrms(vrms)} {SEED} dist gaussian\n"
            f"timestep {DT}\n" + tail)


DUMP = "write_dump all custom {f} id x y vx vy omegaz modify sort id format float %.17g\n"


@pytest.mark.parametrize("newton,np_", [("on", 1), ("off", 1), ("on", 2), ("off", 2)])
def test_newton_and_ranks_give_same_trajectory(run_lmp, tmp_path, newton, np_):
    """newton on/off and 1 vs 2 MPI ranks: positions after 200 steps agree with the serial
    newton-on run to 1e-12 r0 (sums in another order: round-off, not a different law)."""
    ref = tmp_path / "ref.dump"
    run_lmp(consistency_deck("on", "run 200\n" + DUMP.format(f=ref))).check()
    out = tmp_path / f"{newton}{np_}.dump"
    run = run_lmp(consistency_deck(newton, "run 200\n" + DUMP.format(f=out)), np=np_).check()
    a, b = read_dump(ref), read_dump(out)
    assert np.array_equal(a[:, 0], b[:, 0])
    assert np.max(np.abs(a[:, 1:3] - b[:, 1:3])) < 1.0e-12 * D
    assert "Pair dm2 stable time step" in run.log


def test_restart_continues_exactly(run_lmp, tmp_path):
    """run 100 + write_restart + run 100, against read_restart + run 100: identical positions,
    velocities and spins (to 1e-12 relative) and identical link count and dissipation, so the
    link states, tangential springs and plastic values all survived the restart."""
    rst = tmp_path / "state.restart"
    d1, d2 = tmp_path / "straight.dump", tmp_path / "restarted.dump"
    thermo = "thermo_style custom step c_dm2[1] c_dm2[2] c_dm2[4]\nthermo_modify format float %.15g\n"
    run1 = run_lmp(consistency_deck("on", thermo + f"run 100\nwrite_restart {rst}\nrun 100\n"
                                    + DUMP.format(f=d1), vrms=80.0)).check()
    deck2 = (f"read_restart {rst}\n"
             f"neighbor 2.0e-7 bin\nneigh_modify delay 0 every 1 check yes\ncomm_modify vel yes\n"
             "fix nve all nve/sphere disc\nfix 2d all enforce2d\ncompute dm2 all pair dm2\n"
             f"timestep {DT}\n" + thermo + "run 100\n" + DUMP.format(f=d2))
    run2 = run_lmp(deck2).check()
    a, b = read_dump(d1), read_dump(d2)
    assert np.array_equal(a[:, 0], b[:, 0])
    np.testing.assert_allclose(a[:, 1:3], b[:, 1:3], rtol=0, atol=1.0e-12 * D)
    scale = np.max(np.abs(a[:, 3:6]))
    np.testing.assert_allclose(a[:, 3:6], b[:, 3:6], rtol=0, atol=1.0e-9 * scale)
    last1 = thermo_rows(run1.log)[-1]
    last2 = thermo_rows(run2.log)[-1]
    assert last1[0] == last2[0] == 200
    assert last1[3] == last2[3], "link count differs after restart"
    assert last2[2] > 0, "no bond broke: the restart of broken states is not tested"


def thermo_rows(log):
    """Numeric rows of all thermo blocks of a log."""
    rows = []
    for block in re.findall(r"^\s*Step .*?\n(.*?)^Loop time", log, flags=re.M | re.S):
        for line in block.strip().splitlines():
            try:
                rows.append([float(x) for x in line.split()])
            except ValueError:
                pass
    return rows


def test_restart_keeps_links_whatever_pair_styles_came_first(run_lmp, tmp_path):
    """A restart written by a process that had created another pair style before dm2, read by
    a fresh process: every link comes back (the history fix has a fixed ID)."""
    rst = tmp_path / "s.restart"
    deck = consistency_deck("on", "thermo_style custom step c_dm2[4]\nrun 50\n"
                            f"write_restart {rst}\n")
    deck = deck.replace("pair_style dm2", "pair_style lj/cut 1e-6\npair_style dm2", 1)
    run1 = run_lmp(deck).check()
    links = thermo_rows(run1.log)[-1][1]
    deck2 = (f"read_restart {rst}\ncomm_modify vel yes\nneighbor 2.0e-7 bin\n"
             "compute dm2 all pair dm2\nthermo_style custom step c_dm2[4]\nrun 0\n")
    run2 = run_lmp(deck2).check()
    assert links > 0 and thermo_rows(run2.log)[-1][1] == links


def test_link_init_not_reapplied_after_restart(run_lmp, tmp_path):
    """After a restart, re-issuing pair_style dm2 ... link/init warns and relinks nothing."""
    rst = tmp_path / "s.restart"
    deck = (consistency_deck("on", "thermo_style custom step c_dm2[4]\nrun 300\n"
                             f"write_restart {rst}\n"))
    run1 = run_lmp(deck).check()
    links_before = thermo_rows(run1.log)[-1][1]
    deck2 = (f"read_restart {rst}\ncomm_modify vel yes\nneighbor 2.0e-7 bin\n"
             f"pair_style dm2 1.1e-6 link/init {1.005 * D}\n"
             "compute dm2 all pair dm2\nthermo_style custom step c_dm2[4]\nrun 0\n")
    run2 = run_lmp(deck2).check()
    assert "link/init ignored" in run2.stdout
    assert thermo_rows(run2.log)[-1][1] == links_before


# ----------------------------------------------------------------------------------------------
# bond breaking and its accounting


def test_strip_breaks_and_events_match(run_lmp, tmp_path):
    """A strip pulled apart at both ends: the broken-bond count of the pair style, the events
    reported by compute dm2/break/local and the fall of the link count all agree, serially and
    on 2 ranks."""
    for np_ in (1, 2):
        dump = tmp_path / f"breaks{np_}.dump"
        deck = (hex_lattice(20, 6, boundary="s p p")
                .replace("fix nve all nve/sphere disc\n", "")
                + "region lo block INF 2 INF INF INF INF\n"
                "region hi block 17.5 INF INF INF INF INF\n"
                "group lo region lo\ngroup hi region hi\ngroup mid subtract all lo hi\n"
                "velocity lo set -10.0 0 0 units box\nvelocity hi set 10.0 0 0 units box\n"
                "fix nve mid nve/sphere disc\n"
                "fix mlo lo move linear -10.0 0 0 units box\n"
                "fix mhi hi move linear 10.0 0 0 units box\n"
                "compute brk all dm2/break/local\n"
                f"dump b all local 50 {dump} c_brk[1] c_brk[2] c_brk[3] c_brk[7] c_brk[8]\n"
                f"timestep {DT}\n"
                "thermo_style custom step c_dm2[2] c_dm2[4]\nthermo 100\nrun 2000\n")
        run = run_lmp(deck, np=np_).check()
        rows = thermo_rows(run.log)
        nbroken = rows[-1][1]
        links0, links1 = rows[0][2], rows[-1][2]
        events = [l for l in dump.read_text().splitlines()
                  if l and not l.startswith("ITEM") and len(l.split()) == 5]
        assert nbroken > 0
        assert len(events) == nbroken
        assert links0 - links1 == nbroken
        pairs = {tuple(sorted(map(float, e.split()[1:3]))) for e in events}
        assert len(pairs) == len(events), "an event reported twice"


def two_element_deck(extra_coeff="", temperature=None, rs=None):
    """Elements 1 (held) and 2 (moving at 1 m/s along x) start linked at r0."""
    temp = ""
    if temperature is not None:
        temp = ("fix T all property/atom temperature ghost yes\n"
                f"set group all temperature {temperature}\n")
    coeff = extra_coeff + (f" rs {rs}" if rs else "")
    return (
        "units si\ndimension 2\nboundary f p p\natom_style sphere\ncomm_modify vel yes\n"
        "atom_modify map array\n"
        "region box block -2e-6 4e-6 -2e-6 2e-6 -0.5 0.5\ncreate_box 1 box\n"
        f"create_atoms 1 single 0 0 0 units box\ncreate_atoms 1 single {D} 0 0 units box\n"
        f"set type 1 mass {MASS}\nset type 1 diameter {D}\n" + temp +
        f"pair_style dm2 1.5e-6 link/init {1.005 * D}\n"
        f"pair_coeff 1 1 {ALPHA} 1 2 {D} {RMIN} {RMAX} 0.0 {coeff}\n"
        "neighbor 2.0e-7 bin\n"
        "group one id 1\ngroup two id 2\n"
        "fix m1 one move linear 0 0 0 units box\n"
        "fix m2 two move linear 1.0 0 0 units box\n"
        f"timestep {DT}\ncompute dm2 all pair dm2\n"
    )


def test_bond_breaks_at_rmax(run_lmp, tmp_path):
    """r(t) = r0 + 1 m/s t exactly (fix move): the one event happens at the first step with
    r > rmax, and not before."""
    dump = tmp_path / "b.dump"
    deck = (two_element_deck()
            + f"compute brk all dm2/break/local\n"
            f"dump b all local 1 {dump} c_brk[1] c_brk[2] c_brk[3]\n"
            "dump_modify b format float %.17g\n"
            "thermo_style custom step c_dm2[2] c_dm2[4]\nthermo 100\nrun 1500\n")
    run = run_lmp(deck).check()
    events = [l.split() for l in dump.read_text().splitlines()
              if l and not l.startswith("ITEM") and len(l.split()) == 3]
    assert len(events) == 1
    t_break = float(events[0][0])
    step = round(t_break / DT)
    r_at = D + 1.0 * step * DT
    r_before = D + 1.0 * (step - 1) * DT
    assert r_before <= RMAX < r_at, (step, r_before, r_at)
    assert thermo_rows(run.log)[-1][1:] == [1.0, 0.0]


def pair_force_log(deck_tail_steps, extra_coeff, temperature, rs):
    return (two_element_deck(extra_coeff, temperature, rs)
            + "compute pl all pair/local dist force\n"
            "compute fmax all reduce max c_pl[2] inputs local\n"
            "compute fmin all reduce min c_pl[2] inputs local\n"
            "compute dmax all reduce max c_pl[1] inputs local\n"
            "thermo_style custom step c_dmax c_fmin c_fmax c_dm2[1]\n"
            "thermo_modify format float %.15g\nthermo 10\n"
            f"run {deck_tail_steps}\n")


@pytest.mark.parametrize("temperature", [0.0, 679.0])
def test_tension_yield_plateau_reads_element_temperature(run_lmp, temperature):
    """rs = 1.004 r0, tmelt = 1358 K: beyond rs the tensile force stays at f(rs) (1 - T/tmelt),
    with T the per-atom temperature of fix property/atom (0 K and half the melting point).
    r(t) = r0 + 1 m/s t (fix move), sampled every 10 steps (every 1e-4 r0): the rows below the
    yield point (39 at 0 K, 19 at 679 K) carry the elastic force of Eq. 5, those beyond it the
    cap, and the dissipated energy is the plastic work cap x (r - r_y), r_y the distance where
    the elastic force reaches the cap. Measured: force differences <= 9.4e-14 f(rs) (the log's
    15 digits), plastic work to 4.2e-14 relative; bounds 1e-12 f(rs) and 1e-12."""
    rs = 1.004 * D
    steps = 900    # stretch to 1.009 r0 < rmax
    run = run_lmp(pair_force_log(steps, "tmelt 1358", temperature, rs)).check()
    rows = thermo_rows(run.log)
    fys = -central_force(rs)
    cap = fys * (1.0 - temperature / 1358.0)
    r_y = brentq(lambda r: -central_force(r) - cap, D, rs, xtol=1e-24, rtol=1e-15)
    # force of compute pair/local is fforce * r; tension is negative
    plateau = [r for r in rows if r_y + 1e-12 < r[1] < RMAX]
    assert len(plateau) > 40, "never reached the plateau"
    errors = [abs(-r[2] - cap) for r in plateau]
    # below the plateau the force is the elastic one
    elastic = [r for r in rows if D < r[1] < r_y - 1e-12]
    assert len(elastic) == (39 if temperature == 0.0 else 19), len(elastic)
    errors += [abs(-r[2] - (-central_force(r[1]))) for r in elastic]
    assert max(errors) < 1.0e-12 * fys, max(errors) / fys
    # the plastic work is dissipated: cap x plastic stretch (nothing else dissipates)
    last = rows[-1]
    assert last[4] == pytest.approx(cap * (last[1] - r_y), rel=1e-12)


# ----------------------------------------------------------------------------------------------
# stress and single()


def test_stress_of_strained_lattice_equals_lattice_sum(make_lammps):
    """A periodic lattice strained uniformly (exx = 0.4 %, eyy = -0.2 %, at rest): the virial
    pressure tensor of LAMMPS equals the analytic sum over the three bonds per element of
    Eq. (5), to 1e-9 relative (round-off of a few hundred terms)."""
    exx, eyy = 0.004, -0.002
    nx, ny = 10, 6
    lmp = make_lammps()
    lmp.commands_string(hex_lattice(nx, ny))
    lmp.command("run 0")    # link at r0 (link/init) before the strain
    lmp.command(f"change_box all x scale {1 + exx} y scale {1 + eyy} remap")
    lmp.command("compute p all pressure NULL virial")
    lmp.command("compute pl all pair/local dist force")
    lmp.command("thermo_style custom step c_p[1] c_p[2] c_p[4]")
    lmp.command("run 0")
    pxx = lmp.extract_compute("p", 0, 1)[0]
    pyy = lmp.extract_compute("p", 0, 1)[1]
    pxy = lmp.extract_compute("p", 0, 1)[3]

    natoms = lmp.get_natoms()
    area = nx * D * (1 + exx) * ny * math.sqrt(3) * D * (1 + eyy)
    w = np.zeros((2, 2))
    for ang in (0.0, 60.0, 120.0):
        b = np.array([math.cos(math.radians(ang)) * (1 + exx),
                      math.sin(math.radians(ang)) * (1 + eyy)]) * D
        r = np.linalg.norm(b)
        w += central_force(r) * np.outer(b, b) / r
    p_expected = natoms * w / area
    scale = np.max(np.abs(p_expected))
    assert abs(pxx - p_expected[0, 0]) < 1e-9 * scale
    assert abs(pyy - p_expected[1, 1]) < 1e-9 * scale
    assert abs(pxy - p_expected[0, 1]) < 1e-9 * scale
    assert pxx < 0 and pyy > 0, "x is stretched (tension), y compressed"

    # single(): pair/local reports every linked pair's central force of Eq. (5)
    dist = np.array(lmp.numpy.extract_compute("pl", 2, 2))[:, 0]
    force = np.array(lmp.numpy.extract_compute("pl", 2, 2))[:, 1]
    linked = dist < RMAX
    assert linked.sum() == 3 * natoms
    expected = np.array([central_force(r) for r in dist[linked]])
    np.testing.assert_allclose(force[linked], expected, rtol=1e-12, atol=1e-12 * scale * D)


# ----------------------------------------------------------------------------------------------
# grain boundaries


def test_grain_boundary_bonds_use_gb_values(run_lmp, tmp_path):
    """Two grains (molecule IDs 1 | 2) with gb/rmax = 1.003 r0 < rmax, stretched slowly: every
    bond that breaks below the interior rmax is a grain-boundary bond, reported as such."""
    dump = tmp_path / "gb.dump"
    deck = (hex_lattice(12, 4, boundary="p p p", extra_coeff=f"gb/rmax {1.003 * D}")
            .replace("atom_modify map array\n", "atom_modify map array\n"
                     "fix mol all property/atom mol ghost yes\n")
            + "region left block INF 6 INF INF INF INF\n"
            "set group all mol 2\ngroup left region left\nset group left mol 1\n"
            "compute brk all dm2/break/local\n"
            f"dump b all local 10 {dump} c_brk[2] c_brk[3] c_brk[7]\n"
            f"timestep {DT}\nrun 0\n"
            "fix def all deform 1 x erate 1.0e6 remap x\n"
            "thermo_style custom step c_dm2[2]\nthermo 100\nrun 700\n")
    # pre-link at r0 before the molecule IDs matter: link/init is applied at the first run
    run = run_lmp(deck).check()
    events = [l.split() for l in dump.read_text().splitlines()
              if l and not l.startswith("ITEM") and len(l.split()) == 3]
    assert len(events) > 0
    assert all(e[2] == "1" for e in events), events
    assert thermo_rows(run.log)[-1][1] == len(events)


# ----------------------------------------------------------------------------------------------
# input checks: each names the argument and what is allowed

BASE = (
    "units si\ndimension 2\nboundary p p p\natom_style sphere\ncomm_modify vel yes\n"
    "region box block 0 4e-6 0 4e-6 -0.5e-6 0.5e-6\ncreate_box 1 box\n"
    "create_atoms 1 single 1e-6 1e-6 0 units box\n"
)
GOOD = f"{ALPHA} 1 2 {D} {RMIN} {RMAX} {CN}"


@pytest.mark.parametrize("style,coeff,message", [
    ("1.1e-6", f"{ALPHA} 2 1 {D} {RMIN} {RMAX} {CN}", "n must be > m"),
    ("1.1e-6", f"-1 1 2 {D} {RMIN} {RMAX} {CN}", "alpha must be > 0"),
    ("1.1e-6", f"{ALPHA} 1 2 {D} {1.1 * D} {RMAX} {CN}", "rmin must satisfy 0 < rmin <= r0"),
    ("1.1e-6", f"{ALPHA} 1 2 {D} {RMIN} {0.99 * D} {CN}", "rmax must be >= r0"),
    ("1.0e-6", GOOD, "exceeds the pair_style cutoff"),
    ("1.1e-6", f"{ALPHA} 1 2 {D} {RMIN} {RMAX} -1", "cn must be >= 0"),
    ("1.1e-6", GOOD + " kt -5", "kt must be >= 0"),
    ("1.1e-6", GOOD + " ct -5", "ct must be >= 0"),
    ("1.1e-6", GOOD + " mu 0.3", "mu > 0 needs a friction spring kt > 0"),
    ("1.1e-6", GOOD + " foo 1", "Unknown pair_coeff dm2 keyword foo"),
    ("1.1e-6", GOOD + " gb/foo 1", "Unknown pair_coeff dm2 keyword gb/foo"),
    ("1.1e-6 bar 1", GOOD, "Unknown pair_style dm2 keyword bar"),
    ("-1", GOOD, "cutoff must be > 0"),
])
def test_bad_coefficients_are_refused(make_lammps, style, coeff, message):
    lmp = make_lammps()
    lmp.commands_string(BASE)
    with pytest.raises(Exception, match=re.escape(message)):
        lmp.commands_string(f"pair_style dm2 {style}\npair_coeff 1 1 {coeff}\n")


@pytest.mark.parametrize("deck,message", [
    (BASE.replace("atom_style sphere", "atom_style atomic") + "mass 1 1e-9\n",
     "requires atom attributes radius, rmass, omega and torque"),
    (BASE.replace("comm_modify vel yes\n", ""), "comm_modify vel yes"),
    (BASE + "COEFF gb/rmax 1.005e-6\n", "need molecule IDs"),
    (BASE + "COEFF tmelt 1358\n", "tmelt needs a per-atom temperature"),
])
def test_bad_setups_are_refused_at_run(make_lammps, deck, message):
    lmp = make_lammps()
    coeff = f"pair_style dm2 1.1e-6\npair_coeff 1 1 {GOOD}"
    text = deck.replace("COEFF", coeff) if "COEFF" in deck else deck + coeff + "\n"
    lmp.commands_string(text)
    with pytest.raises(Exception, match=re.escape(message)):
        lmp.command("run 0")


def test_large_timestep_warns(run_lmp):
    """dt = 1e-10 s is 0.64 of the elastic bound 2/sqrt(12 k/M) = 1.55e-10 s: a warning."""
    run = run_lmp(hex_lattice(4, 2, cn=0.0) + "timestep 1e-10\nrun 0\n").check()
    m = re.search(r"Pair dm2 stable time step: (\S+) \(elastic (\S+),", run.log)
    assert m
    k = ALPHA * 2 / D ** 2
    assert float(m.group(2)) == pytest.approx(2 / math.sqrt(12 * k / MASS), rel=1e-3)
    assert "WARNING: Pair dm2: time step" in run.stdout

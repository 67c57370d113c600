"""fix dm2/heat, compute dm2/stress/atom (Eq. 1), compute dm2/strain/atom (Eqs. 3-4) and
compute dm2/energy: energy balance, the paper's shock-temperature check, conduction against the
diffusion equation, and the stress and strain of known deformations.
"""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from dm2decks import (ALPHA, CN, D, MASS, central_force, hex_lattice, temperature_for_vrms)

DT = 1.0e-11
SEED = 4928459
CV, LAMBDA = 385.0, 401.0      # copper, lammps-pkg-dm2/doc/model.md §5
RHO0 = 8930.0


def with_temperature(deck, t0=300.0):
    return deck.replace("atom_modify map array\n", "atom_modify map array\n"
                        "fix T all property/atom temperature ghost yes\n") + \
        f"set group all temperature {t0}\ncompute pT all property/atom temperature\n"


def gather(lmp, name, count=1):
    a = np.ctypeslib.as_array(lmp.gather_atoms(name, 1, count))
    return a.reshape(-1, count) if count > 1 else a


def gather_compute(lmp, cid, ncol):
    """Per-atom array of a compute, ordered by atom ID."""
    a = np.ctypeslib.as_array(lmp.gather(f"c_{cid}", 1, ncol))
    return a.reshape(-1, ncol)


# ----------------------------------------------------------------------------------------------
# energy balance with the heat fix


def heated_energy_rows(make_lammps, dt, cn, t_end, nsample):
    lmp = make_lammps()
    lmp.commands_string(with_temperature(hex_lattice(20, 12, cn=cn)))
    lmp.command(f"velocity all create {temperature_for_vrms(17.0)} {SEED} dist gaussian")
    lmp.command(f"fix heat all dm2/heat {CV} {LAMBDA} tref 300")
    lmp.command("compute en all dm2/energy")
    lmp.command(f"timestep {dt}")
    for k in range(5):
        lmp.command(f"variable e{k} equal c_en[{k + 1}]")
    nsteps = int(round(t_end / dt))
    every = nsteps // nsample
    lmp.command(f"fix ev all vector {every} v_e0 v_e1 v_e2 v_e3 v_e4")
    lmp.command(f"run {nsteps}")
    rows = np.array([[lmp.extract_fix("ev", 0, 2, i, j) for j in range(5)]
                     for i in range(nsample + 1)])
    lmp.close()
    return rows


def balance_error(rows):
    """max |E(t) - E(0)| / KE(0) over the samples after t = 0, E = kinetic + potential + thermal;
    E(0) without the setup's heat (the first half kick happens in step 1)."""
    e0 = rows[0, 0] + rows[0, 1] + rows[0, 2]
    return np.max(np.abs(rows[1:, 4] - e0)) / rows[0, 0]


def test_energy_balance_with_heat_copper_damping(make_lammps):
    """Copper C_n: kinetic + potential + thermal (sum cv M (T - T0)) stays constant to 1e-3 of
    KE0 over 1e4 steps (sampled every 100; measured 2e-6) while the motion turns into heat."""
    rows = heated_energy_rows(make_lammps, DT, CN, 1.0e-7, 100)
    assert rows[-1, 3] > 0.99 * rows[0, 0], "the motion did not turn into heat"
    assert balance_error(rows) < 1.0e-3


def test_energy_balance_with_heat_second_order(make_lammps):
    """C_n / 10, sampled every 0.1 ns while the damping works: < 1e-3 KE0 and ~4x smaller at
    dt / 2 (the heat fix adds no error of its own to the pair's second-order ledger)."""
    errors = [balance_error(heated_energy_rows(make_lammps, dt, CN / 10, 2.0e-9, 20))
              for dt in (DT, DT / 2)]
    assert errors[0] < 1.0e-3, errors
    assert 3.0 < errors[0] / errors[1] < 5.5, errors


# ----------------------------------------------------------------------------------------------
# the paper's check: shock temperature in a chain


def chain_deck(n, up, cn, nsteps):
    """A straight chain of n elements along y moving at -up onto a held element."""
    return (
        "units si\ndimension 2\nboundary f s p\natom_style sphere\natom_modify map array\n"
        "comm_modify vel yes\nfix T all property/atom temperature ghost yes\n"
        f"region box block -1e-6 1e-6 0 {(n + 0.5) * D} -0.5 0.5 units box\n"
        "create_box 1 box\n"
        f"variable i loop {n}\nlabel loop\n"
        f"create_atoms 1 single 0 $((v_i-1)*{D}) 0 units box\nnext i\njump SELF loop\n"
        f"set type 1 mass {MASS}\nset type 1 diameter {D}\nset group all temperature 300\n"
        f"pair_style dm2 1.1e-6 link/init {1.005 * D}\n"
        f"pair_coeff 1 1 {ALPHA} 1 2 {D} {0.9 * D} {1.01 * D} {cn}\n"
        "neighbor 2e-7 bin\n"
        "group wall id 1\ngroup body subtract all wall\n"
        f"velocity body set 0 -{up} 0 units box\n"
        "fix int body nve/sphere disc\nfix hold wall setforce 0 0 0\nfix 2d all enforce2d\n"
        f"fix heat all dm2/heat {CV} {LAMBDA} tref 300 conduction no\n"
        f"compute pT all property/atom temperature\ntimestep {DT}\nrun {nsteps}\n"
    )


def chain_jump_temperature(up):
    """Steady shock in the chain from the jump conditions: strain e from the momentum jump
    F(r0 (1 - e)) = (M / r0) U_s u_p with U_s = u_p / e, then the heat of the Rayleigh line,
    (1/2) M u_p^2 - E_P(r0 (1 - e)), per element."""
    e = brentq(lambda x: central_force(D * (1 - x)) - MASS / D * (up / x) * up, 1e-6, 0.3)
    epot = ALPHA * (1.0 - 1.0 / (1.0 - e)) ** 2
    return (0.5 * MASS * up * up - epot) / (CV * MASS)


def test_shock_temperature_independent_of_damping(make_lammps):
    """Sec. II of the paper: behind a steady shock (u_p = 250 m/s) the temperature rise does not
    depend on C_n (6.5 and 25.9 kg/s agree within 2 %) and equals the jump-condition heat within
    5 % (measured 0.1 %), far enough from the impact end (elements 600-800 of 1200; the impact
    itself leaves a hotter layer near the wall)."""
    rises = []
    for cn in (CN / 4, CN):
        lmp = make_lammps()
        lmp.commands_string(chain_deck(1200, 250.0, cn, 20000))
        t = np.ctypeslib.as_array(lmp.gather("c_pT", 1, 1)).copy()
        y = gather(lmp, "x", 3)[:, 1]
        lmp.close()
        sel = (y > 600 * D * 0.94) & (y < 800 * D * 0.94)
        rises.append(np.mean(t[sel]) - 300.0)
    expected = chain_jump_temperature(250.0)
    assert abs(rises[0] - rises[1]) < 0.02 * expected, rises
    for r in rises:
        assert abs(r - expected) < 0.05 * expected, (rises, expected)


# ----------------------------------------------------------------------------------------------
# conduction


def conduction_deck(nx, ny, amp):
    return (with_temperature(hex_lattice(nx, ny, cn=0.0), 300.0)
            + f"variable tx atom 300+{amp}*sin(2*PI*x/({nx}*{D}))\n"
            "set group all temperature v_tx\n"
            f"fix heat all dm2/heat {CV} {LAMBDA} tref 300\n"
            "compute hsum all reduce sum c_pT\n"
            f"variable ts atom c_pT*sin(2*PI*x/({nx}*{D}))\n"
            "compute amp all reduce sum v_ts\n"
            f"timestep {DT}\n"
            "thermo_style custom step c_hsum c_amp\nthermo_modify format float %.16g\n")


def test_conduction_follows_diffusion(make_lammps, run_lmp):
    """A sine temperature profile along x in an element lattice at rest decays as
    exp(-D k^2 t) with the diffusivity of Eq. (13) on a dense hexagonal network,
    D = sqrt(3) lambda / (rho0 cv) (each bond conducts lambda A / d with A = d x 1 m; the
    lattice sum of 6 bonds gives k_eff = sqrt(3) lambda); within 2 % (the discrete lattice
    differs from the continuum by (k d)^2 / 12 = 0.2 %). Total heat is conserved to
    round-off, and 2 MPI ranks give the same amplitude."""
    nx, ny, amp = 40, 8, 10.0
    nsteps = 10000
    deck = conduction_deck(nx, ny, amp) + f"run 0\nrun {nsteps}\n"
    results = []
    for np_ in (1, 2):
        run = run_lmp(deck, np=np_).check()
        rows = [[float(x) for x in l.split()] for l in run.log.splitlines()
                if l.strip() and l.split()[0] in ("0", str(nsteps)) and len(l.split()) == 3]
        results.append((rows[0], rows[-1]))
    (s0, a0), (s1, a1) = (results[0][0][1:], results[0][1][1:])
    k = 2 * math.pi / (nx * D)
    diff = math.sqrt(3.0) * LAMBDA / (RHO0 * CV)
    expected = math.exp(-diff * k * k * nsteps * DT)
    assert abs(a1 / a0 - expected) < 0.02 * (1 - expected), (a1 / a0, expected)
    assert abs(s1 - s0) < 1e-12 * s0
    assert results[1][1][2] == pytest.approx(results[0][1][2], rel=1e-9)


def test_unstable_conduction_is_refused(make_lammps):
    lmp = make_lammps()
    lmp.commands_string(with_temperature(hex_lattice(4, 2, cn=0.0)))
    lmp.command(f"fix heat all dm2/heat {CV} {LAMBDA * 1e4} tref 300")
    lmp.command(f"timestep {DT}")
    with pytest.raises(Exception, match="explicit conduction is unstable"):
        lmp.command("run 0")


def test_heat_fix_needs_temperature(make_lammps):
    lmp = make_lammps()
    lmp.commands_string(hex_lattice(4, 2))
    lmp.command(f"fix heat all dm2/heat {CV} {LAMBDA}")
    with pytest.raises(Exception, match="needs a per-atom temperature"):
        lmp.command("run 0")


@pytest.mark.parametrize("style", ["dm2/heat 385 401", "dm2/stress/atom", "dm2/strain/atom",
                                   "dm2/energy", "dm2/atom", "dm2/break/local"])
def test_dm2_styles_refuse_another_pair_style(make_lammps, style):
    """Every DM2 fix and compute names pair dm2 as what it needs when the pair style is another."""
    lmp = make_lammps()
    deck = with_temperature(hex_lattice(4, 2))
    deck = deck.replace(deck[deck.index("pair_style dm2"):deck.index("neighbor")],
                        "pair_style lj/cut 1.1e-6\npair_coeff 1 1 1e-20 0.9e-6\n")
    deck = deck.replace("compute dm2 all pair dm2\n", "")
    lmp.commands_string(deck)
    kind = "fix" if style.startswith("dm2/heat") else "compute"
    lmp.command(f"{kind} x all {style}")
    with pytest.raises(Exception, match="requires pair style dm2"):
        lmp.command("run 0")


@pytest.mark.parametrize("args,message", [
    ("0 401", "cv must be > 0"), ("385 -1", "lambda must be >= 0"),
    ("385 401 foo 1", "Unknown fix dm2/heat keyword foo"),
])
def test_heat_fix_bad_arguments(make_lammps, args, message):
    lmp = make_lammps()
    lmp.commands_string(with_temperature(hex_lattice(4, 2)))
    with pytest.raises(Exception, match=message):
        lmp.command(f"fix heat all dm2/heat {args}")


# ----------------------------------------------------------------------------------------------
# stress of Eq. (1)


def eq1_lattice_stress(exx, eyy, theta=0.0):
    """Eq. (1) for an element of a uniformly strained hexagonal lattice whose bonds lie at
    theta + k 60 deg: sigma_ab = (1/2A) sum_k sign(b_a) f_b, f = -F_P(|b|) b/|b|, A = d."""
    sig = np.zeros((2, 2))
    for k in range(6):
        ang = theta + k * math.pi / 3
        b = np.array([math.cos(ang) * (1 + exx), math.sin(ang) * (1 + eyy)]) * D
        r = np.linalg.norm(b)
        f = -central_force(r) * b / r
        for a in range(2):
            s = 0.0 if abs(b[a]) < 1e-6 * r else math.copysign(1.0, b[a])
            sig[a] += s * f / (2 * D)
    return sig


def strained_lattice(make_lammps, exx, eyy, stress_args=""):
    lmp = make_lammps()
    lmp.commands_string(hex_lattice(10, 6))
    lmp.command("run 0")
    lmp.command(f"change_box all x scale {1 + exx} y scale {1 + eyy} remap")
    lmp.command(f"compute s all dm2/stress/atom {stress_args}")
    lmp.command("compute p all pressure NULL virial")
    lmp.command("thermo_style custom step c_p")
    lmp.command("dump d all custom 1 /dev/null c_s[1]")    # a consumer on this step
    lmp.command("run 0")
    return lmp


def test_stress_of_strained_lattice_equals_eq1_lattice_sum(make_lammps):
    """Every element of a uniformly strained lattice (exx 0.4 %, eyy -0.2 %) has the stress of
    the analytic Eq. (1) sum over its six bonds, to 1e-6 relative; tension positive, and the
    pressure column is -(sxx + syy)/2."""
    exx, eyy = 0.004, -0.002
    lmp = strained_lattice(make_lammps, exx, eyy)
    s = gather_compute(lmp, "s", 5)
    lmp.close()
    expected = eq1_lattice_stress(exx, eyy)
    scale = np.abs(expected).max()
    for col, (a, b) in enumerate([(0, 0), (0, 1), (1, 0), (1, 1)]):
        assert np.max(np.abs(s[:, col] - expected[a, b])) < 1e-6 * scale, (col, s[:3], expected)
    assert expected[0, 0] > 0 and expected[1, 1] < 0
    np.testing.assert_allclose(s[:, 4], -(s[:, 0] + s[:, 3]) / 2, rtol=1e-12)


def test_eq1_mean_against_virial_pressure(make_lammps):
    """A uniform compression (0.3 %) of lattices rotated by theta in [0, 60) deg: the mean of
    Eq. (1)'s pressure over orientations equals LAMMPS' virial pressure within 1 % with
    `area packing` (A = (2 sqrt 3 / pi) d), and is 2 sqrt(3)/pi = 1.103 times it with the
    paper's A = d (the paper's choice overestimates the stress of a dense packing; the
    aligned lattice's syy is exact, its sxx 2/sqrt(3) too high)."""
    eps = -0.003
    lmp = strained_lattice(make_lammps, eps, eps)
    p_vir = lmp.extract_compute("p", 0, 0)
    lmp.close()
    # the same strain at other orientations, by the analytic Eq. (1) sum that the first test
    # checked against the compute
    thetas = np.linspace(0, math.pi / 3, 60, endpoint=False)
    p_eq1 = np.mean([-np.trace(eq1_lattice_stress(eps, eps, t)) / 2 for t in thetas])
    assert p_eq1 / p_vir == pytest.approx(2 * math.sqrt(3) / math.pi, rel=0.01)
    lmp = strained_lattice(make_lammps, eps, eps, "area packing")
    s = gather_compute(lmp, "s", 5)
    lmp.close()
    factor = math.pi / (2 * math.sqrt(3))
    assert np.mean(s[:, 4]) == pytest.approx(factor * (-np.trace(eq1_lattice_stress(eps, eps))
                                                       / 2), rel=1e-9)
    assert factor * p_eq1 == pytest.approx(p_vir, rel=0.01)


def test_half_mass_acceleration_term(make_lammps):
    """Two free elements joined by a stretched link accelerate towards each other: Eq. (1) gives
    each A sxx = f - (M/2) a = f/2 (not f), with a = f / M from Eq. (2)."""
    lmp = make_lammps()
    lmp.commands_string(
        "units si\ndimension 2\nboundary f f p\natom_style sphere\natom_modify map array\n"
        "comm_modify vel yes\nregion box block -3e-6 3e-6 -3e-6 3e-6 -0.5 0.5 units box\n"
        "create_box 1 box\ncreate_atoms 1 single 0 0 0 units box\n"
        f"create_atoms 1 single {1.005 * D} 0 0 units box\n"
        f"set type 1 mass {MASS}\nset type 1 diameter {D}\n"
        f"pair_style dm2 1.5e-6 link/init {1.006 * D}\n"
        f"pair_coeff 1 1 {ALPHA} 1 2 {D} {0.9 * D} {1.01 * D} 0.0\nneighbor 2e-7 bin\n"
        "compute s all dm2/stress/atom\ndump d all custom 1 /dev/null c_s[1]\nrun 0\n")
    s = gather_compute(lmp, "s", 5)
    f = gather(lmp, "f", 3)
    lmp.close()
    tension = -central_force(1.005 * D)
    assert np.abs(f[:, 0]).max() == pytest.approx(tension, rel=1e-12)
    np.testing.assert_allclose(s[:, 0], tension / (2 * D), rtol=1e-12)
    np.testing.assert_allclose(s[:, 3], 0.0, atol=1e-12 * tension / D)


def test_steady_shock_stress_matches_jump_condition(make_lammps):
    """A strip (periodic width 10 d) at 250 m/s onto frozen wall elements: behind the steady
    front the mean syy of Eq. (1) equals -rho0 U_s u_p within 5 %, with U_s measured from the
    front's arrival at two heights plus u_p (syy is exact for this orientation: bonds along x, the
    wave along y; see the orientation test)."""
    up = 250.0
    lmp = make_lammps()
    lmp.commands_string(hex_lattice(10, 60, boundary="p s p", cn=CN / 10)
                        .replace("fix nve all nve/sphere disc\n", ""))
    lmp.commands_string(
        "region wall block INF INF INF 1.2e-6 INF INF units box\ngroup wall region wall\n"
        "group body subtract all wall\n"
        f"velocity body set 0 -{up} 0 units box\nfix nve body nve/sphere disc\n"
        "fix hold wall setforce 0 0 0\ncompute s all dm2/stress/atom\n"
        f"timestep {DT}\n")
    height = 60 * math.sqrt(3) * D
    y_probe = [0.3 * height, 0.6 * height]
    # mean vy of the elements near each probe height, every 10 steps; the front arrives when
    # it crosses -u_p/2 (linear interpolation between samples)
    times, means = [], []
    t = 0.0
    while t < 3.5e-8:
        lmp.command("run 10")
        t += 10 * DT
        y = gather(lmp, "x", 3)[:, 1]
        vy = gather(lmp, "v", 3)[:, 1]
        times.append(t)
        means.append([np.mean(vy[np.abs(y - yp) < D]) for yp in y_probe])
    means = np.array(means)
    arrival = []
    for k in range(2):
        i = int(np.argmax(means[:, k] > -up / 2))
        assert i > 0, "the front did not reach the probe"
        t0, t1, v0, v1 = times[i - 1], times[i], means[i - 1, k], means[i, k]
        arrival.append(t0 + (-up / 2 - v0) / (v1 - v0) * (t1 - t0))
    # the front moves up at U_lab in the wall's frame into material moving down at u_p: the
    # shock speed relative to the unshocked material is U_s = U_lab + u_p
    us = (y_probe[1] - y_probe[0]) / (arrival[1] - arrival[0]) + up
    lmp.command("dump d all custom 1 /dev/null c_s[1]")
    lmp.command("run 0")
    s = gather_compute(lmp, "s", 5)
    y = gather(lmp, "x", 3)[:, 1]
    lmp.close()
    behind = (y > 0.1 * height) & (y < 0.5 * height)
    syy = np.mean(s[behind, 3])
    expected = -RHO0 * us * up
    assert syy == pytest.approx(expected, rel=0.05), (syy, expected, us)


# ----------------------------------------------------------------------------------------------
# strain rate of Eqs. (3)-(4)


@pytest.mark.parametrize("fabric,factor", [("no", 0.5), ("yes", 1.0)])
def test_strain_rate_of_uniform_flow(make_lammps, fabric, factor):
    """Velocity field v = L x (L = [[2, 1], [-3, -1]] x 1e6 /s, spins zero) on a periodic lattice:
    Eq. (4) gives exactly half the strain rate sym(L) and spin asym(L) in a 2D hexagonal
    neighbourhood (<n (x) n> = I/2); `fabric yes` gives sym(L) and asym(L) themselves; to 1e-9.
    Elements at the periodic seam are excluded (their relative velocity jumps)."""
    grad = np.array([[2.0, 1.0], [-3.0, -1.0]]) * 1e6
    lmp = make_lammps()
    lmp.commands_string(hex_lattice(10, 6))
    lmp.command("run 0")
    lmp.command(f"variable vx atom {grad[0, 0]}*x+{grad[0, 1]}*y")
    lmp.command(f"variable vy atom {grad[1, 0]}*x+{grad[1, 1]}*y")
    lmp.command("velocity all set v_vx v_vy 0 units box")
    lmp.command(f"compute e all dm2/strain/atom fabric {fabric}")
    lmp.command("dump d all custom 1 /dev/null c_e[1]")
    lmp.command("run 0")
    e = gather_compute(lmp, "e", 4)
    x = gather(lmp, "x", 3)
    lmp.close()
    inner = ((x[:, 0] > 1.5 * D) & (x[:, 0] < 8.5 * D) & (x[:, 1] > 2 * D)
             & (x[:, 1] < (6 * math.sqrt(3) - 2) * D))
    sym = 0.5 * (grad + grad.T)
    asym = 0.5 * (grad - grad.T)
    expected = factor * np.array([sym[0, 0], sym[1, 1], sym[0, 1], asym[0, 1]])
    scale = np.abs(grad).max()
    assert inner.sum() > 20
    assert np.max(np.abs(e[inner] - expected)) < 1e-9 * scale, (e[inner][:2], expected)

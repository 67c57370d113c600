"""The independent anchors (dm2tools.anchors, ``dm2 anchors``): porous copper's Hugoniot against
the solid's and against the Mie-Grueneisen relation computed here independently; the lattice's
sound speeds against finite differences of the pair energy and of a strained lattice."""

import json
import math

import numpy as np
import pytest

from dm2tools import anchors as an
from dm2tools.cli import main as dm2_main
from dm2tools.copper import COPPER, deck_variables

UPS = (89.0, 175.0, 250.0)


def test_the_porous_hugoniot_is_the_solids_at_full_density():
    """At rho00 = rho0 the porous Hugoniot is copper's: U_s = c0 + s u_p, P = rho0 U_s u_p, rho =
    rho0 U_s / (U_s - u_p), to the bisection's tolerance (1e-14 in V/V0: 1e-9 relative kept).

    Slips this catches (tried): the solid's P_H written rho0 c0^2 eta / (1 - s eta) (one power
    of the denominator lost); u_p^2 = P (V00 - V) written P (V00 + V)."""
    for up in UPS:
        st = an.porous_hugoniot(up, 1.0)
        us = COPPER.c0 + COPPER.s * up
        assert st.us == pytest.approx(us, rel=1e-9)
        assert st.pressure == pytest.approx(COPPER.rho0 * us * up, rel=1e-9)
        assert st.density == pytest.approx(COPPER.rho0 * us / (us - up), rel=1e-9)


@pytest.mark.parametrize("fraction", [0.95, 0.90])
def test_the_porous_state_satisfies_mie_grueneisen(fraction):
    """The returned state (P, V) of a porous specimen, checked with the solid's Hugoniot written
    here in its parametric form (eta = 1 - V/V0: u_H = c0 eta / (1 - s eta), U_H = c0 / (1 - s
    eta), P_H = rho0 U_H u_H) and the energies of the two Hugoniots (E - E00 = P (V00 - V) / 2,
    E_H - E0 = P_H (V0 - V) / 2, the same initial energy): P - P_H = (Gamma0 / V0)(E - E_H)
    (rho Gamma = const), to 1e-9 of P; the jump conditions P = rho00 U_s u_p and rho = rho00 U_s
    / (U_s - u_p). And the porous copper is softer: P and U_s below the solid's at each u_p.

    Slips this catches (tried): Gamma0/2 written Gamma0 in the denominator; V00/V0 - V/V0
    written V/V0 - V00/V0; U_s with V0 instead of V00."""
    rho0, c0, s, g0 = COPPER.rho0, COPPER.c0, COPPER.s, an.GAMMA0
    v0 = 1.0 / rho0
    v00 = v0 / fraction
    for up in UPS:
        st = an.porous_hugoniot(up, fraction)
        v = 1.0 / st.density
        eta = 1.0 - v / v0
        u_h = c0 * eta / (1 - s * eta)
        p_h = rho0 * (c0 / (1 - s * eta)) * u_h
        e = 0.5 * st.pressure * (v00 - v)
        e_h = 0.5 * p_h * (v0 - v)
        assert st.pressure - p_h == pytest.approx(g0 / v0 * (e - e_h), abs=1e-9 * st.pressure)
        rho00 = fraction * rho0
        assert st.pressure == pytest.approx(rho00 * st.us * up, rel=1e-9)
        assert st.density == pytest.approx(rho00 * st.us / (st.us - up), rel=1e-9)
        assert st.rho00 == pytest.approx(rho00)
        solid = an.bracket(up, fraction)
        assert st.pressure < solid["solid"]["pressure"] and st.us < solid["solid"]["us"]
        assert solid["solid_speed_porous_density"]["pressure"] == pytest.approx(
            fraction * solid["solid"]["pressure"])


def pair_energy(r, alpha, m, n, r0):
    """Eq. 5 written out here: U(r) + alpha = (alpha / (n - m)) [m (r0/r)^n - n (r0/r)^m] +
    alpha (zero at r0)."""
    x = r0 / r
    return alpha / (n - m) * (m * x ** n - n * x ** m + (n - m))


def lattice_energy_density(alpha, m, n, r0, strain, theta=0.0):
    """Energy per area (J/m^2 per metre of depth) of the hexagonal lattice (spacing r0, one
    bond at ``theta`` to x) under the small strain ``strain`` ((2, 2), symmetric): three bonds
    per element, each element of area (sqrt 3 / 2) r0^2."""
    f = np.eye(2) + np.asarray(strain)
    w = 0.0
    for k in range(3):
        a = theta + k * math.pi / 3
        b = r0 * np.array([math.cos(a), math.sin(a)])
        w += pair_energy(np.linalg.norm(f @ b), alpha, m, n, r0)
    return w / (math.sqrt(3.0) / 2.0 * r0 * r0)


def test_the_lattice_sound_speeds_from_finite_differences():
    """k = U''(r0) from a central difference of Eq. 5's energy (h = 1e-4 r0: truncation
    ~h^2 U''''/U'' ~ 1e-7, round-off ~1e-16 / 1e-8 relative); c_L^2 = C11 / rho and c_B^2 =
    K / rho with C11 and the 2D bulk modulus K = lambda + mu from second differences of the
    strained lattice's energy (uniaxial: W = C11 e^2 / 2; equal biaxial: W = 2 K e^2; e =
    1e-4), rho = M / ((sqrt 3/2) d^2); at 1e-5 relative. The uniaxial modulus is the same
    along any direction of the lattice (isotropy, the reason c_L does not depend on the
    grains' orientation): 0, 10 and 30 deg agree to 1e-6.

    Slips this catches (tried): c_L = d sqrt(9 k / (4 M)) (9/8 written 9/4); c_B = (2/3) c_L
    (the square root left out); k = alpha m n / r0 (one power of r0 lost)."""
    var = deck_variables()
    alpha, m, n, r0, mass = (var[k] for k in ("alpha", "m_exp", "n_exp", "r0", "mass"))
    h = 1e-4 * r0
    k_fd = (pair_energy(r0 + h, alpha, m, n, r0) - 2 * pair_energy(r0, alpha, m, n, r0)
            + pair_energy(r0 - h, alpha, m, n, r0)) / (h * h)
    lat = an.lattice_sound_speeds()
    assert lat.k == pytest.approx(k_fd, rel=1e-6)
    rho = mass / (math.sqrt(3.0) / 2.0 * r0 * r0)
    e = 1e-4

    def second(strain_of, theta=0.0):
        w = [lattice_energy_density(alpha, m, n, r0, strain_of(x), theta) for x in (e, 0, -e)]
        return (w[0] - 2 * w[1] + w[2]) / (e * e)

    c11 = [second(lambda x: [[x, 0], [0, 0]], th) for th in np.radians([0, 10, 30])]
    assert max(c11) == pytest.approx(min(c11), rel=1e-6)
    k_bulk = second(lambda x: [[x, 0], [0, x]]) / 4.0
    assert lat.c_l == pytest.approx(math.sqrt(c11[0] / rho), rel=1e-5)
    assert lat.c_b == pytest.approx(math.sqrt(k_bulk / rho), rel=1e-5)
    assert lat.c_s == pytest.approx(math.sqrt(lat.lame / rho), rel=1e-9)


def test_dm2_anchors_prints_them(capsys):
    """``dm2 anchors``: the table at the paper's 95 % by default, JSON with --json, the given
    density with --density (at 1.0 the solid's numbers)."""
    assert dm2_main(["anchors"]) == 0
    out = capsys.readouterr().out
    assert "Porous copper's Hugoniot" in out and "c_L =" in out and "0.95 rho0" in out
    assert dm2_main(["anchors", "--json", "--density", "1.0", "--velocities", "250"]) == 0
    a = json.loads(capsys.readouterr().out)
    row = a["by_velocity"]["250"]
    assert row["porous_pressure"] == pytest.approx(row["solid_pressure"], rel=1e-9)
    assert a["density_fraction"] == 1.0 and a["gamma0"] == an.GAMMA0

"""Copper's Hugoniot, the jump conditions and Grady's viscosity (SI units).

The numbers the paper compares with (Section IV, ``lammps-pkg-dm2/doc/model.md`` §7), read
from ``inputs/copper.in`` (:mod:`dm2tools.copper`):

* linear shock-speed law ``U_s = c0 + s u_p`` (Steinberg: rho0 = 8930 kg/m^3, c0 = 3940 m/s,
  s = 1.489);
* jump conditions: pressure ``p = rho0 U_s u_p`` (R1's "jump conditions 9.6 GPa" at 250 m/s),
  density ``rho = rho0 U_s / (U_s - u_p)`` (R9's 9.13 and 9.48 g/cm^3);
* Grady's effective viscosity ``eta = k / p^2`` with p in GPa and k = 271.4 GPa^2 Pa s
  (Eq. 18), which is also the central damping C_n per metre of depth (Eq. 17).

For the rigid-wall impact of the paper the particle velocity behind the front, relative to the
specimen's initial motion, is the impact velocity itself: ``u_p = v``.
"""

from dataclasses import dataclass

from .copper import COPPER as _CU


@dataclass(frozen=True)
class Hugoniot:
    """Linear U_s-u_p Hugoniot of a material and the quantities derived from it (default:
    copper, as inputs/copper.in has it)."""

    rho0: float = _CU.rho0         # kg/m^3
    c0: float = _CU.c0             # m/s
    s: float = _CU.s               # 1
    grady_k: float = _CU.grady_k   # GPa^2 Pa s  (eta = k / p_GPa^2)

    def shock_speed(self, up):
        """U_s = c0 + s u_p (m/s)."""
        return self.c0 + self.s * up

    def pressure(self, up):
        """Jump-condition pressure p = rho0 (c0 + s u_p) u_p (Pa)."""
        return self.rho0 * self.shock_speed(up) * up

    def density(self, up):
        """Jump-condition density behind the front, rho0 U_s / (U_s - u_p) (kg/m^3)."""
        us = self.shock_speed(up)
        return self.rho0 * us / (us - up)

    def grady_viscosity(self, pressure_pa):
        """Grady's effective viscosity eta = k / p^2, p in GPa, eta in Pa s (Eq. 18)."""
        p_gpa = pressure_pa / 1e9
        return self.grady_k / (p_gpa * p_gpa)


COPPER = Hugoniot()


def grain_reynolds(rho, grain_diameter, dup, eta):
    """Grain Reynolds number of the fluctuating flow, Re = rho D du_p / eta (Eq. 19).

    rho in kg/m^3, D in m, du_p (the particle-velocity dispersion, half the free-surface one) in
    m/s, eta in Pa s. The paper: 0.029 at 89 m/s (rho 9.13 g/cm^3, eta 25.2 Pa s, du_p 6.75 m/s,
    D 12 um) and 0.87 at 250 m/s (9.48 g/cm^3, 2.9 Pa s, 22.3 m/s).
    """
    return rho * grain_diameter * dup / eta

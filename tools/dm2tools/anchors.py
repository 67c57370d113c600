"""Independent anchors: numbers that do not come from the runs, against which R1 and R2 are read.

Definitions and reasons: lammps-pkg-dm2/doc/model.md §8, "Independent anchors". Standard library
and numpy only; copper's values from ``inputs/copper.in`` (:data:`dm2tools.copper.COPPER`).

* :func:`porous_hugoniot` -- porous copper's Hugoniot with full compaction onto copper's
  Hugoniot U_s = c0 + s u_p, with a Mie-Grueneisen offset and rho Gamma = rho0 Gamma0: at volume V
  (V0 = 1/rho0, V00 = 1/rho00, eta = 1 - V/V0)

      P(V) = P_H(V) [1 - (Gamma0/2) eta] / [1 - (Gamma0/2)(V00/V0 - V/V0)],
      P_H(V) = rho0 c0^2 eta / (1 - s eta)^2            (the solid's Hugoniot),

  and the state of particle velocity u_p from the jump conditions of the porous material,
  u_p^2 = P (V00 - V), U_s = V00 sqrt(P / (V00 - V)). At rho00 = rho0 it is the solid's
  Hugoniot. Beside it, :func:`bracket`: the solid's jump conditions rho0 (c0 + s u_p) u_p and
  rho00 (c0 + s u_p) u_p (the voids changing nothing but the density).
* :func:`lattice_sound_speeds` -- the 2D hexagonal lattice of nearest-neighbour central springs
  k = U''(r0) = alpha m n / r0^2 (Eq. 5) is elastically isotropic with lambda = mu = (sqrt 3/4) k
  per metre of depth; with rho = M / ((sqrt 3/2) d^2): c_L^2 = 3 mu / rho = 9 k d^2 / (8 M),
  c_B = sqrt(2/3) c_L, c_S = c_L / sqrt 3.

``dm2 anchors`` (:func:`main`) prints them.
"""

import math
from dataclasses import dataclass

import numpy as np

from .copper import COPPER, COPPER_IN, deck_variables

#: copper's Grueneisen parameter at the reference state: Steinberg's table (the source of the
#: project's rho0, c0, s; lammps-pkg-dm2/doc/copper.md)
GAMMA0 = 2.02
GAMMA0_SOURCE = "Steinberg's table, the source of c0 and s"
#: the paper's specimen density n_elm/N (Sec. III: 95 % TMD), when no measured one is given
PAPER_DENSITY_FRACTION = 0.95
#: the impact velocities of the paper (m/s)
VELOCITIES = (89.0, 175.0, 250.0)


def solid_hugoniot_pressure(x, rho0=COPPER.rho0, c0=COPPER.c0, s=COPPER.s):
    """The solid's Hugoniot pressure at V/V0 = ``x`` (Pa): rho0 c0^2 eta / (1 - s eta)^2,
    eta = 1 - x (the linear U_s-u_p law written in volume)."""
    eta = 1.0 - x
    return rho0 * c0 * c0 * eta / (1.0 - s * eta) ** 2


def porous_pressure(x, fraction, rho0=COPPER.rho0, c0=COPPER.c0, s=COPPER.s, gamma0=GAMMA0):
    """Pressure (Pa) of the porous Hugoniot (full compaction, Mie-Grueneisen, rho Gamma =
    rho0 Gamma0) at V/V0 = ``x`` for the initial density fraction ``fraction`` = rho00/rho0."""
    m = 1.0 / fraction                                  # V00 / V0
    eta = 1.0 - x
    return (solid_hugoniot_pressure(x, rho0, c0, s) * (1.0 - 0.5 * gamma0 * eta)
            / (1.0 - 0.5 * gamma0 * (m - x)))


@dataclass(frozen=True)
class HugoniotState:
    """A state on a Hugoniot: particle velocity up (m/s), shock speed us (m/s, relative to the
    material ahead), pressure (Pa; the longitudinal stress of the jump conditions), density
    behind (kg/m^3), initial density rho00 (kg/m^3)."""

    up: float
    us: float
    pressure: float
    density: float
    rho00: float


def porous_hugoniot(up, fraction=PAPER_DENSITY_FRACTION, rho0=COPPER.rho0, c0=COPPER.c0,
                    s=COPPER.s, gamma0=GAMMA0, tol=1e-14):
    """The state of particle velocity ``up`` on porous copper's Hugoniot (initial density
    ``fraction`` rho0, full compaction; the module docstring). Returns a :class:`HugoniotState`.

    The volume is found by bisection of u_p^2 = P(V) (V00 - V) on V/V0 in (x_lo, 1), where x_lo
    is above both the pole of the solid's Hugoniot (1 - 1/s) and that of the Mie-Grueneisen
    factor (V00/V0 - 2/Gamma0); u_p^2 = P (V00 - V) grows monotonically as V falls there.
    """
    if not 0.0 < fraction <= 1.0:
        raise ValueError(f"density fraction {fraction!r}: must be in (0, 1]")
    if up <= 0:
        raise ValueError(f"particle velocity {up!r}: must be > 0")
    v0 = 1.0 / rho0
    v00 = v0 / fraction
    m = 1.0 / fraction
    lo = max(1.0 - 1.0 / s, m - 2.0 / gamma0 if gamma0 > 0 else -np.inf, 0.0) + 1e-9
    hi = 1.0

    def excess(x):
        return porous_pressure(x, fraction, rho0, c0, s, gamma0) * (v00 - x * v0) - up * up

    if excess(lo) <= 0:
        raise ValueError(f"u_p = {up} m/s is beyond the porous Hugoniot's range "
                         f"(V/V0 > {lo:.4g})")
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if excess(mid) > 0:
            lo = mid
        else:
            hi = mid
        if hi - lo < tol:
            break
    x = 0.5 * (lo + hi)
    p = porous_pressure(x, fraction, rho0, c0, s, gamma0)
    us = v00 * math.sqrt(p / (v00 - x * v0))
    return HugoniotState(up=float(up), us=float(us), pressure=float(p),
                         density=float(rho0 / x), rho00=float(fraction * rho0))


def bracket(up, fraction=PAPER_DENSITY_FRACTION, rho0=COPPER.rho0, c0=COPPER.c0, s=COPPER.s):
    """The two simple numbers beside the porous Hugoniot at ``up``: the solid's jump conditions
    (``solid``: rho0 (c0 + s u_p) u_p, U_s = c0 + s u_p) and the solid's shock speed with the
    porous density (``solid_speed_porous_density``: rho00 (c0 + s u_p) u_p)."""
    us = c0 + s * up
    return {"solid": {"us": us, "pressure": rho0 * us * up},
            "solid_speed_porous_density": {"us": us, "pressure": fraction * rho0 * us * up}}


@dataclass(frozen=True)
class LatticeSpeeds:
    """Sound speeds (m/s) of the 2D hexagonal central-force lattice and what they come from."""

    k: float            # U''(r0), N/m per metre of depth
    mass: float         # element mass, kg per metre of depth
    d: float            # lattice spacing = r0 (m)
    c_l: float
    c_b: float
    c_s: float

    @property
    def lame(self):
        """lambda = mu = (sqrt 3 / 4) k (Pa m: per metre of depth, a 2D modulus)."""
        return math.sqrt(3.0) / 4.0 * self.k


def pair_stiffness(alpha, m, n, r0):
    """U''(r0) of Eq. 5, alpha m n / r0^2 (N/m per metre of depth for alpha in J/m)."""
    return alpha * m * n / (r0 * r0)


def lattice_sound_speeds(alpha=None, m=None, n=None, r0=None, mass=None, path=COPPER_IN):
    """:class:`LatticeSpeeds` of the hexagonal lattice (spacing r0) with the pair law's stiffness
    at r0; the values not given are copper.in's (``alpha``, ``m_exp``, ``n_exp``, ``r0``,
    ``mass``)."""
    var = deck_variables(path)
    alpha = var["alpha"] if alpha is None else alpha
    m = var["m_exp"] if m is None else m
    n = var["n_exp"] if n is None else n
    r0 = var["r0"] if r0 is None else r0
    mass = var["mass"] if mass is None else mass
    k = pair_stiffness(alpha, m, n, r0)
    c_l = r0 * math.sqrt(9.0 * k / (8.0 * mass))
    return LatticeSpeeds(k=k, mass=mass, d=r0, c_l=c_l, c_b=math.sqrt(2.0 / 3.0) * c_l,
                         c_s=c_l / math.sqrt(3.0))


def anchors(fraction=None, velocities=VELOCITIES, gamma0=GAMMA0):
    """The anchors as a JSON-ready dict: the density fraction used (``fraction``, default the
    paper's 0.95) and its source, Gamma0, per velocity the porous Hugoniot state and the bracket,
    and the lattice's sound speeds."""
    source = "given" if fraction is not None else "the paper's 95 % TMD: no measured density given"
    fraction = PAPER_DENSITY_FRACTION if fraction is None else float(fraction)
    rows = {}
    for v in velocities:
        st = porous_hugoniot(v, fraction, gamma0=gamma0)
        b = bracket(v, fraction)
        rows[f"{v:g}"] = {"up": float(v), "porous_us": st.us, "porous_pressure": st.pressure,
                          "porous_density": st.density,
                          "solid_us": b["solid"]["us"], "solid_pressure": b["solid"]["pressure"],
                          "solid_speed_porous_density_pressure":
                              b["solid_speed_porous_density"]["pressure"]}
    lat = lattice_sound_speeds()
    return {"density_fraction": fraction, "density_fraction_source": source,
            "rho0": COPPER.rho0, "rho00": fraction * COPPER.rho0, "c0": COPPER.c0, "s": COPPER.s,
            "gamma0": gamma0, "gamma0_source": GAMMA0_SOURCE, "by_velocity": rows,
            "lattice": {"k": lat.k, "mass": lat.mass, "d": lat.d, "c_l": lat.c_l,
                        "c_b": lat.c_b, "c_s": lat.c_s,
                        "formula": "c_L = d sqrt(9 k / (8 M)), k = alpha m n / r0^2; "
                                   "c_B = sqrt(2/3) c_L; c_S = c_L / sqrt(3)"}}


def text(a):
    """The anchors of :func:`anchors` as printed lines."""
    L = [f"Porous copper's Hugoniot: rho00 = {a['density_fraction']:.4g} rho0 = "
         f"{a['rho00']:.5g} kg/m^3 ({a['density_fraction_source']}); full compaction onto "
         f"U_s = {a['c0']:g} + {a['s']:g} u_p, Mie-Grueneisen Gamma0 = {a['gamma0']:g} "
         f"({a['gamma0_source']}), rho Gamma = const",
         "",
         "u_p (m/s) | porous U_s (m/s) | porous P (GPa) | porous rho (kg/m^3) | solid U_s (m/s) "
         "| solid P (GPa) | rho00 (c0 + s u_p) u_p (GPa)"]
    for r in a["by_velocity"].values():
        L.append(f"{r['up']:g} | {r['porous_us']:.0f} | {r['porous_pressure'] * 1e-9:.3f} | "
                 f"{r['porous_density']:.0f} | {r['solid_us']:.0f} | "
                 f"{r['solid_pressure'] * 1e-9:.3f} | "
                 f"{r['solid_speed_porous_density_pressure'] * 1e-9:.3f}")
    lat = a["lattice"]
    L += ["", f"Hexagonal lattice of copper.in ({lat['formula']}): k = {lat['k']:.5g} N/m per m, "
              f"M = {lat['mass']:.5g} kg per m, d = {lat['d']:g} m",
          f"  c_L = {lat['c_l']:.0f} m/s, c_B = {lat['c_b']:.0f} m/s, c_S = {lat['c_s']:.0f} m/s"]
    return "\n".join(L)


def main(args):
    """``dm2 anchors [--density F] [--gamma0 G] [--velocities ...] [--json]``."""
    import json

    a = anchors(args.density, tuple(args.velocities), args.gamma0)
    print(json.dumps(a, indent=2) if args.json else text(a))
    return 0

"""The copper parameter file and the Hugoniot calibration (inputs/copper.in,
inputs/hugoniot.in, tools/dm2tools/calibrate.py)."""

import math

import numpy as np
import pytest

from dm2tools import calibrate
from dm2tools.hugoniot import Hugoniot

COPPER = Hugoniot()


def copper_variable(make_lammps, repo_root, name, v=None):
    lmp = make_lammps(["-var", "v", str(v)] if v is not None else [])
    lmp.command(f"include {repo_root / 'inputs' / 'copper.in'}")
    value = float(lmp.extract_variable(name))    # index-style variables come back as strings
    lmp.close()
    return value


@pytest.mark.parametrize("v,cn", [(89, 25.9), (175, 6.30), (250, 2.93)])
def test_grady_cn_of_copper_in(make_lammps, repo_root, v, cn):
    """C_n of copper.in = Grady's eta(p) x 1 m at the jump pressure: 25.9, 6.30, 2.93 kg/s
    (lammps-pkg-dm2/doc/model.md §7, to the digits given there) and within 1 % of Table II's
    25.7 and 2.91."""
    value = copper_variable(make_lammps, repo_root, "cn", v)
    assert value == pytest.approx(cn, abs=0.051 if cn > 10 else 0.0051)
    table2 = {89: 25.7, 250: 2.91}
    if v in table2:
        assert value == pytest.approx(table2[v], rel=0.01)


def test_copper_in_values(make_lammps, repo_root):
    """The element mass gives a dense hexagonal packing copper's density; rmin, rmax of Table II."""
    mass = copper_variable(make_lammps, repo_root, "mass")
    assert mass == pytest.approx(8930 * math.sqrt(3) / 2 * 1e-12, rel=1e-12)
    assert copper_variable(make_lammps, repo_root, "rmax") == pytest.approx(1.01e-6, rel=1e-12)
    assert copper_variable(make_lammps, repo_root, "rmin") == pytest.approx(0.90e-6, rel=1e-12)


def synthetic_profiles(path, v, us_lab, length, nbins=60, every=20, dt=1e-11, width=3e-7):
    """A fix ave/chunk file of a step front at y_f = length - us_lab t (material ahead at -v,
    behind at rest), with a tanh rise of the given width."""
    coord = (np.arange(nbins) + 0.5) * length / nbins
    lines = ["# Chunk-averaged data\n", "# Timestep Number-of-chunks Total-count\n",
             "# Chunk Coord1 Ncount vy c_s[1] c_s[4] v_sxxv v_syyv\n"]
    for k in range(1, 200):
        step = k * every
        yf = us_lab * step * dt
        if yf > length:
            break
        vy = -v * 0.5 * (1 + np.tanh((coord - yf) / width))
        lines.append(f"{step} {nbins} {nbins * 10}\n")
        for i, (c, u) in enumerate(zip(coord, vy)):
            lines.append(f"{i + 1} {c:.9e} 10 {u:.9e} 0 -1e9 0 -1e9\n")
    path.write_text("".join(lines))


def test_front_tracking_on_a_synthetic_front(tmp_path):
    """A front moving at 4000 m/s (wall frame) into material at -100 m/s: U_s = 4100 m/s to
    1e-3 (the front is sharper than the 2 um bins: interpolating between bins misplaces it by
    up to a bin, an error that the fit over ~50 profiles averages to < 0.1 %)."""
    f = tmp_path / "p.txt"
    synthetic_profiles(f, 100.0, 4000.0, 120e-6)
    res = calibrate.analyse(f, 100.0, 120e-6, width=1e-5, area0=1.0, binw=2e-6)
    assert res["us"] == pytest.approx(4100.0, rel=1e-3)
    assert res["nframes"] > 10


def test_fit_converges_on_small_crystal(tmp_path):
    """fit_alpha on a small crystal (4 x 50 cells) for one velocity, starting 20 % off: the
    fitted alpha reproduces the target U_s to 0.1 % (its own tolerance is 1e-4 in k)."""
    alpha, results, history = calibrate.fit_alpha(
        COPPER, [175.0], tmp_path, alpha0=0.8 * 54.23e-3, quiet=True, ncell_x=4, ncell_y=50)
    assert results[0].us == pytest.approx(COPPER.shock_speed(175.0), rel=1e-3)
    assert len(history) >= 2, "a start 20 % off must take more than one iteration"


def test_calibrated_alpha_at_130_not_in_the_fit(tmp_path, make_lammps, repo_root):
    """The alpha of copper.in (fitted at 89, 175, 250 m/s along a bond) gives copper's U_s at
    130 m/s within 1.5 % on a small crystal (6 x 80 cells); the virial stress behind the front
    equals rho0 U_s u_p within 2 % (momentum balance of the measured front)."""
    alpha = copper_variable(make_lammps, repo_root, "alpha")
    r = calibrate.run_impact(130.0, "bond", alpha, tmp_path, ncell_x=6, ncell_y=80)
    assert r.us == pytest.approx(COPPER.shock_speed(130.0), rel=0.015)
    assert r.p_virial == pytest.approx(8930.0 * r.us * 130.0, rel=0.02)


def test_table2_alpha_is_far_too_soft(tmp_path):
    """Table II's 0.697 mJ: U_s at 89 m/s is below 20 % of copper's (the finding)."""
    r = calibrate.run_impact(89.0, "bond", calibrate.TABLE2_ALPHA, tmp_path, ncell_x=4,
                             ncell_y=40)
    assert r.us < 0.2 * COPPER.shock_speed(89.0)


def test_spall_at_rmax(make_lammps, repo_root):
    """Uniaxial strain along a bond: the first link breaks when the bond along the strain passes
    rmax = 1.01 r0 (strain 1 %, to 3 %: the lattice relaxes a little), at copper's spall
    strength 1.35 GPa within 5 %."""
    alpha = copper_variable(make_lammps, repo_root, "alpha")
    sp = calibrate.spall(alpha)
    assert sp["strain"] == pytest.approx(0.01, rel=0.03)
    assert sp["stress_virial"] == pytest.approx(1.35e9, rel=0.05)

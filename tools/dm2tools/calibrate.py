"""Hugoniot calibration of the DM2 central potential by aligned single-crystal impacts.

Each run is ``inputs/hugoniot.in``: a dense hexagonal crystal of elements (periodic width) moving
at ``-v`` onto a rigid wall, bonds either along the impact direction (``bond``) or perpendicular
to it (``perp``). The deck writes y-profiles of the particle velocity and of the stress every
few steps. From them:

* the **front** in each profile is where the particle velocity crosses half its jump (``-v/2``);
  its position against time, fitted over the part of the crystal where the shock is formed
  (25-75 % of the length), gives the front speed in the wall's frame ``U_lab``; the material ahead
  moves at ``-v``, so the shock speed relative to it is ``U_s = U_lab + v`` (and ``u_p = v``);
* the **stress behind the front** is the mean over the shocked region (between 10 % of the length
  above the wall and 10 d behind the front) of ``syy`` from Eq. (1) (``compute dm2/stress/atom``,
  the paper's section ``A = d``) and of the virial stress of the elements (the continuum stress
  of the packing), both against ``rho0 U_s u_p``.

The single parameter alpha of the potential sets the sound speed (``c ~ sqrt(alpha)``); the
exponents ``m = 1, n = 2`` set the shape, hence the slope ``s`` of ``U_s(u_p)``. ``fit_alpha``
scales alpha until the measured ``U_s`` matches the target Hugoniot in the least-squares sense
over the fit velocities (one-parameter fit: ``alpha <- alpha k^2`` with
``k = sum(U_t U_m) / sum(U_m^2)``, repeated until ``|k - 1| < 1e-4``).

Command line: ``python -m dm2tools.calibrate --help`` (or ``dm2 calibrate``).
"""

import argparse
import json
import math
import os
import shutil
import subprocess
import sys
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from .copper import COPPER, element_mass
from .hugoniot import Hugoniot

REPO = Path(__file__).resolve().parents[2]
INPUTS = REPO / "inputs"
DECK = INPUTS / "hugoniot.in"
TABLE2_ALPHA = 0.697e-3


@dataclass
class ImpactResult:
    v: float
    orient: str
    alpha: float
    us: float              # shock speed relative to the unshocked material (m/s)
    us_lab: float          # front speed in the wall's frame (m/s)
    fit_rms: float         # rms residual of the linear fit of the front position (m)
    p_eq1: float           # -syy of Eq. (1) behind the front (Pa)
    p_virial: float        # -syy of the virial stress behind the front (Pa)
    nframes: int = 0
    front_t: list = field(default_factory=list, repr=False)
    front_y: list = field(default_factory=list, repr=False)


def read_profiles(path):
    """Frames of a fix ave/chunk file: list of (step, array[nbins, ncols]) with the columns
    chunk, coord, count, vy, sxx_eq1, syy_eq1, sxx_virial, syy_virial."""
    frames = []
    with open(path) as fh:
        lines = [l for l in fh if not l.startswith("#")]
    i = 0
    while i < len(lines):
        head = lines[i].split()
        step, n = int(head[0]), int(head[1])
        block = np.array([[float(x) for x in l.split()] for l in lines[i + 1:i + 1 + n]])
        frames.append((step, block))
        i += 1 + n
    return frames


def front_position(coord, count, vy, v):
    """Where vy crosses -v/2, scanning down from the free (top) end: linear interpolation
    between the topmost bin that has slowed to above -v/2 and the bin above it."""
    filled = count > 0
    c, u = coord[filled], vy[filled]
    slowed = np.nonzero(u > -0.5 * v)[0]
    if len(slowed) == 0 or slowed[-1] == len(u) - 1:
        return None
    k = slowed[-1]
    u0, u1 = u[k], u[k + 1]
    return c[k] + (-0.5 * v - u0) / (u1 - u0) * (c[k + 1] - c[k])


def analyse(profile_file, v, length, width, area0, binw, dt=1.0e-11, d=1.0e-6,
            window=(0.25, 0.75)):
    """Front speed and stress behind the front from one run's profiles.

    The virial column is stress x volume / area0 per element; the continuum stress of a bin is
    the sum over its elements divided by the bin's area, mean x count x area0 / (binw width),
    which accounts for the compression of the shocked material."""
    frames = read_profiles(profile_file)
    ts, ys, stress = [], [], []
    for step, b in frames:
        y = front_position(b[:, 1], b[:, 2], b[:, 3], v)
        if y is None or not (window[0] * length < y < window[1] * length):
            continue
        ts.append(step * dt)
        ys.append(y)
        behind = (b[:, 1] > 0.1 * length) & (b[:, 1] < y - 10 * d) & (b[:, 2] > 0)
        if behind.sum() >= 3:
            virial = b[behind, 7] * b[behind, 2] * area0 / (binw * width)
            stress.append((np.mean(b[behind, 5]), np.mean(virial)))
    if len(ts) < 5:
        raise RuntimeError(f"{profile_file}: the front was tracked in only {len(ts)} profiles; "
                           "make the crystal longer or the output more frequent")
    ts, ys = np.array(ts), np.array(ys)
    slope, icpt = np.polyfit(ts, ys, 1)
    rms = float(np.sqrt(np.mean((ys - (slope * ts + icpt)) ** 2)))
    s_eq1, s_vir = np.mean(stress, axis=0) if stress else (math.nan, math.nan)
    return dict(us_lab=float(slope), us=float(slope + v), fit_rms=rms, p_eq1=float(-s_eq1),
                p_virial=float(-s_vir), nframes=len(ts), front_t=ts.tolist(),
                front_y=ys.tolist())


def lmp_command(np_=1):
    lmp = shutil.which("lmp")
    if lmp is None:
        raise RuntimeError("no lmp on PATH: run `source env.sh` (tools/setup makes it)")
    if np_ > 1:
        return [shutil.which("mpirun") or "mpirun", "-np", str(np_), lmp]
    return [lmp]


def run_impact(v, orient, alpha, workdir, ncell_x=8, ncell_y=120, rho0=None, np_=1, every=20):
    """Run inputs/hugoniot.in once and analyse it."""
    workdir = Path(workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    prefix = workdir / f"hug_{orient}_{v:g}_{alpha:.6g}"
    args = ["-nocite", "-in", str(DECK), "-log", f"{prefix}.log", "-screen", "none",
            "-var", "v", repr(float(v)), "-var", "orient", orient, "-var", "alpha", repr(alpha),
            "-var", "ncell_x", str(ncell_x), "-var", "ncell_y", str(ncell_y),
            "-var", "prefix", str(prefix), "-var", "every", str(every)]
    if rho0 is not None:
        args += ["-var", "rho0", repr(float(rho0))]
    proc = subprocess.run(lmp_command(np_) + args, cwd=INPUTS, capture_output=True, text=True)
    if proc.returncode != 0:
        log = Path(f"{prefix}.log")
        tail = log.read_text()[-2000:] if log.is_file() else proc.stdout[-2000:]
        raise RuntimeError(f"lmp failed for v={v} {orient} alpha={alpha}:\n{tail}")
    log = Path(f"{prefix}.log").read_text()
    words = next(l for l in log.splitlines() if l.startswith("HUGONIOT")).split()
    info = dict(zip(words[1::2], words[2::2]))
    res = analyse(f"{prefix}_profiles.txt", v, float(info["length"]), float(info["width"]),
                  float(info["area"]), float(info["bin"]))
    return ImpactResult(v=float(v), orient=orient, alpha=alpha, **res)


def progress(iterable, desc, quiet):
    if quiet:
        return iterable
    from tqdm import tqdm
    return tqdm(iterable, desc=desc, file=sys.stderr)


def fit_alpha(target, velocities, workdir, alpha0=53.4e-3, orient="bond", tol=1e-4,
              maxiter=8, quiet=False, **run_kw):
    """Least-squares alpha for U_s(v) = target.shock_speed(v) over the given velocities."""
    alpha = alpha0
    history = []
    for it in range(maxiter):
        results = [run_impact(v, orient, alpha, workdir, rho0=target.rho0, **run_kw)
                   for v in progress(velocities, f"fit alpha, iteration {it + 1}", quiet)]
        um = np.array([r.us for r in results])
        ut = np.array([target.shock_speed(v) for v in velocities])
        k = float(np.sum(ut * um) / np.sum(um * um))
        history.append(dict(alpha=alpha, k=k, us=um.tolist()))
        if abs(k - 1.0) < tol:
            return alpha, results, history
        alpha *= k * k
    raise RuntimeError(f"alpha did not converge in {maxiter} iterations: {history}")


def table(target, alpha, velocities, orients, workdir, quiet=False, **run_kw):
    rows = []
    jobs = [(v, o) for o in orients for v in velocities]
    for v, o in progress(jobs, f"table alpha={alpha:.4g}", quiet):
        r = run_impact(v, o, alpha, workdir, rho0=target.rho0, **run_kw)
        ut = target.shock_speed(v)
        rows.append(dict(asdict(r), us_target=ut, residual=(r.us - ut) / ut,
                         p_jump=target.pressure(v)))
    return rows


def spall(alpha, rho0=COPPER.rho0, strain_rate=2.0e6, ncell=(8, 12), orient="bond"):
    """Uniaxial tension (uniaxial strain) of the aligned crystal along the impact direction until
    the first link breaks at rmax: the stress just before, virial (continuum) and Eq. (1)."""
    from .lmp import new_lammps

    lat = ("a1 1.7320508075688772 0 0 a2 0 1 0" if orient == "bond"
           else "a1 1 0 0 a2 0 1.7320508075688772 0")
    d = COPPER.d
    mass = element_mass(rho0, d)
    lmp = new_lammps()
    try:
        lmp.commands_string(f"""
units si
dimension 2
boundary p p p
atom_style sphere
comm_modify vel yes
lattice custom {d} {lat} a3 0 0 1 basis 0 0 0 basis 0.5 0.5 0
region box block 0 {ncell[0]} 0 {ncell[1]} -0.5 0.5
create_box 1 box
create_atoms 1 box
set type 1 mass {mass}
set type 1 diameter {d}
pair_style dm2 {COPPER.cutoff} link/init {COPPER.rlink}
pair_coeff 1 1 {alpha} 1 2 {d} {COPPER.rmin} {COPPER.rmax} 0.0
neighbor {0.2 * d} bin
fix nve all nve/sphere disc
fix 2d all enforce2d
compute dm2 all pair dm2
compute s all dm2/stress/atom
compute syy all reduce ave c_s[4]
compute p all pressure NULL virial
thermo_style custom step c_dm2[2] c_p[2] c_syy
timestep 1.0e-11
run 0
fix def all deform 1 y erate {strain_rate} remap x
""")
        last = None
        for _ in range(20000):
            lmp.command("run 10")
            broken = lmp.extract_compute("dm2", 0, 1)[1]
            if broken > 0:
                break
            last = (lmp.extract_compute("p", 0, 1)[1], lmp.extract_compute("syy", 0, 0),
                    lmp.extract_global("ntimestep"))
        else:
            raise RuntimeError("no link broke")
    finally:
        lmp.close()
    pyy, syy, step = last
    return dict(stress_virial=-pyy, stress_eq1=syy, strain=strain_rate * step * 1.0e-11,
                spall_copper=1.35e9)


def plot(rows_by_alpha, target, path_us, path_p):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    up = np.linspace(0, 420, 50)
    fig, ax = plt.subplots(figsize=(6, 4.5))
    ax.plot(up, target.shock_speed(up), "k-", label=f"copper U_s = {target.c0:g} + "
            f"{target.s:g} u_p")
    markers = {"bond": "o", "perp": "s"}
    for label, rows in rows_by_alpha.items():
        for o in ("bond", "perp"):
            sel = [r for r in rows if r["orient"] == o]
            if sel:
                ax.plot([r["v"] for r in sel], [r["us"] for r in sel], markers[o], mfc="none",
                        label=f"{label}, {o}")
    ax.set_xlabel("particle velocity u_p (m/s)")
    ax.set_ylabel("shock speed U_s (m/s)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path_us, dpi=120)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(6, 4.5))
    ax.plot(up, target.pressure(up) / 1e9, "k-", label="copper jump conditions")
    for label, rows in rows_by_alpha.items():
        sel = [r for r in rows if r["orient"] == "bond"]
        ax.plot([r["v"] for r in sel], [r["p_virial"] / 1e9 for r in sel], "o", mfc="none",
                label=f"{label}: virial stress behind the front")
        ax.plot([r["v"] for r in sel], [r["p_eq1"] / 1e9 for r in sel], "x",
                label=f"{label}: Eq. (1), A = d")
    ax.set_xlabel("particle velocity u_p (m/s)")
    ax.set_ylabel("stress behind the front, -syy (GPa)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path_p, dpi=120)
    plt.close(fig)


def markdown_table(rows):
    out = ["| orient | u_p (m/s) | U_s (m/s) | target (m/s) | residual | -syy virial (GPa) | "
           "-syy Eq. 1 (GPa) | rho0 U_s u_p (GPa) |",
           "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        out.append(f"| {r['orient']} | {r['v']:g} | {r['us']:.0f} | {r['us_target']:.0f} | "
                   f"{100 * r['residual']:+.2f} % | {r['p_virial'] / 1e9:.3f} | "
                   f"{r['p_eq1'] / 1e9:.3f} | {r['p_jump'] / 1e9:.3f} |")
    return "\n".join(out)


def main(argv=None):
    ap = argparse.ArgumentParser(
        prog="dm2 calibrate",
        description="Fit the DM2 alpha to a material's Hugoniot by aligned single-crystal "
                    "impacts (inputs/hugoniot.in), tabulate the result, compare with Table II's "
                    "alpha, and check the spall strength.")
    ap.add_argument("--c0", type=float, default=COPPER.c0,
                    help="target bulk sound speed (m/s; default copper.in's)")
    ap.add_argument("--s", type=float, default=COPPER.s,
                    help="target Hugoniot slope (default copper.in's)")
    ap.add_argument("--rho0", type=float, default=COPPER.rho0,
                    help="density (kg/m^3; default copper.in's)")
    ap.add_argument("--fit", type=float, nargs="+", default=[89.0, 175.0, 250.0],
                    help="particle velocities of the fit (m/s)")
    ap.add_argument("--table", type=float, nargs="+",
                    default=[50.0, 89.0, 130.0, 175.0, 250.0, 400.0],
                    help="particle velocities of the table (m/s)")
    ap.add_argument("--alpha0", type=float, default=53.4e-3, help="starting alpha (J/m)")
    ap.add_argument("--table2-alpha", type=float, default=TABLE2_ALPHA,
                    help="the alternative alpha to tabulate (Table II: 0.697 mJ)")
    ap.add_argument("--ncell", type=int, nargs=2, default=[8, 120],
                    help="crystal size in lattice cells (x, y)")
    ap.add_argument("--np", type=int, default=1, help="MPI ranks per run")
    ap.add_argument("--out", default=str(REPO / "out" / "calibration"), help="output folder")
    ap.add_argument("--no-table2", action="store_true", help="skip the Table II alpha table")
    ap.add_argument("--quiet", action="store_true", help="no progress bars")
    a = ap.parse_args(argv)

    target = Hugoniot(rho0=a.rho0, c0=a.c0, s=a.s)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    work = out / "runs"
    kw = dict(ncell_x=a.ncell[0], ncell_y=a.ncell[1], np_=a.np)

    alpha, _, history = fit_alpha(target, a.fit, work, alpha0=a.alpha0, quiet=a.quiet, **kw)
    rows = table(target, alpha, a.table, ("bond", "perp"), work, quiet=a.quiet, **kw)
    result = dict(alpha=alpha, target=dict(rho0=a.rho0, c0=a.c0, s=a.s), fit_velocities=a.fit,
                  fit_history=history, table=rows, crystal_cells=a.ncell)
    rows_by_alpha = {f"fitted alpha = {alpha * 1e3:.3f} mJ": rows}
    if not a.no_table2:
        rows2 = table(target, a.table2_alpha, a.table, ("bond",), work, quiet=a.quiet, **kw)
        result["table2"] = dict(alpha=a.table2_alpha, table=rows2)
        rows_by_alpha[f"Table II alpha = {a.table2_alpha * 1e3:.3f} mJ"] = rows2
    result["spall"] = spall(alpha, rho0=a.rho0)
    for r in rows + result.get("table2", {}).get("table", []):
        r.pop("front_t", None)
        r.pop("front_y", None)

    (out / "calibration.json").write_text(json.dumps(result, indent=1))
    (out / "alpha.txt").write_text(f"{alpha:.6e}\n")
    plot(rows_by_alpha, target, out / "us_up.png", out / "p_up.png")
    fit_rows = [r for r in rows if r["orient"] == "bond" and r["v"] in a.fit]
    md = [f"# Hugoniot calibration (command: `python -m dm2tools.calibrate "
          f"{' '.join(argv if argv is not None else sys.argv[1:])}`)", "",
          f"Target: rho0 = {a.rho0:g} kg/m^3, U_s = {a.c0:g} + {a.s:g} u_p; crystal "
          f"{a.ncell[0]} x {a.ncell[1]} cells.", "",
          f"**Fitted alpha = {alpha:.6e} J/m** over u_p = {', '.join(f'{v:g}' for v in a.fit)}"
          f" m/s along a bond; largest residual there "
          f"{100 * max(abs(r['residual']) for r in fit_rows):.2f} %.", "",
          markdown_table(rows), ""]
    if "table2" in result:
        md += [f"## Table II's alpha = {a.table2_alpha:g} J/m", "",
               markdown_table(result["table2"]["table"]), ""]
    sp = result["spall"]
    md += ["## Spall check (uniaxial strain along a bond until the first link breaks)", "",
           f"stress at the first break: {sp['stress_virial'] / 1e9:.3f} GPa (virial), "
           f"{sp['stress_eq1'] / 1e9:.3f} GPa (Eq. 1), at strain {sp['strain']:.4f}; "
           f"copper's spall strength ~1.35 GPa.", ""]
    (out / "calibration.md").write_text("\n".join(md))
    print("\n".join(md))
    return 0


if __name__ == "__main__":
    sys.exit(main())

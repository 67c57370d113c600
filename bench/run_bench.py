#!/usr/bin/env python3
"""Benchmark of pair dm2 against stock LAMMPS styles (issue 8). Prints figures; never a test.

One lmp binary (the project's, after `source env.sh`), one LAMMPS invocation per configuration,
all configurations interleaved in rounds (round 1: every size and style, round 2: again, in a
rotated order ...) so that a drift of the machine's speed falls on all of them alike.

Geometries: a periodic 2D dense hexagonal lattice of 1 um copper elements, and, if a specimen
exists, the default polycrystal (inputs/polycrystal.data, or one built by
inputs/build_polycrystal.in with --build-polycrystal), replicated to the sizes asked for and made
periodic in y with a gap of 1.02 d. Sizes: --sizes (default 1e4 1e5 1e6 elements). Random
gaussian velocities of rms speed --vrms (20 m/s), dt = 1e-11 s, --steps steps (1000; capped at
--max-atom-steps atom-steps per run, so the 1e6 runs take 100 steps by default).

Configurations (all atom_style sphere or the hybrid the style needs, comm_modify vel yes,
neighbor 2e-7 bin, fix nve/sphere disc (nve for lj), fix enforce2d, units si, periodic box):

  dm2_paper  pair dm2, the paper's forces: central + central damping
  dm2_full   pair dm2, full model (shear, friction, yield, tmelt) + fix dm2/heat
  lj         pair lj/cut, same 6 neighbours within the cutoff, same stiffness at r0 (no history)
  gran       pair gran/hooke/history, diameter 1.01 d (touching the 6 neighbours), kn = U''(r0)
  bpm        bond bpm/spring + pair bpm/spring, bonds between nearest neighbours

and on 2 MPI ranks (--np2, default dm2_paper, dm2_full, and lj, gran as the reference of what
the machine allows: mpirun --bind-to core, --bind). For each run: time per
atom-step of the Pair section (Pair + Bond for BPM) and of the whole step (Loop time), the
sections of LAMMPS's "MPI task timing breakdown", LAMMPS's "Per MPI rank memory allocation"
and the max RSS of rank 0 (`info memory`).

Before the timings, the forces of pair dm2 are checked against an independent numpy
computation (bench/forcecheck.py, the check the optimiser reuses).

    source env.sh
    python bench/run_bench.py                      # full benchmark -> bench/results.json
    python bench/run_bench.py --quick --out /tmp/quick.json   # 1e4 and 1e5, 200 steps, 1 round
    python bench/run_bench.py --merge a.json b.json --out bench/results.json
    python bench/run_bench.py --report             # the tables of bench/README.md, from
                                                   # bench/results.json (markdown)
"""

import argparse
import datetime
import hashlib
import json
import math
import os
import platform
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
sys.path.insert(0, str(HERE))
import forcecheck  # noqa: E402  (bench/forcecheck.py)

KB = 1.380649e-23
D = 1.0e-6                     # element diameter = r0 (m)
MASS = 7.734e-9                # kg per metre of depth
SQRT3 = math.sqrt(3.0)
DT = 1.0e-11

# pair dm2 coefficients (issue 8)
DM2_PAPER = "54.23e-3 1 2 1e-6 0.9e-6 1.01e-6 25.9"
DM2_FULL = DM2_PAPER + " ct 5.0 kt 5.0e10 gammay 0.002 gammares 0.01 mu 0.3 rs 1.008e-6 tmelt 1358"
# stiffness of a dm2 link at r0: U''(r0) = alpha m n / r0^2
KN = 54.23e-3 * 1 * 2 / D**2
# lj/cut: minimum at r0 (sigma = r0 / 2^(1/6)), same U''(r0) = 72 eps / (2^(1/3) sigma^2);
# cutoff 1.1 d: the 6 nearest neighbours, as the dm2 cutoff
LJ_SIGMA = D / 2.0 ** (1.0 / 6.0)
LJ_EPS = KN * 2.0 ** (1.0 / 3.0) * LJ_SIGMA**2 / 72.0
LJ_CUT = 1.1e-6
# gran/hooke/history: kn = U''(r0), kt = 2/7 kn (NULL), gamma_n = cn / m_eff, gamma_t = gamma_n/2
# (NULL), friction 0.3, damping on; diameter 1.01 d so that the 6 neighbours touch
GRAN_DIAM = 1.01e-6
GRAN_GAMMA_N = 25.9 / (0.5 * MASS)
# BPM: bond k = U''(r0), critical strain 0.01 (rmax), damping cn; pair bpm/spring repels
# unbonded elements closer than d with the same k and damping
BPM_BOND_CUT = 1.005e-6        # create_bonds between pairs closer than this (as link/init)

CONFIGS = {
    "dm2_paper": "pair dm2, paper forces (central + central damping)",
    "dm2_full": "pair dm2, full model + fix dm2/heat",
    "lj": "pair lj/cut (6 neighbours, no history)",
    "gran": "pair gran/hooke/history (contact history)",
    "bpm": "bond bpm/spring + pair bpm/spring",
}
SHORT = {"dm2_paper": "dm2 paper", "dm2_full": "dm2 full+heat", "lj": "lj/cut",
         "gran": "gran/hooke/history", "bpm": "BPM spring"}
BASE = "@base"                 # suffix of the runs with --baseline-plugin


def label(cfg):
    """Short name of a configuration, '[base]' for the runs of the baseline plugin."""
    name, _, variant = cfg.partition("@")
    return SHORT[name] + (" [base]" if variant else "")


SECTIONS = ["Pair", "Bond", "Kspace", "Neigh", "Comm", "Output", "Modify", "Other"]

# targets of issue 8
TARGETS = {
    "paper_pair_vs_lj": ("dm2 paper Pair / lj/cut Pair", "<=", 2.0),
    "paper_pair_vs_gran": ("dm2 paper Pair / gran/hooke/history Pair", "<=", 0.5),
    "full_step_vs_gran": ("dm2 full+heat whole step / gran/hooke/history whole step", "<=", 1.0),
    "speedup_2ranks": ("dm2 paper 2-rank speed-up (Loop 1 rank / Loop 2 ranks)", ">=", 1.8),
    "speedup_2ranks_full": ("dm2 full+heat 2-rank speed-up", ">=", 1.8),
    "bytes_per_element": ("dm2 full+heat memory per element (bytes)", "<=", 1024.0),
}
# column heads of the targets in --report's markdown
TARGET_HEADS = {
    "paper_pair_vs_lj": "paper Pair / lj/cut",
    "paper_pair_vs_gran": "paper Pair / gran",
    "full_step_vs_gran": "full step / gran step",
    "speedup_2ranks": "paper 2-rank speed-up",
    "speedup_2ranks_full": "full 2-rank speed-up",
    "bytes_per_element": "full bytes/element (LAMMPS)",
}


# ------------------------------------------------------------------------------------------
# geometry


def lattice_cells(n):
    """nx, ny cells (2 elements each) of a near-square dense hexagonal lattice of ~n elements."""
    ny = max(2, round(math.sqrt(n / (2.0 * SQRT3))))
    nx = max(2, round(n / (2.0 * ny)))
    return nx, ny


def data_box(lines):
    """{'x': (lo, hi), 'y': ..., 'z': ...} from the header lines of a LAMMPS data file."""
    box = {}
    for ln in lines[:40]:
        parts = ln.split()
        if len(parts) >= 4 and parts[2] in ("xlo", "ylo", "zlo"):
            box[parts[2][0]] = (float(parts[0]), float(parts[1]))
    return box


def read_sphere_data(path):
    """Positions, box of a data file written by write_data (atom_style sphere)."""
    lines = Path(path).read_text().splitlines()
    box = data_box(lines)
    start = next(i for i, ln in enumerate(lines) if ln.startswith("Atoms"))
    style = lines[start].split("#")[-1].strip() if "#" in lines[start] else "sphere"
    if style != "sphere":
        raise RuntimeError(f"{path}: Atoms section of style '{style}', expected sphere")
    rows = []
    for ln in lines[start + 2:]:
        if not ln.strip():
            break
        rows.append(ln.split())
    arr = np.array(rows, dtype=float)
    # sphere: id type diameter density x y z [ix iy iz]
    x = arr[:, 4:7].copy()
    return x, box


def poly_factors(n0, lx, ly, target):
    """Replication factors a (x) x b (y) of the specimen for ~target elements, near square."""
    best = None
    for a in range(1, 41):
        for b in range(1, 41):
            cost = 4.0 * abs(math.log(a * b * n0 / target)) + abs(math.log(a * lx / (b * ly)))
            if best is None or cost < best[0]:
                best = (cost, a, b)
    return best[1], best[2]


def write_poly_data(x, box, a, b, gap, style, path):
    """The specimen replicated a x b, periodic in x and y (y gap), as a data file.

    style 'sphere': id type diameter density x y z; 'hybrid': hybrid sphere bond:
    id type x y z diameter density molecule.
    """
    xlo, xhi = box["x"]
    lx = xhi - xlo
    ymin, ymax = float(x[:, 1].min()), float(x[:, 1].max())
    ylo = ymin - gap
    ly = ymax - ymin + 2.0 * gap
    copies = []
    for i in range(a):
        for j in range(b):
            xc = x.copy()
            xc[:, 0] = (xc[:, 0] - xlo) % lx + i * lx
            xc[:, 1] = xc[:, 1] - ylo + j * ly
            copies.append(xc)
    xs = np.concatenate(copies)
    xs[:, 2] = 0.0
    n = len(xs)
    dens = MASS / (math.pi * (0.5 * D) ** 2)    # 2D: mass = density x area (set again later)
    with open(path, "w") as fh:
        fh.write(f"DM2 benchmark: polycrystal replicated {a} x {b} (bench/run_bench.py)\n\n")
        fh.write(f"{n} atoms\n1 atom types\n")
        if style == "hybrid":
            fh.write("1 bond types\n")
        fh.write(f"\n0 {a * lx!r} xlo xhi\n0 {b * ly!r} ylo yhi\n{-0.5 * D} {0.5 * D} zlo zhi\n\n")
        fh.write(f"Atoms # {'sphere' if style == 'sphere' else 'hybrid'}\n\n")
        ids = np.arange(1, n + 1)
        if style == "sphere":
            cols = np.column_stack([ids, np.ones(n), np.full(n, D), np.full(n, dens), xs])
            np.savetxt(fh, cols, fmt=["%d", "%d", "%.6g", "%.10g", "%.17g", "%.17g", "%.3g"])
        else:
            cols = np.column_stack([ids, np.ones(n), xs, np.full(n, D), np.full(n, dens),
                                    np.zeros(n)])
            np.savetxt(fh, cols, fmt=["%d", "%d", "%.17g", "%.17g", "%.3g", "%.6g", "%.10g",
                                      "%d"])
    return n


# ------------------------------------------------------------------------------------------
# decks


def deck(config, geom, steps, seed, vrms, thermo_every=None):
    """LAMMPS input of one configuration. geom: dict kind 'lattice' (nx, ny) or 'poly' (data)."""
    T = MASS * vrms * vrms / (2.0 * KB)          # 2D: (1/2) M <v^2> = k_B T
    config = config.split("@")[0]                # the baseline plugin runs the same deck
    bpm = config == "bpm"
    out = [f"# bench/run_bench.py: {CONFIGS[config]}, {geom['label']}",
           "units si", "dimension 2", "boundary p p p",
           f"atom_style {'hybrid sphere bond' if bpm else 'sphere'}",
           "atom_modify map array",
           # BPM: bonds may stretch to (1 + eps_c) r0 = 1.01 d (and a skin): ghosts to 1.3 d,
           # as the ghost cutoff of dm2 (1.1 d + skin)
           f"comm_modify vel yes{' cutoff 1.3e-6' if bpm else ''}"]
    if bpm:
        out += ["newton on off",                        # BPM: newton bond off
                "special_bonds lj 0 1 1 coul 0 1 1"]    # for create_bonds
    if geom["kind"] == "lattice":
        out += [f"lattice custom {D} a1 1 0 0 a2 0 {SQRT3!r} 0 a3 0 0 1 basis 0 0 0 "
                "basis 0.5 0.5 0",
                f"region box block 0 {geom['nx']} 0 {geom['ny']} -0.5 0.5"]
        out.append("create_box 1 box" + (" bond/types 1 extra/bond/per/atom 10 "
                                         "extra/special/per/atom 16" if bpm else ""))
        out.append("create_atoms 1 box")
    else:
        data = geom["data_hybrid"] if bpm else geom["data_sphere"]
        out.append(f"read_data {data}" + (" extra/bond/per/atom 10 extra/special/per/atom 16"
                                          if bpm else ""))
    out += [f"set group all mass {MASS}",
            f"set group all diameter {GRAN_DIAM if config == 'gran' else D}"]
    if bpm:
        out.append(f"mass 1 {MASS}")    # hybrid: per-type mass must be set too (not used)
    out += ["neighbor 2.0e-7 bin", "neigh_modify delay 0 every 1 check yes"]
    thermo = "step temp pe press"
    if config in ("dm2_paper", "dm2_full"):
        out += [f"pair_style dm2 1.1e-6 link/init 1.005e-6",
                f"pair_coeff 1 1 {DM2_PAPER if config == 'dm2_paper' else DM2_FULL}"]
        if config == "dm2_full":
            out += ["fix T all property/atom temperature ghost yes",
                    "set group all temperature 300"]
        out.append("compute dm2 all pair dm2")
        thermo += " c_dm2[2] c_dm2[4]"
    elif config == "lj":
        out += [f"pair_style lj/cut {LJ_CUT}", f"pair_coeff 1 1 {LJ_EPS!r} {LJ_SIGMA!r}"]
    elif config == "gran":
        out += [f"pair_style gran/hooke/history {KN!r} NULL {GRAN_GAMMA_N!r} NULL 0.3 1",
                "pair_coeff * *"]
    elif bpm:
        out += [f"pair_style bpm/spring", f"pair_coeff 1 1 {KN!r} {D} 25.9",
                f"create_bonds many all all 1 0.0 {BPM_BOND_CUT}",
                "special_bonds lj 0 1 1 coul 1 1 1",   # BPM with breaking bonds
                "bond_style bpm/spring",
                f"bond_coeff 1 {KN!r} 0.01 25.9"]
        out += ["compute nb all nbond/atom", "compute tb all reduce sum c_nb"]
        thermo += " c_tb"
    out.append(f"velocity all create {T!r} {seed} dist gaussian units box")
    out.append("fix nve all nve" if config == "lj" else "fix nve all nve/sphere disc")
    if config == "dm2_full":
        out.append("fix heat all dm2/heat 385 401")
    out += ["fix 2d all enforce2d", f"timestep {DT}",
            f"thermo_style custom {thermo}", "thermo_modify lost/bond ignore" if bpm else "",
            f"thermo {thermo_every or steps}", f"run {steps}",
            "info memory"]     # max RSS of rank 0
    return "\n".join(s for s in out if s) + "\n"


# ------------------------------------------------------------------------------------------
# running and parsing


def cpu_busy(interval=0.7):
    """CPUs busy over `interval` seconds (from /proc/stat), e.g. 0.3 of the 2 cores."""
    def sample():
        vals = [float(v) for v in Path("/proc/stat").read_text().split("\n")[0].split()[1:]]
        idle = vals[3] + vals[4]
        return sum(vals), idle
    try:
        t0, i0 = sample()
        time.sleep(interval)
        t1, i1 = sample()
        return (os.cpu_count() or 1) * (1.0 - (i1 - i0) / max(t1 - t0, 1e-9))
    except OSError:
        return float("nan")


def parse_log(text):
    """Timings and memory of the (last) run of a LAMMPS log."""
    res = {}
    m = list(re.finditer(r"Loop time of (\S+) on (\d+) procs for (\d+) steps with (\d+) atoms",
                         text))
    if not m:
        raise RuntimeError("no 'Loop time' line in the log")
    m = m[-1]
    res["loop"] = float(m.group(1))
    res["nprocs"] = int(m.group(2))
    res["steps"] = int(m.group(3))
    res["natoms"] = int(m.group(4))
    tail = text[m.end():]
    sec = {}
    for name in SECTIONS:
        mm = re.search(rf"^{name}\s+\|\s*(\S+)\s+\|\s*(\S+)\s+\|\s*(\S+)\s+\|", tail, re.M)
        if mm:   # min | avg | max
            sec[name] = float(mm.group(2))
        elif name == "Other":
            mm = re.search(r"^Other\s+\|\s+\|\s*(\S+)\s+\|", tail, re.M)
            if mm:
                sec[name] = float(mm.group(1))
    res["sections"] = sec
    mem = re.findall(r"Per MPI rank memory allocation \(min/avg/max\) = (\S+) \| (\S+) \| (\S+) "
                     r"Mbytes", text)
    if mem:
        res["mem_rank_mb"] = [float(v) for v in mem[-1]]
    # `info memory` at the end of the deck: rank 0's figures
    mm = re.search(r"Total dynamically allocated memory: (\S+) Mbyte", text)
    if mm:
        res["mem_dynamic_mb"] = float(mm.group(1))
    mm = re.search(r"Maximum resident set size: (\S+) Mbyte", text)
    res["max_rss_mb"] = float(mm.group(1)) if mm else float("nan")
    for key, pat in (("neigh_builds", r"Neighbor list builds = (\d+)"),
                     ("dangerous_builds", r"Dangerous builds = (\d+)"),
                     ("neighs_per_atom", r"Ave neighs/atom = (\S+)")):
        mm = re.search(pat, tail)
        if mm:
            res[key] = float(mm.group(1))
    # last thermo line of the run (the header line starts with "Step")
    head = list(re.finditer(r"^\s*Step\s.*$", text, re.M))
    if head:
        names = head[-1].group(0).split()
        rows = []
        for ln in text[head[-1].end():m.start()].splitlines():
            parts = ln.split()
            if len(parts) == len(names):
                try:
                    rows.append([float(p) for p in parts])
                except ValueError:
                    pass
        if rows:
            res["thermo_first"] = dict(zip(names, rows[0]))
            res["thermo_last"] = dict(zip(names, rows[-1]))
    return res


def run_lammps(deck_text, workdir, np_, env, lmp, use_mpirun=True, timeout=3600, bind="core"):
    """Run one deck; return (parsed log, wall seconds)."""
    workdir.mkdir(parents=True, exist_ok=True)
    (workdir / "in.lmp").write_text(deck_text)
    cmd = [lmp, "-nocite", "-in", "in.lmp", "-log", "log.lammps"]
    if np_ > 1 or use_mpirun:
        mpirun = shutil.which("mpirun", path=env["PATH"])
        cmd = [mpirun, "-np", str(np_), "--bind-to", bind] + cmd
    with open(workdir / "screen.txt", "w") as out:
        t0 = time.perf_counter()
        proc = subprocess.run(cmd, cwd=workdir, env=env, stdout=out, stderr=subprocess.STDOUT,
                              timeout=timeout)
        wall = time.perf_counter() - t0
    if proc.returncode != 0:
        screen = (workdir / "screen.txt").read_text()
        raise RuntimeError(f"{' '.join(cmd)} failed (exit {proc.returncode}) in {workdir}:\n"
                           f"{screen[-3000:]}")
    # `info memory` writes to the screen only
    text = (workdir / "log.lammps").read_text() + "\n" + (workdir / "screen.txt").read_text()
    return parse_log(text), wall


# ------------------------------------------------------------------------------------------
# summary


def pair_time(run):
    s = run["sections"]
    return s.get("Pair", 0.0) + s.get("Bond", 0.0)


def summarise(runs, stat="min"):
    """Group runs by (geometry, size, config, np): the per-round values reduced by `stat`
    ('min': the least disturbed round, as other processes only ever add time; 'median'), and
    their spread."""
    reduce = min if stat == "min" else (lambda v: float(np.median(v)))
    groups = {}
    for r in runs:
        groups.setdefault((r["geometry"], r["size"], r["config"], r["np"]), []).append(r)
    summary = []
    for (geo, size, cfg, np_), rs in groups.items():
        n_as = [r["natoms"] * r["steps"] for r in rs]
        pair = [pair_time(r) / a * 1e9 for r, a in zip(rs, n_as)]
        whole = [r["loop"] / a * 1e9 for r, a in zip(rs, n_as)]
        # the sections of the round whose whole step is the one reported
        best = rs[int(np.argmin(whole))] if stat == "min" else None
        sec = {k: (best["sections"].get(k, 0.0) if best else
                   float(np.median([r["sections"].get(k, 0.0) for r in rs])))
               for k in SECTIONS if any(k in r["sections"] for r in rs)}
        mem = [r.get("mem_rank_mb", [float("nan")] * 3)[1] for r in rs]
        rss = [r["max_rss_mb"] for r in rs]
        item = dict(geometry=geo, size=size, config=cfg, np=np_, natoms=rs[0]["natoms"],
                    steps=rs[0]["steps"], rounds=len(rs),
                    stat=stat,
                    pair_ns=float(reduce(pair)), pair_ns_min=float(min(pair)),
                    pair_ns_max=float(max(pair)),
                    step_ns=float(reduce(whole)), step_ns_min=float(min(whole)),
                    step_ns_max=float(max(whole)),
                    loop_s=float(reduce([r["loop"] for r in rs])),
                    pair_s=float(reduce([pair_time(r) for r in rs])),
                    sections_s=sec,
                    mem_rank_mb=float(np.median(mem)),
                    lammps_bytes_per_element=float(np.median(mem)) * np_ * 2**20 / rs[0]["natoms"],
                    max_rss_mb=float(np.median(rss)),
                    wall_s=float(np.median([r["wall"] for r in rs])),
                    busy_before=float(max(r["busy_before"] for r in rs)),
                    neigh_builds=rs[0].get("neigh_builds"))
        last = rs[0].get("thermo_last", {})
        if "c_dm2[4]" in last:
            item["links_end"] = last["c_dm2[4]"]
            item["broken"] = last.get("c_dm2[2]")
        if "c_tb" in last:
            item["bonds_end"] = last["c_tb"] / 2.0    # nbond/atom counts each bond twice
        summary.append(item)
    order = {c: i for i, c in enumerate(CONFIGS)}
    summary.sort(key=lambda s: (s["geometry"] != "lattice", s["size"],
                                order[s["config"].split("@")[0]], s["np"], s["config"]))
    return summary


def marginal_bytes(summary, geometry, config):
    """Bytes per element from the max RSS of the smallest and largest size (1 rank)."""
    pts = sorted((s["natoms"], s["max_rss_mb"]) for s in summary
                 if s["geometry"] == geometry and s["config"] == config and s["np"] == 1)
    if len(pts) < 2 or pts[-1][0] < 2 * pts[0][0]:
        return None
    (n0, m0), (n1, m1) = pts[0], pts[-1]
    return (m1 - m0) * 2**20 / (n1 - n0)


def verdict(key, value):
    _, op, target = TARGETS[key]
    if value is None or not math.isfinite(value):
        return "n/a"
    return "PASS" if (value <= target if op == "<=" else value >= target) else "MISS"


def ratios(summary):
    """Headline ratios of every geometry and size, with PASS/MISS against the targets."""
    idx = {(s["geometry"], s["size"], s["config"], s["np"]): s for s in summary}
    out = []
    for geo, size in sorted({(s["geometry"], s["size"]) for s in summary},
                            key=lambda gs: (gs[0] != "lattice", gs[1])):
        def get(cfg, np_=1):
            return idx.get((geo, size, cfg, np_))
        row = dict(geometry=geo, size=size, natoms=None, values={}, vs_stock={})
        p, f = get("dm2_paper"), get("dm2_full")
        row["natoms"] = (p or f or next(s for s in summary if s["geometry"] == geo
                                        and s["size"] == size))["natoms"]
        for stock in ("lj", "gran", "bpm"):
            st = get(stock)
            if not st:
                continue
            for name, d in (("dm2_paper", p), ("dm2_full", f)):
                if d:
                    row["vs_stock"][f"{name}/{stock}"] = dict(
                        pair=d["pair_ns"] / st["pair_ns"], step=d["step_ns"] / st["step_ns"])
        if p and get("lj"):
            row["values"]["paper_pair_vs_lj"] = p["pair_ns"] / get("lj")["pair_ns"]
        if p and get("gran"):
            row["values"]["paper_pair_vs_gran"] = p["pair_ns"] / get("gran")["pair_ns"]
        if f and get("gran"):
            row["values"]["full_step_vs_gran"] = f["step_ns"] / get("gran")["step_ns"]
        if p and get("dm2_paper", 2):
            row["values"]["speedup_2ranks"] = p["loop_s"] / get("dm2_paper", 2)["loop_s"]
        if f and get("dm2_full", 2):
            row["values"]["speedup_2ranks_full"] = f["loop_s"] / get("dm2_full", 2)["loop_s"]
        if f:
            row["values"]["bytes_per_element"] = f["lammps_bytes_per_element"]
        # the stock styles' own 2-rank speed-ups (--np2 with lj, gran): what the machine allows
        row["stock_speedup"] = {stock: get(stock)["loop_s"] / get(stock, 2)["loop_s"]
                                for stock in ("lj", "gran", "bpm")
                                if get(stock) and get(stock, 2)}
        row["vs_baseline"] = {}
        for cfg in ("dm2_paper", "dm2_full"):
            for np_ in (1, 2):
                m, b = get(cfg, np_), get(cfg + BASE, np_)
                if m and b:
                    row["vs_baseline"][f"{cfg} np {np_}"] = dict(
                        pair=m["pair_ns"] / b["pair_ns"], step=m["step_ns"] / b["step_ns"])
        row["verdicts"] = {}
        for k, v in row["values"].items():
            vd = verdict(k, v)
            if (k.startswith("speedup") or k.startswith("bytes")) and row["natoms"] < 0.9e5:
                vd = "(n/a <1e5)"
            row["verdicts"][k] = vd
        out.append(row)
    return out


def fmt_table(summary):
    hdr = (f"{'geometry':9s} {'N':>8s} {'configuration':21s} {'np':>2s} {'steps':>5s} "
           f"{'Pair':>7s} {'step':>7s} | {'Pair':>7s} {'Bond':>6s} {'Neigh':>6s} {'Comm':>6s} "
           f"{'Modify':>6s} {'Other':>6s} {'Loop':>7s} | {'LMP MB':>7s} {'B/elem':>6s} "
           f"{'RSS MB':>7s} {'busy':>4s}")
    sub = (f"{'':9s} {'':>8s} {'':21s} {'':>2s} {'':>5s} {'ns/atom-step':>15s} | "
           f"{'seconds (avg over ranks)':^52s} | {'per rank':>7s} "
           f"{'LAMMPS':>6s} {'rank 0':>7s} {'cpus':>4s}")
    lines = [hdr, sub, "-" * len(hdr)]
    for s in summary:
        sec = s["sections_s"]
        lines.append(
            f"{s['geometry']:9s} {s['natoms']:8d} {label(s['config']):21s} {s['np']:2d} "
            f"{s['steps']:5d} {s['pair_ns']:7.1f} {s['step_ns']:7.1f} | "
            f"{sec.get('Pair', 0):7.3f} {sec.get('Bond', 0):6.3f} {sec.get('Neigh', 0):6.3f} "
            f"{sec.get('Comm', 0):6.3f} {sec.get('Modify', 0):6.3f} {sec.get('Other', 0):6.3f} "
            f"{s['loop_s']:7.3f} | {s['mem_rank_mb']:7.2f} {s['lammps_bytes_per_element']:6.0f} "
            f"{s['max_rss_mb']:7.1f} {s['busy_before']:4.2f}")
    return "\n".join(lines)


def fmt_ratios(rows, summary):
    lines = []
    for row in rows:
        lines.append(f"\n{row['geometry']}, N = {row['natoms']}:")
        for k, v in row["values"].items():
            name, op, target = TARGETS[k]
            unit = "" if k != "bytes_per_element" else " (LAMMPS count)"
            lines.append(f"  {name + unit:62s} {v:9.2f}  target {op} {target:g}   "
                         f"{row['verdicts'][k]}")
        if row["vs_stock"]:
            lines.append("  against each stock style (Pair; whole step):  "
                         + "   ".join(f"{k} {v['pair']:.2f}; {v['step']:.2f}"
                                      for k, v in row["vs_stock"].items()))
        if row.get("stock_speedup"):
            lines.append("  2-rank speed-up of the stock styles on this machine (reference, no "
                         "target):  " + "   ".join(f"{SHORT[k]} {v:.2f}"
                                                  for k, v in row["stock_speedup"].items()))
        if row.get("vs_baseline"):
            lines.append("  this plugin / the baseline plugin (Pair; whole step):  "
                         + "   ".join(f"{k} {v['pair']:.2f}; {v['step']:.2f}"
                                      for k, v in row["vs_baseline"].items()))
    for geo in sorted({s["geometry"] for s in summary}):
        mb = marginal_bytes(summary, geo, "dm2_full")
        if mb is not None:
            lines.append(f"\n{geo}: dm2 full+heat memory per element from the max RSS "
                         f"(slope between the smallest and largest size): {mb:.0f} bytes, "
                         f"target <= 1024: {verdict('bytes_per_element', mb)}")
            for cfg in ("dm2_paper", "lj", "gran", "bpm"):
                m = marginal_bytes(summary, geo, cfg)
                if m is not None:
                    lines.append(f"    {SHORT[cfg]}: {m:.0f} bytes")
    return "\n".join(lines)


def _n(natoms):
    return f"{natoms:,}"


def _mdtable(head, rows):
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def provenance(res, path):
    """Where the figures of a results file come from: lines of text (markdown)."""
    metas = res["meta"].get("merged") or [res["meta"]]
    lines = []
    for m in metas:
        plugin = m.get("plugin") or {}
        base = m.get("baseline_plugin") or {}
        git = m.get("git") or {}
        dirty = " (lammps-pkg-dm2/src modified)" if git.get("src_dirty") else ""
        lines.append(f"- {m.get('date')}" + (f" ({m['file']})" if m.get("file") else "")
                     + f": `{m.get('command')}`; git {git.get('head')}{dirty}, "
                     f"plugin sha256 {plugin.get('sha256')}"
                     + (f", baseline plugin sha256 {base.get('sha256')}" if base else "")
                     + f"; LAMMPS {m.get('lammps_version')}; {m.get('cpu')}, "
                     f"{m.get('ncpus')} CPUs")
        if m.get("polycrystal"):
            pc = m["polycrystal"]
            lines.append(f"  polycrystal: {pc['file']['path']} ({_n(pc['elements'])} elements, "
                         f"sha256 {pc['file']['sha256']})")
    return lines


def fmt_markdown(res, path):
    """The tables of bench/README.md ("Current figures") from a results file."""
    stat = res["meta"].get("stat", "min")
    summary = summarise(res["runs"], stat)
    rows = ratios(summary)
    out = [f"Figures of `{path}`, {stat} over "
           f"{'/'.join(str(r) for r in sorted({s['rounds'] for s in summary}))} round(s) of "
           f"each configuration; other processes used at most "
           f"{max(r['busy_before'] for r in res['runs']):.2f} CPUs just before a run.", ""]
    out += provenance(res, path)
    checks = res.get("force_check") or []
    if checks:
        out += ["", "Checks: " + "; ".join(
            f"{'fast path' if c.get('kind') == 'fastpath' else 'forces'} {c['model']} "
            f"{c['max_rel']:.1e} {'PASS' if c['passed'] else 'FAIL'}" for c in checks)
            + f" (tolerance {checks[0].get('tol', 1e-10):.0e})."]
    else:
        out += ["", "Checks: none in this file (--no-check)."]
    for n in res.get("notes") or []:
        out.append(f"Note: {n}")
    if not res.get("complete", True):
        out.append(f"Note: a benchmark cut short ({len(res['runs'])} runs).")

    cases = sorted({(s["geometry"], s["natoms"]) for s in summary},
                   key=lambda c: (c[0] != "lattice", c[1]))
    order = {c: i for i, c in enumerate(CONFIGS)}
    cfgs = sorted({s["config"] for s in summary},
                  key=lambda c: (order[c.split("@")[0]], c))
    idx = {(s["geometry"], s["natoms"], s["config"], s["np"]): s for s in summary}

    # 1. times
    body = []
    for geo, n in cases:
        for np_ in sorted({s["np"] for s in summary if (s["geometry"], s["natoms"]) == (geo, n)}):
            cells = []
            for c in cfgs:
                s = idx.get((geo, n, c, np_))
                cells.append(f"{s['pair_ns']:.1f} / {s['step_ns']:.1f}" if s else "")
            steps = {s["steps"] for s in summary if (s["geometry"], s["natoms"]) == (geo, n)}
            body.append([geo, _n(n), "/".join(map(str, sorted(steps))), str(np_)] + cells)
    out += ["", "Pair / whole step, ns per element and step:", "",
            _mdtable(["geometry", "N", "steps", "ranks"] + [label(c) for c in cfgs], body)]

    # 2. targets
    keys = [k for k in TARGETS if any(k in r["values"] for r in rows)]
    head = ["geometry", "N"] + [f"{TARGET_HEADS[k]} {TARGETS[k][1]} {TARGETS[k][2]:g}"
                                for k in keys]
    body = []
    for r in rows:
        body.append([r["geometry"], _n(r["natoms"])] + [
            f"{r['values'][k]:.{0 if k.startswith('bytes') else 2}f} {r['verdicts'][k]}"
            if k in r["values"] else "" for k in keys])
    if keys:
        out += ["", "Ratios against the targets (speed-up and memory judged at >= 1e5 "
                "elements):", "", _mdtable(head, body)]

    # 3. 2-rank speed-ups, dm2 and the stock styles (what the machine allows)
    sp_cfgs = [c for c in cfgs if any(k[2] == c and k[3] == 2 for k in idx)]
    if sp_cfgs:
        body = []
        for geo, n in cases:
            cells = []
            for c in sp_cfgs:
                one, two = idx.get((geo, n, c, 1)), idx.get((geo, n, c, 2))
                cells.append(f"{one['loop_s'] / two['loop_s']:.2f}" if one and two else "")
            body.append([geo, _n(n)] + cells)
        out += ["", "2-rank speed-up, Loop time of 1 rank / 2 ranks (the stock styles': what "
                "the machine allows):", "",
                _mdtable(["geometry", "N"] + [label(c) for c in sp_cfgs], body)]

    # 4. memory
    body = []
    for geo, n in cases:
        cells = []
        for c in cfgs:
            s = idx.get((geo, n, c, 1))
            cells.append(f"{s['lammps_bytes_per_element']:.0f} / {s['max_rss_mb']:.0f}"
                         if s else "")
        body.append([geo, _n(n)] + cells)
    for geo in sorted({g for g, _ in cases}):
        mb = [marginal_bytes(summary, geo, c) for c in cfgs]
        if any(m is not None for m in mb):
            body.append([geo, "RSS slope"] + [f"{m:.0f}" if m is not None else "" for m in mb])
    out += ["", "Memory, 1 rank: bytes per element by LAMMPS's count / max RSS of the process "
            "(MB); RSS slope: bytes per element between the smallest and largest size:", "",
            _mdtable(["geometry", "N"] + [label(c) for c in cfgs], body)]

    # 5. against a baseline plugin
    if any(r.get("vs_baseline") for r in rows):
        names = sorted({k for r in rows for k in r["vs_baseline"]})
        body = [[r["geometry"], _n(r["natoms"])] + [
            f"{r['vs_baseline'][k]['pair']:.2f} / {r['vs_baseline'][k]['step']:.2f}"
            if k in r["vs_baseline"] else "" for k in names] for r in rows]
        out += ["", "This plugin / the baseline plugin, Pair / whole step:", "",
                _mdtable(["geometry", "N"] + names, body)]
    return "\n".join(out)


#: sections of the results file written by other scripts (bench/impact_scale.py), kept when
#: this one rewrites the file: one current results file
KEPT_SECTIONS = ("impact_scale",)


def kept_sections(path):
    """The sections of KEPT_SECTIONS in the results file `path` (none if it does not exist)."""
    try:
        old = json.loads(Path(path).read_text())
    except (OSError, ValueError):
        return {}
    return {k: old[k] for k in KEPT_SECTIONS if k in old}


def show_report(args):
    """--report: the tables of a results file, no runs."""
    path = Path(args.report)
    res = json.loads(path.read_text())
    try:
        shown = str(path.resolve().relative_to(REPO))
    except ValueError:
        shown = str(path)
    if args.format == "markdown":
        print(fmt_markdown(res, shown))
    else:
        print("\n".join(provenance(res, shown)))
        report(res["runs"], res.get("force_check") or [], res.get("notes") or [],
               res["meta"].get("stat", "min"), "the rounds of each")
    if "impact_scale" in res:
        import impact_scale    # bench/impact_scale.py
        print("\n" + impact_scale.fmt_section(res["impact_scale"]))
    return 0


# ------------------------------------------------------------------------------------------
# driver


def file_info(path):
    p = Path(path)
    if not p.is_file():
        return None
    return dict(path=str(p), sha256=hashlib.sha256(p.read_bytes()).hexdigest()[:16],
                mtime=datetime.datetime.fromtimestamp(p.stat().st_mtime).isoformat(
                    timespec="seconds"))


def git_info():
    def git(*args):
        try:
            return subprocess.run(["git", "-C", str(REPO), *args], capture_output=True,
                                  text=True, check=True).stdout.strip()
        except (OSError, subprocess.CalledProcessError):
            return None
    return dict(head=git("rev-parse", "--short", "HEAD"),
                src_dirty=git("status", "--porcelain", "--", "lammps-pkg-dm2/src"))


def find_polycrystal(args, env, lmp, workdir, notes):
    """Path of the polycrystal data file, or None (with a note)."""
    if args.polycrystal:
        return Path(args.polycrystal)
    for p in (REPO / "inputs" / "polycrystal.data", workdir / "polycrystal.data"):
        if p.is_file():
            return p
    builder = REPO / "inputs" / "build_polycrystal.in"
    if args.build_polycrystal:
        if not builder.is_file():
            notes.append("polycrystal: no inputs/build_polycrystal.in to build it with: skipped")
            return None
        workdir.mkdir(parents=True, exist_ok=True)
        print(f"building the default polycrystal with {builder} (takes minutes) ...", flush=True)
        cmd = [lmp, "-nocite", "-in", str(builder), "-log",
               str(workdir / "build_polycrystal.log"), "-var", "prefix",
               str(workdir / "polycrystal")]
        subprocess.run(cmd, cwd=builder.parent, env=env, check=True, stdout=subprocess.DEVNULL)
        return workdir / "polycrystal.data"
    notes.append("polycrystal: no inputs/polycrystal.data (nor bench/work/polycrystal.data): "
                 "lattice only. Build one with --build-polycrystal (runs "
                 "inputs/build_polycrystal.in, minutes) or pass --polycrystal FILE.")
    return None


def report(runs, checks, notes, stat, rounds_text):
    summary = summarise(runs, stat)
    rows = ratios(summary)
    print(f"\nTimes per atom-step ({stat} over {rounds_text}); Pair = Pair + Bond for BPM; step = "
          "Loop time. 'busy': CPUs used by other processes just before a run (max over rounds).")
    print(fmt_table(summary))
    print(f"\nHeadline ratios ({stat} over the rounds):" + fmt_ratios(rows, summary))
    for c in checks:
        what = ("fast path (inline loop vs general law)" if c.get("kind") == "fastpath"
                else "force check")
        print(f"{what} {c['model']}: max relative difference {c['max_rel']:.2e} -> "
              f"{'PASS' if c['passed'] else 'FAIL'}")
    for n in notes:
        print("note:", n)
    marginal = {geo: {cfg: marginal_bytes(summary, geo, cfg)
                      for cfg in sorted({s["config"] for s in summary})}
                for geo in sorted({s["geometry"] for s in summary})}
    return summary, rows, marginal


def merge(args):
    """--merge: one table from the runs of several results files."""
    runs, checks, notes, metas = [], [], [], []
    for f in args.merge:
        res = json.loads(Path(f).read_text())
        if not res.get("complete", True):
            notes.append(f"{f} is from a benchmark cut short: {len(res['runs'])} runs")
        runs += res["runs"]
        checks += res["force_check"]
        notes += res["notes"]
        # a merged file brings the metas of its pieces
        metas += res["meta"].get("merged") or [dict(file=f, **res["meta"])]
    plugins = {(m.get("plugin") or {}).get("sha256") for m in metas}
    if len(plugins) > 1:
        notes.append(f"the merged files ran different plugins: {sorted(map(str, plugins))}")
    for m in metas:
        print(f"merged {m['file']}: {m['date']}, {m['command']}, plugin "
              f"{(m.get('plugin') or {}).get('sha256')}, git {m['git']['head']}")
    stat = metas[0].get("stat", "min")
    summary, rows, marginal = report(runs, checks, sorted(set(notes)), stat, "the rounds of each")
    out = Path(args.out)
    kept = kept_sections(out)
    for f in args.merge:                      # a piece's impact-scale figures win over out's
        kept.update(kept_sections(Path(f)))
    out.write_text(json.dumps(dict(meta=dict(merged=metas, stat=stat), notes=sorted(set(notes)),
                                   force_check=checks, runs=runs, summary=summary, ratios=rows,
                                   marginal_bytes_per_element=marginal, **kept), indent=1,
                              default=float))
    print(f"bench: wrote {out}")
    return 0


def main(argv=None):
    ap = argparse.ArgumentParser(
        description="Benchmark pair dm2 against lj/cut, gran/hooke/history and BPM (issue 8).",
        formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__.split("\n\n", 1)[1])
    ap.add_argument("--sizes", nargs="+", type=float, default=None,
                    help="approximate numbers of elements (default 1e4 1e5 1e6)")
    ap.add_argument("--steps", type=int, default=None, help="steps per run (default 1000)")
    ap.add_argument("--max-atom-steps", type=float, default=1e8,
                    help="cap of elements x steps per run: fewer steps for big sizes (1e8: "
                    "1000 steps at 1e5, 100 at 1e6)")
    ap.add_argument("--stat", choices=["min", "median"], default="min",
                    help="how the rounds are reduced (default min: other processes only add "
                    "time on a shared machine)")
    ap.add_argument("--rounds", type=int, default=None, help="rounds of all runs (default 2)")
    ap.add_argument("--quick", action="store_true",
                    help="sizes 1e4 1e5, 200 steps, 1 round (about a minute)")
    ap.add_argument("--configs", default=",".join(CONFIGS),
                    help=f"comma-separated subset of {','.join(CONFIGS)}")
    ap.add_argument("--np2", default="dm2_paper,dm2_full,lj,gran",
                    help="configurations also run on 2 MPI ranks ('' for none; the stock styles' "
                    "speed-ups are printed as the machine's reference)")
    ap.add_argument("--geometries", default="lattice,poly",
                    help="lattice and/or poly (the polycrystal, if a specimen exists)")
    ap.add_argument("--polycrystal", help="data file of the polycrystal specimen (atom_style "
                    "sphere); default inputs/polycrystal.data")
    ap.add_argument("--build-polycrystal", action="store_true",
                    help="if no specimen exists, build one with inputs/build_polycrystal.in")
    ap.add_argument("--vrms", type=float, default=20.0, help="rms speed of the elements (m/s)")
    ap.add_argument("--seed", type=int, default=4928459)
    ap.add_argument("--out", default=str(HERE / "results.json"), help="JSON results file")
    ap.add_argument("--workdir", default=str(HERE / "work"), help="decks, logs, data files")
    ap.add_argument("--no-check", action="store_true", help="skip the force check")
    ap.add_argument("--plugin-dir", help="folder of the dm2plugin.so to benchmark (default: "
                    "env.sh's LAMMPS_PLUGIN_PATH, build/), e.g. one built from another revision; "
                    "it is copied to WORKDIR/plugin at the start")
    ap.add_argument("--baseline-plugin", metavar="DIR",
                    help="folder of a second dm2plugin.so (e.g. built from the unoptimised "
                    "revision): the dm2 runs are repeated with it, interleaved, labelled [base]")
    ap.add_argument("--bind", choices=["core", "none"], default="core",
                    help="mpirun --bind-to (default core, Open MPI's own default for <= 2 ranks: "
                    "each rank stays on its core and keeps its caches)")
    ap.add_argument("--no-mpirun", action="store_true",
                    help="run the 1-rank cases as plain lmp (default: mpirun -np 1)")
    ap.add_argument("--wait-quiet", type=float, default=0.0,
                    help="before each run wait up to this many seconds for the other processes "
                    "to use < 0.2 CPUs")
    ap.add_argument("--resume", action="store_true",
                    help="keep the runs already in --out (a benchmark cut short, same plugin) "
                    "and do only the others")
    ap.add_argument("--merge", nargs="+", metavar="JSON",
                    help="no runs: print the table and ratios of the runs of these results files "
                    "together (e.g. a 1e6 run made separately), write them to --out")
    ap.add_argument("--report", nargs="?", const=str(HERE / "results.json"), metavar="JSON",
                    help="no runs: print the tables of a results file (default "
                    "bench/results.json): those of bench/README.md")
    ap.add_argument("--format", choices=["markdown", "text"], default="markdown",
                    help="--report: markdown (the README's tables, default) or text (the full "
                    "table with LAMMPS's sections and every ratio, as after a benchmark)")
    args = ap.parse_args(argv)
    if args.report:
        return show_report(args)
    if args.merge:
        return merge(args)

    sizes = args.sizes or ([1e4, 1e5] if args.quick else [1e4, 1e5, 1e6])
    steps = args.steps or (200 if args.quick else 1000)
    rounds = args.rounds or (1 if args.quick else 2)
    configs = [c for c in args.configs.split(",") if c]
    for c in configs:
        if c not in CONFIGS:
            ap.error(f"unknown configuration {c}")
    np2 = [c for c in args.np2.split(",") if c and c in configs]
    geometries = [g for g in args.geometries.split(",") if g]

    env = forcecheck.dm2_env()
    env["OMP_NUM_THREADS"] = "1"
    lmp = shutil.which("lmp", path=env["PATH"])
    if lmp is None:
        sys.exit("no lmp on PATH: source env.sh (or run tools/setup)")
    workdir = Path(args.workdir).resolve()
    workdir.mkdir(parents=True, exist_ok=True)
    # every run loads one snapshot of the plugin, taken now: a rebuild of build/ while the
    # benchmark runs does not mix two versions in one table
    plugin_src = Path(args.plugin_dir or env["LAMMPS_PLUGIN_PATH"]).resolve() / "dm2plugin.so"
    if not plugin_src.is_file():
        sys.exit(f"no {plugin_src}: build the plugin (tools/setup, or ninja -C build)")
    snap = workdir / "plugin"
    snap.mkdir(exist_ok=True)
    shutil.copy2(plugin_src, snap / "dm2plugin.so")
    env["LAMMPS_PLUGIN_PATH"] = str(snap)
    env_base, base_info = None, None
    if args.baseline_plugin:
        base_src = Path(args.baseline_plugin).resolve() / "dm2plugin.so"
        if not base_src.is_file():
            sys.exit(f"no {base_src}")
        (workdir / "plugin_base").mkdir(exist_ok=True)
        shutil.copy2(base_src, workdir / "plugin_base" / "dm2plugin.so")
        env_base = dict(env, LAMMPS_PLUGIN_PATH=str(workdir / "plugin_base"))
        base_info = file_info(base_src)
    notes = []
    t_start = time.perf_counter()

    version = subprocess.run([lmp, "-h"], env=env, capture_output=True, text=True).stdout
    mver = re.search(r"Large-scale Atomic/Molecular Massively Parallel Simulator - (.+?)\n",
                     version)
    plugin = file_info(plugin_src)
    meta = dict(
        date=datetime.datetime.now().isoformat(timespec="seconds"),
        command=" ".join([Path(sys.argv[0]).name] + (argv if argv is not None else sys.argv[1:])),
        host=platform.node(), cpu=next((ln.split(":", 1)[1].strip() for ln in
                                        Path("/proc/cpuinfo").read_text().splitlines()
                                        if ln.startswith("model name")), platform.processor()),
        ncpus=os.cpu_count(), lmp=lmp, lammps_version=mver.group(1).strip() if mver else None,
        plugin=plugin, baseline_plugin=base_info, git=git_info(), loadavg_start=os.getloadavg(),
        sizes=sizes, steps=steps, max_atom_steps=args.max_atom_steps, rounds=rounds,
        configs=configs, np2=np2, vrms=args.vrms, dt=DT, stat=args.stat,
        parameters=dict(dm2_paper=DM2_PAPER, dm2_full=DM2_FULL, lj_eps=LJ_EPS,
                        lj_sigma=LJ_SIGMA, lj_cut=LJ_CUT, kn=KN, gran_diameter=GRAN_DIAM,
                        gran_gamma_n=GRAN_GAMMA_N, bpm_bond_cut=BPM_BOND_CUT))
    print(f"bench: {meta['lammps_version']}, plugin {plugin and plugin['path']} "
          f"(sha256 {plugin and plugin['sha256']}, {plugin and plugin['mtime']}), git "
          f"{meta['git']['head']}{' (src modified)' if meta['git']['src_dirty'] else ''}")
    print(f"bench: {meta['cpu']}, {meta['ncpus']} CPUs, load average "
          f"{' '.join(f'{v:.2f}' for v in meta['loadavg_start'])}", flush=True)

    # the force check first: no point in timing wrong forces
    checks = []
    if not args.no_check:
        for model in ("paper", "full"):
            res = forcecheck.check_forces(model, env=env, lmp=lmp)
            print(forcecheck.format_result(res), flush=True)
            checks.append(res)
            fast = forcecheck.check_fastpath(model, env=env, lmp=lmp)
            print(forcecheck.format_fastpath(fast), flush=True)
            fast["kind"] = "fastpath"
            checks.append(fast)

    # geometries and cases
    cases = []
    for size in sizes:
        if "lattice" in geometries:
            nx, ny = lattice_cells(size)
            cases.append(dict(kind="lattice", size=size, nx=nx, ny=ny, natoms=2 * nx * ny,
                              label=f"hex lattice {nx} x {ny} cells"))
    if "poly" in geometries:
        poly = find_polycrystal(args, env, lmp, workdir, notes)
        if poly is not None:
            x, box = read_sphere_data(poly)
            n0 = len(x)
            lx = box["x"][1] - box["x"][0]
            ly = x[:, 1].max() - x[:, 1].min() + 1.02 * D
            meta["polycrystal"] = dict(file=file_info(poly), elements=n0)
            for size in sizes:
                if size < 0.5 * n0:
                    notes.append(f"polycrystal: size {size:g} skipped, the specimen alone has "
                                 f"{n0} elements")
                    continue
                a, b = poly_factors(n0, lx, ly, size)
                geom = dict(kind="poly", size=size, a=a, b=b,
                            label=f"polycrystal {poly.name} x {a} x {b}")
                for style in ("sphere", "hybrid"):
                    path = workdir / f"poly_{a}x{b}_{style}.data"
                    src = file_info(poly)
                    stamp = workdir / f"poly_{a}x{b}_{style}.src"
                    if not (path.is_file() and stamp.is_file()
                            and stamp.read_text() == src["sha256"]):
                        write_poly_data(x, box, a, b, 0.51 * D, style, path)
                        stamp.write_text(src["sha256"])
                    geom[f"data_{style}"] = str(path)
                geom["natoms"] = n0 * a * b
                cases.append(geom)
    for n in notes:
        print("note:", n)

    runlist = []
    for geom in cases:
        nsteps = int(max(10, min(steps, args.max_atom_steps // geom["natoms"])))
        for cfg in configs:
            variants = [cfg] + ([cfg + BASE] if env_base and cfg.startswith("dm2") else [])
            for c in variants:
                runlist.append((geom, c, 1, nsteps))
                if cfg in np2:
                    runlist.append((geom, c, 2, nsteps))
    total_as = sum(g["natoms"] * s * (2 if np_ == 2 else 1) for g, _, np_, s in runlist)
    print(f"bench: {len(runlist)} runs x {rounds} rounds, {total_as * rounds:.2e} atom-steps",
          flush=True)

    runs = []
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    done = set()
    kept = kept_sections(out)
    if args.resume and out.is_file():
        # a benchmark cut short: keep its runs (same plugin) and do the rest
        old = json.loads(out.read_text())
        if (old.get("meta", {}).get("plugin") or {}).get("sha256") == plugin["sha256"]:
            runs = old["runs"]
            done = {(r["round"], r["geometry"], r["natoms"], r["config"], r["np"]) for r in runs}
            print(f"bench: resuming {out}: {len(runs)} runs done", flush=True)
        else:
            print(f"bench: {out} ran another plugin: not resumed", flush=True)

    def save(complete, **more):
        # after every run, so that a benchmark cut short leaves what it measured
        out.write_text(json.dumps(dict(meta=meta, complete=complete, notes=notes,
                                       force_check=checks, runs=runs, **more, **kept),
                                  indent=1, default=float))

    for rnd in range(rounds):
        k = len(configs) and (rnd % len(configs))
        for geom in cases:
            mine = [r for r in runlist if r[0] is geom]
            mine = mine[k:] + mine[:k] if rnd else mine    # rotate the order each round
            for geom_, cfg, np_, nsteps in mine:
                if (rnd + 1, geom["kind"], geom["natoms"], cfg, np_) in done:
                    continue
                busy = cpu_busy()
                waited = 0.0
                while args.wait_quiet > 0 and busy > 0.2 and waited < args.wait_quiet:
                    time.sleep(2.0)
                    waited += 2.5
                    busy = cpu_busy()
                tag = f"{geom['kind']}_{geom['natoms']}_{cfg}_np{np_}_r{rnd + 1}"
                text = deck(cfg, geom, nsteps, args.seed + rnd, args.vrms)
                log, wall = run_lammps(text, workdir / tag.replace("@", "_"), np_,
                                       env_base if cfg.endswith(BASE) else env, lmp,
                                       use_mpirun=not args.no_mpirun, bind=args.bind)
                run = dict(round=rnd + 1, geometry=geom["kind"], size=geom["size"],
                           config=cfg, np=np_, wall=wall, busy_before=busy,
                           loadavg=os.getloadavg()[0],
                           workdir=str(workdir / tag.replace("@", "_")), **log)
                runs.append(run)
                save(False)
                n_as = run["natoms"] * run["steps"]
                print(f"round {rnd + 1} {geom['kind']:7s} N {run['natoms']:8d} "
                      f"{label(cfg):21s} np {np_}: Pair {pair_time(run) / n_as * 1e9:7.1f}, "
                      f"step {run['loop'] / n_as * 1e9:7.1f} ns/atom-step, wall {wall:6.1f} s, "
                      f"others busy {busy:.2f} CPUs", flush=True)

    summary, rows, marginal = report(runs, checks, notes, args.stat, f"{rounds} round(s)")
    meta["loadavg_end"] = os.getloadavg()
    meta["wall_total_s"] = time.perf_counter() - t_start
    print(f"bench: total wall {meta['wall_total_s']:.0f} s, load average at the end "
          f"{' '.join(f'{v:.2f}' for v in meta['loadavg_end'])}")
    save(True, summary=summary, ratios=rows, marginal_bytes_per_element=marginal)
    print(f"bench: wrote {out}")
    return 0 if all(c["passed"] for c in checks) else 1


if __name__ == "__main__":
    sys.exit(main())

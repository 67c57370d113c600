#!/usr/bin/env python3
"""The impact's cost against its size: wall time per element-step and memory per element of
`inputs/impact.in` itself (wall, heat, computes, dump), 2D and 3D, at ~1.5e4, 1e5 and 1e6
elements, so that a run's time and memory can be predicted from its size. Prints figures;
never a test.

The specimens are a built specimen (2D: `inputs/build_polycrystal.in`, 3D:
`build_polycrystal_3d.in`) replicated a x b (x c in 3D): periodic copies side by side in x (and
z), copies stacked along y 1.02 d apart (a gap no link spans). The grains of each copy get
molecule IDs of their own; the links are made again by `pair_style dm2 ... link/init 1.005 d`
(nearest neighbours: every contact of the built specimen links, open grain-boundary pairs
too), and the replicated specimen is written as a restart that `impact.in -var specimen`
reads. Each size is one `impact.in` run of --steps steps (default: 2e8 element-steps, at most
2000 steps), with its default outputs: the binary dump every 0.5 ns, the free-surface and
energy files.

Per run, from the run's log.lammps: Loop time / (elements x steps) in ns (the whole step, all
of the impact's work), the sections of LAMMPS's timing breakdown, LAMMPS's "Per MPI rank memory
allocation" and each rank's maximum resident set size (/usr/bin/time), per element.

    source env.sh
    python bench/impact_scale.py --specimen2d out/specimens/polycrystal_12345 \\
        --specimen3d out/specimens/polycrystal3d_12345
    python bench/impact_scale.py --report        # the table, from bench/results.json

The figures go into the section "impact_scale" of the results file (--out, default
bench/results.json, the benchmark's one results file: run_bench.py keeps the section when it
rewrites the file, and its --report prints the table after its own).
"""

import argparse
import datetime
import json
import math
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
sys.path.insert(0, str(HERE))
import run_bench  # noqa: E402  (bench/run_bench.py: parse_log, cpu_busy)

D = 1.0e-6
GAP = 1.02 * D


def read_specimen_data(path):
    """Box, Atoms (sphere: id type diameter density x y z) and the props section (id mol
    temperature) of a specimen's write_data file, by atom ID."""
    lines = Path(path).read_text().splitlines()
    box = run_bench.data_box(lines)

    def section(head):
        start = next((i for i, ln in enumerate(lines) if ln.startswith(head)), None)
        if start is None:
            raise RuntimeError(f"{path}: no '{head}' section")
        rows = []
        for ln in lines[start + 2:]:
            if not ln.strip():
                break
            rows.append(ln.split()[:7])
        return np.array(rows, dtype=float)

    atoms = section("Atoms")
    props = section("props")
    atoms = atoms[np.argsort(atoms[:, 0])]
    props = props[np.argsort(props[:, 0])]
    if not np.array_equal(atoms[:, 0], props[:, 0]):
        raise RuntimeError(f"{path}: the Atoms and props sections hold different atoms")
    body = atoms[:, 1] == 1
    return box, atoms[body], props[body]


def factors(n0, target, dim, extent):
    """Replication (a, b, c) of a specimen of n0 elements for ~target: near cubic (square)."""
    best = None
    rng = range(1, 41)
    for a in rng:
        for b in rng:
            for c in (rng if dim == 3 else (1,)):
                n = a * b * c * n0
                if n > 4 * target:
                    continue
                sides = [a * extent[0], b * extent[1]] + ([c * extent[2]] if dim == 3 else [])
                cost = 4.0 * abs(math.log(n / target)) + math.log(max(sides) / min(sides))
                if best is None or cost < best[0]:
                    best = (cost, a, b, c)
    return best[1:]


def write_replicated(box, atoms, props, dim, a, b, c, path):
    """The specimen a x b x c as a data file (2 atom types: type 2 is the impact's wall) with
    the props section of `fix props all property/atom mol temperature`."""
    xlo, xhi = box["x"]
    zlo, zhi = box["z"]
    lx, lz = float(xhi - xlo), float(zhi - zlo)
    x = atoms[:, 4:7]
    ymin, ymax = x[:, 1].min(), x[:, 1].max()
    ly = ymax - ymin + GAP
    nmol = int(props[:, 1].max())
    pos, mol, temp, diam, dens = [], [], [], [], []
    k = 0
    for i in range(a):
        for j in range(b):
            for kz in range(c):
                p = x.copy()
                p[:, 0] = (p[:, 0] - xlo) % lx + i * lx
                p[:, 1] = p[:, 1] - ymin + j * ly + D
                if dim == 3:
                    p[:, 2] = (p[:, 2] - zlo) % lz + kz * lz
                pos.append(p)
                mol.append(np.where(props[:, 1] > 0, props[:, 1] + k * nmol, 0))
                temp.append(props[:, 2])
                diam.append(atoms[:, 2])
                dens.append(atoms[:, 3])
                k += 1
    pos = np.concatenate(pos)
    n = len(pos)
    ytop = float(pos[:, 1].max()) + D
    zbox = (0.0, float(c * lz)) if dim == 3 else (zlo, zhi)
    with open(path, "w") as fh:
        fh.write(f"DM2 impact scale: specimen replicated {a} x {b} x {c} "
                 "(bench/impact_scale.py)\n\n")
        fh.write(f"{n} atoms\n2 atom types\n\n")
        fh.write(f"0 {a * lx!r} xlo xhi\n0 {ytop!r} ylo yhi\n{zbox[0]!r} {zbox[1]!r} zlo zhi\n\n")
        fh.write("Atoms # sphere\n\n")
        ids = np.arange(1, n + 1)
        np.savetxt(fh, np.column_stack([ids, np.ones(n), np.concatenate(diam),
                                        np.concatenate(dens), pos]),
                   fmt=["%d", "%d", "%.17g", "%.17g", "%.17g", "%.17g", "%.17g"])
        fh.write("\nprops # mol temperature\n\n")
        np.savetxt(fh, np.column_stack([ids, np.concatenate(mol), np.concatenate(temp)]),
                   fmt=["%d", "%d", "%.17g"])
    return n


def prep_deck(data, prefix, dim):
    """Reads the replicated data file, links the nearest neighbours, writes prefix.restart."""
    inputs = REPO / "inputs"
    al = "${alpha3}" if dim == 3 else "${alpha}"
    cn = "${cn3}" if dim == 3 else "${cn}"
    return "\n".join([
        "# bench/impact_scale.py: a replicated specimen for impact.in",
        f"include {inputs / 'copper.in'}",
        "units si", f"dimension {dim}", "boundary p s p", "atom_style sphere",
        "atom_modify map array", "comm_modify vel yes",
        "fix props all property/atom mol temperature ghost yes",
        f"read_data {data} fix props NULL props",
        f"set group all mass {'${mass3}' if dim == 3 else '${mass}'}",    # as the builders set it
        "neighbor ${skin} bin", "neigh_modify delay 0 every 1 check yes",
        "pair_style dm2 ${cutoff} link/init ${rlink}",
        f"pair_coeff * * {al} ${{m_exp}} ${{n_exp}} ${{r0}} ${{rmin}} ${{rmax}} {cn}",
        "compute X all pair dm2",
        "timestep 1.0e-11",
        "run 0 post no",
        'print "LINKS $(c_X[4])"',
        f"write_restart {prefix}.restart", ""])


def rss_files(out):
    return sorted(Path(out).glob("rss.*"))


def run_impact(prefix, out, dim, steps, np_):
    """One impact.in run of `steps` steps on np_ ranks; its log parsed."""
    out = Path(out)
    if out.exists():
        shutil.rmtree(out)
    out.mkdir(parents=True)
    lmp = shutil.which("lmp")
    rss = out / "rss"
    wrapped = ["sh", "-c", f'exec /usr/bin/time -f %M -o "{rss}.${{OMPI_COMM_WORLD_RANK:-0}}" '
               f'"{lmp}" "$@"', "lmp"]
    args = ["-in", "impact.in", "-var", "dim", str(dim), "-var", "specimen", str(prefix),
            "-var", "out", str(out / "run"), "-var", "tend", f"{steps * 1.0e-11!r}"]
    cmd = (["mpirun", "-np", str(np_), "--bind-to", "core"] if np_ > 1 else []) + wrapped + args
    busy = run_bench.cpu_busy()
    t0 = time.time()
    p = subprocess.run(cmd, cwd=REPO / "inputs", capture_output=True, text=True)
    wall = time.time() - t0
    (out / "stdout").write_text(p.stdout + p.stderr)
    if p.returncode != 0:
        raise RuntimeError(f"impact.in failed ({' '.join(cmd)}), see {out / 'stdout'}")
    res = run_bench.parse_log((out / "run" / "log.lammps").read_text())
    res["wall"] = wall
    res["busy_before"] = busy
    res["rss_mb"] = [float(f.read_text().split()[-1]) / 1024.0 for f in rss_files(out)]
    return res


def record(r, dim, n, reps, np_, specimen, results, out_json):
    r.update(dim=dim, elements=n, replicas=reps, np=np_, specimen=str(specimen))
    ns = r["loop"] / (r["natoms"] * r["steps"]) * 1e9
    r["ns_per_element_step"] = ns
    r["lammps_bytes_per_element"] = r["mem_rank_mb"][1] * np_ * 2**20 / r["natoms"]
    r["rss_bytes_per_element"] = sum(r["rss_mb"]) * 2**20 / r["natoms"]
    results.append(r)
    print(f"   {r['natoms']} atoms with the wall, {r['steps']} steps: loop "
          f"{r['loop']:.2f} s = {ns:.0f} ns per element-step (x ranks: "
          f"{ns * np_:.0f}); memory {r['lammps_bytes_per_element']:.0f} B/element "
          f"(LAMMPS), RSS {sum(r['rss_mb']):.0f} MB", flush=True)
    out_json.write_text(json.dumps(results, indent=1, default=float))


def measure(specimen, dim, sizes, steps_cap, atom_steps, nps, work, results, out_json):
    box, atoms, props = read_specimen_data(f"{specimen}.data")
    n0 = len(atoms)
    if Path(f"{specimen}.restart").is_file() and Path(f"{specimen}_summary.json").is_file():
        # the specimen as built (its own link states), for comparison with the relinked copies
        steps = int(min(steps_cap, max(100, atom_steps // n0)))
        for np_ in nps:
            print(f"impact_scale: {dim}D {n0} elements as built, {steps} steps, {np_} rank(s)",
                  flush=True)
            r = run_impact(specimen, work / f"run_{dim}d_built_np{np_}", dim, steps, np_)
            record(r, dim, n0, "as built", np_, specimen, results, out_json)
            shutil.rmtree(work / f"run_{dim}d_built_np{np_}" / "run", ignore_errors=True)
    x = atoms[:, 4:7]
    extent = [box["x"][1] - box["x"][0], np.ptp(x[:, 1]) + GAP, box["z"][1] - box["z"][0]]
    for target in sizes:
        a, b, c = factors(n0, target, dim, extent)
        tag = f"{dim}d_{a}x{b}x{c}"
        prefix = work / f"spec_{tag}"
        data = work / f"spec_{tag}.data"
        n = write_replicated(box, atoms, props, dim, a, b, c, data)
        deck = work / f"prep_{tag}.in"
        deck.write_text(prep_deck(data, prefix, dim))
        p = subprocess.run(["lmp", "-in", str(deck), "-log", str(work / f"prep_{tag}.log")],
                           cwd=work, capture_output=True, text=True)
        if p.returncode != 0:
            raise RuntimeError(f"{deck} failed:\n{p.stdout[-2000:]}{p.stderr[-2000:]}")
        links = int(float(p.stdout.split("LINKS ")[-1].split()[0]))
        Path(f"{prefix}_summary.json").write_text(json.dumps(
            {"note": f"{specimen} replicated {a} x {b} x {c} by bench/impact_scale.py"}))
        steps = int(min(steps_cap, max(100, atom_steps // n)))
        for np_ in nps:
            print(f"impact_scale: {dim}D {n} elements ({a} x {b} x {c}), {steps} steps, "
                  f"{np_} rank(s) ...", flush=True)
            r = run_impact(prefix, work / f"run_{tag}_np{np_}", dim, steps, np_)
            r["links"] = links
            record(r, dim, n, [a, b, c], np_, specimen, results, out_json)
            shutil.rmtree(work / f"run_{tag}_np{np_}" / "run", ignore_errors=True)
        for f in work.glob(f"spec_{tag}*"):
            f.unlink()


def fmt_section(section):
    """The markdown of a results file's "impact_scale" section (run_bench.py --report too)."""
    meta = section["meta"]
    return "\n".join([
        f"The impact's cost by size (`bench/impact_scale.py`, {meta['date']}, git "
        f"{meta['git']}; `{meta['command']}`):", "", report(section["runs"])])


def report(results):
    """The table of the runs, and the marginal memory per element (the RSS slope between the
    smallest and the largest replicated size of each dimension and rank count)."""
    lines = ["| dim | specimen | elements | ranks | steps | ns / element-step | x ranks | "
             "Pair % | Output % | LAMMPS B/element | RSS B/element |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in results:
        sec = r["sections"]
        reps = r["replicas"]
        spec = reps if isinstance(reps, str) else " x ".join(map(str, reps[:r["dim"]]))
        lines.append(
            f"| {r['dim']}D | {spec} | {r['natoms']:,} | {r['np']} | {r['steps']} | "
            f"{r['ns_per_element_step']:.0f} | {r['ns_per_element_step'] * r['np']:.0f} | "
            f"{100 * sec.get('Pair', 0) / r['loop']:.0f} | "
            f"{100 * sec.get('Output', 0) / r['loop']:.1f} | "
            f"{r['lammps_bytes_per_element']:.0f} | {r['rss_bytes_per_element']:.0f} |")
    groups = {}
    for r in results:
        if not isinstance(r["replicas"], str):
            groups.setdefault((r["dim"], r["np"]), []).append(r)
    for (dim, np_), rs in sorted(groups.items()):
        lo, hi = min(rs, key=lambda r: r["natoms"]), max(rs, key=lambda r: r["natoms"])
        if hi["natoms"] > lo["natoms"]:
            slope = (sum(hi["rss_mb"]) - sum(lo["rss_mb"])) * 2**20 / (hi["natoms"] - lo["natoms"])
            lines.append(f"\n{dim}D, {np_} rank(s): resident memory grows by {slope:.0f} bytes per "
                         f"element ({lo['natoms']:,} to {hi['natoms']:,} elements)")
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog=__doc__.split("\n\n", 1)[1])
    ap.add_argument("--specimen2d", help="prefix of a 2D specimen (prefix.data)")
    ap.add_argument("--specimen3d", help="prefix of a 3D specimen (prefix.data)")
    ap.add_argument("--sizes", nargs="+", type=float, default=[1.5e4, 1e5, 1e6])
    ap.add_argument("--steps", type=int, default=2000, help="at most this many steps a run")
    ap.add_argument("--atom-steps", type=float, default=2e8,
                    help="element-steps a run (fewer steps at large sizes; at least 100)")
    ap.add_argument("--np", nargs="+", type=int, default=[1, 2], dest="nps")
    ap.add_argument("--workdir", default=str(HERE / "work" / "impact_scale"))
    ap.add_argument("--out", default=str(HERE / "results.json"),
                    help="results file: its section 'impact_scale' is written (default "
                    "bench/results.json; the rest of the file is kept)")
    ap.add_argument("--report", nargs="?", const=str(HERE / "results.json"), metavar="JSON",
                    help="print the table of a results file (default bench/results.json)")
    args = ap.parse_args(argv)
    if args.report:
        res = json.loads(Path(args.report).read_text())
        if "impact_scale" not in res:
            ap.error(f"--report: {args.report} has no section 'impact_scale'")
        print(fmt_section(res["impact_scale"]))
        return 0
    if not (args.specimen2d or args.specimen3d):
        ap.error("give --specimen2d and/or --specimen3d")
    for opt, spec in (("--specimen2d", args.specimen2d), ("--specimen3d", args.specimen3d)):
        if spec and not Path(f"{spec}.data").is_file():
            ap.error(f"{opt}: {spec}.data does not exist")
    work = Path(args.workdir).resolve()
    work.mkdir(parents=True, exist_ok=True)
    out_json = Path(args.out)
    runs = []
    partial = work / "runs.json"
    t0 = time.time()
    for dim, spec in ((2, args.specimen2d), (3, args.specimen3d)):
        if spec:
            measure(Path(spec).resolve(), dim, args.sizes, args.steps, args.atom_steps,
                    args.nps, work, runs, partial)
    git = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=REPO, capture_output=True,
                         text=True).stdout.strip()
    section = {
        "meta": {"date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
                 "git": git,
                 "command": " ".join(["python bench/impact_scale.py"] + list(argv or sys.argv[1:])),
                 "host_cpus": os.cpu_count(), "seconds": round(time.time() - t0, 1)},
        "runs": runs}
    try:
        res = json.loads(out_json.read_text())
    except (OSError, ValueError):
        res = {}
    res["impact_scale"] = section
    out_json.write_text(json.dumps(res, indent=1, default=float))
    print(fmt_section(section))
    print(f"impact_scale: wrote {out_json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

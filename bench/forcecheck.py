"""Check the forces of `pair_style dm2` against an independent numpy computation.

This is the "forces agree with the unoptimised path" check of issue 8: whoever changes
lammps-pkg-dm2/src/pair_dm2.cpp or dm2_law.cpp for speed runs it before and after. The reference
here is written from the equations of doc/pair_dm2.rst (Eq. 5 and Eq. 6 of Yano & Horie 1999),
not from the C++, and uses the general powers (no m = 1, n = 2 fast path):

    F(r) = alpha m n / (r0 (n - m)) [ (r/r0)^-(n+1) - (r/r0)^-(m+1) ]    (positive = repulsion)
    v_s  = v_j - v_i - (q_ji w_j + q_ij w_i) x n,  q_ij = r R_i / (R_i + R_j),  q_ji = r - q_ij
    f_i  = (f_Dn - F) n + c_t v_t,  f_Dn = c_n (v_s . n),  f_j = -f_i
    (an unlinked contact's f_Dn at most F: it never pulls, pair_style dm2 contact/damping
    limited, the default)
    t_i  = q_ij n x (c_t v_t),  t_j = q_ji n x (c_t v_t)

A pair is linked at the first run if r < rlink (pair_style dm2 ... link/init rlink) or
r <= rmin; a linked pair feels F in tension and compression, an unlinked one only for r <= r0.
For links with a tension yield plateau (`rs`, `tmelt`), the tensile force is capped at
-F(rs) (1 - T/tmelt), T the mean of the two element temperatures.

The check, on a small periodic 2D dense hexagonal lattice whose elements are displaced at random
(amplitude dispA), with random (gaussian, ~20 m/s) velocities:

1. "setup": `run 0` makes the links (link/init) and the forces at the setup of the first run;
2. "displaced": every element is displaced again at random (amplitude dispB) and `run 0` again:
   links stretched beyond rmax break, pairs that were not linked come into contact (repulsive
   branch only), links in tension reach the yield cap; the numpy side follows the link set
   (the style's counters of links, formed and broken links must agree with it);
3. "after N steps" (paper model): `run N` then `run 0`, so that the forces and velocities in the
   dump belong together, with the link set of 2, which must not change during the run.

Model "paper" (central force + central damping: the paper's impact runs, link/init 1.005 r0)
checks 1-3; model "full" (adds ct, kt, gammay, gammares, mu, rs, tmelt; random angular velocities
and element temperatures of 300-900 K; link/init 0.9995 r0, so that about half the neighbours
are only in contact) checks 1-2, where the shear and friction springs are still zero (each `run 0`
is a setup: no increment of the tangential displacement). The history-dependent terms (springs,
plastic values) are covered by the pair-law tests, not here.

Usage (after `source env.sh`):

    python bench/forcecheck.py                 # both models, prints the max relative difference
    python -c "from bench.forcecheck import check_forces; print(check_forces('paper'))"

check_forces() returns a dict; its 'max_rel' is max_i |F_i(lammps) - F_i(numpy)| / s_i with
s_i = sum over the pairs of i of |f_ij| (the scale of the round-off of a sum of pair forces),
and 'passed' is max_rel (forces and torques) < tol (1e-10; round-off gives ~1e-15).
"""

import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
KB = 1.380649e-23

# copper, as in the benchmark (issue 8) and inputs/copper.in
D = 1.0e-6
MASS = 7.734e-9                       # kg per metre of depth, rho0 (sqrt(3)/2) d^2
PAPER = dict(alpha=54.23e-3, m=1.0, n=2.0, r0=1.0e-6, rmin=0.9e-6, rmax=1.01e-6, cn=25.9)
FULL_EXTRA = dict(ct=5.0, kt=5.0e10, gammay=0.002, gammares=0.01, mu=0.3, rs=1.008e-6,
                  tmelt=1358.0)
CUTOFF = 1.1e-6
RLINK = {"paper": 1.005e-6, "full": 0.9995e-6}
# random displacements (m) of the setup and of the displaced configuration
DISP = {"paper": (2.0e-9, 1.0e-9), "full": (2.0e-9, 6.0e-9)}


def dm2_env():
    """os.environ as after `source env.sh` (read from env.sh when it was not sourced)."""
    env = dict(os.environ)
    if env.get("LAMMPS_PLUGIN_PATH") and env.get("DM2_LAMMPS_INSTALL"):
        return env
    env_sh = REPO / "env.sh"
    if not env_sh.is_file():
        raise RuntimeError(f"{env_sh} is missing: run tools/setup")
    out = subprocess.run(["bash", "-c", 'source "$1" && env -0', "bash", str(env_sh)],
                         check=True, capture_output=True).stdout.decode()
    return dict(item.split("=", 1) for item in out.split("\0") if "=" in item)


def lmp_command(env, np_=1, lmp=None):
    """[mpirun -np N] lmp, from the PATH of env."""
    exe = lmp or shutil.which("lmp", path=env["PATH"])
    if exe is None:
        raise RuntimeError("no lmp on PATH: source env.sh")
    if np_ > 1:
        mpirun = shutil.which("mpirun", path=env["PATH"])
        return [mpirun, "-np", str(np_), "--bind-to", "none", exe]
    return [exe]


def coeff_string(c):
    s = f"{c['alpha']} {c['m']:g} {c['n']:g} {c['r0']} {c['rmin']} {c['rmax']} {c['cn']}"
    for key in ("ct", "kt", "gammay", "gammares", "mu", "rs", "tmelt"):
        if key in c:
            s += f" {key} {c[key]}"
    return s


# ------------------------------------------------------------------------------------------
# numpy reference


def central_force(r, c):
    """Eq. (5), general powers; positive = repulsion."""
    x = r / c["r0"]
    m, n = c["m"], c["n"]
    return c["alpha"] * m * n / (c["r0"] * (n - m)) * (x ** -(n + 1.0) - x ** -(m + 1.0))


def pairs_within(x, box, periodic, cutoff):
    """All pairs i < j closer than cutoff (minimum image): i, j, del = x_j - x_i, r."""
    d = x[None, :, :] - x[:, None, :]
    for k in range(3):
        if periodic[k]:
            d[:, :, k] -= box[k] * np.round(d[:, :, k] / box[k])
    r = np.sqrt((d * d).sum(axis=2))
    i, j = np.nonzero(np.triu(r < cutoff, 1))
    return i, j, d[i, j], r[i, j]


def reference_forces(atoms, box, periodic, c, linked_pairs, cutoff=CUTOFF):
    """Forces, torques and scales s_i of pair dm2 at the setup of a run (zero springs).

    atoms: dict of arrays id, x (N,3), v, omega, radius, temperature (or None).
    linked_pairs: set of (id_a, id_b), id_a < id_b, of linked pairs.
    """
    x, v, w, rad, ids = atoms["x"], atoms["v"], atoms["omega"], atoms["radius"], atoms["id"]
    temp = atoms.get("temperature")
    N = len(ids)
    f = np.zeros((N, 3))
    t = np.zeros((N, 3))
    scale = np.zeros(N)
    i, j, dl, r = pairs_within(x, box, periodic, cutoff)
    a, b = np.minimum(ids[i], ids[j]), np.maximum(ids[i], ids[j])
    linked = np.array([(int(p), int(q)) in linked_pairs for p, q in zip(a, b)], dtype=bool)
    active = linked | (r <= c["r0"])
    i, j, dl, r, linked = i[active], j[active], dl[active], r[active], linked[active]
    nv = dl / r[:, None]
    qi = r * rad[i] / (rad[i] + rad[j])
    qj = r - qi
    wsum = qj[:, None] * w[j] + qi[:, None] * w[i]
    vs = v[j] - v[i] - np.cross(wsum, nv)
    vn = (vs * nv).sum(axis=1)
    vt = vs - vn[:, None] * nv
    fc = central_force(r, c)
    if "rs" in c or "tmelt" in c:
        fys = -central_force(c.get("rs", c["rmax"]), c)
        if c.get("tmelt", 0.0) > 0.0:
            tp = 0.5 * (temp[i] + temp[j])
            cap = fys * np.clip(1.0 - tp / c["tmelt"], 0.0, None)
        else:
            cap = np.full_like(r, fys)
        capped = linked & (fc < 0.0) & (-fc > cap)
        fc = np.where(capped, -cap, fc)
    ct = c.get("ct", 0.0)
    ftan = ct * vt
    fdn = c["cn"] * vn
    fdn = np.where(linked, fdn, np.minimum(fdn, fc))    # contact/damping limited
    fi = (fdn - fc)[:, None] * nv + ftan
    nxf = np.cross(nv, ftan)
    np.add.at(f, i, fi)
    np.add.at(f, j, -fi)
    np.add.at(t, i, qi[:, None] * nxf)
    np.add.at(t, j, qj[:, None] * nxf)
    mag = np.sqrt((fi * fi).sum(axis=1))
    np.add.at(scale, i, mag)
    np.add.at(scale, j, mag)
    tmag = np.sqrt((nxf * nxf).sum(axis=1))
    tscale = np.zeros(N)
    np.add.at(tscale, i, qi * tmag)
    np.add.at(tscale, j, qj * tmag)
    return dict(f=f, t=t, scale=scale, tscale=tscale, npairs=int(len(r)),
                nlinked=int(linked.sum()), ncontact=int((~linked).sum()),
                ncapped=int(capped.sum()) if "rs" in c else 0)


def _pair_keys(atoms, box, periodic):
    i, j, _, r = pairs_within(atoms["x"], box, periodic, CUTOFF)
    ids = atoms["id"]
    keys = [(int(min(ids[p], ids[q])), int(max(ids[p], ids[q]))) for p, q in zip(i, j)]
    return keys, r


def linked_set(atoms, box, periodic, c, rlink):
    """Links made at the first run: r < rlink (link/init) or r <= rmin."""
    keys, r = _pair_keys(atoms, box, periodic)
    return {k for k, rr in zip(keys, r) if rr < rlink or rr <= c["rmin"]}


def update_links(links, atoms, box, periodic, c):
    """Table I at a new configuration: links beyond rmax break, pairs at r <= rmin link.

    Returns (new link set, number broken, number formed).
    """
    keys, r = _pair_keys(atoms, box, periodic)
    dist = dict(zip(keys, r))
    broken = {k for k in links if dist.get(k, np.inf) > c["rmax"]}
    formed = {k for k, rr in dist.items() if k not in links and rr <= c["rmin"]}
    return (links - broken) | formed, len(broken), len(formed)


def read_dump(path):
    """A LAMMPS text dump of one snapshot, sorted by id: dict of numpy arrays + box."""
    lines = Path(path).read_text().splitlines()
    k = lines.index("ITEM: NUMBER OF ATOMS")
    natoms = int(lines[k + 1])
    kb = next(n for n, s in enumerate(lines) if s.startswith("ITEM: BOX BOUNDS"))
    periodic = [flag == "pp" for flag in lines[kb].split()[3:6]]
    lo_hi = np.array([[float(s) for s in lines[kb + 1 + d].split()[:2]] for d in range(3)])
    ka = next(n for n, s in enumerate(lines) if s.startswith("ITEM: ATOMS"))
    cols = lines[ka].split()[2:]
    data = np.array([[float(s) for s in ln.split()] for ln in lines[ka + 1:ka + 1 + natoms]])
    col = {name: data[:, n] for n, name in enumerate(cols)}
    atoms = dict(
        id=col["id"].astype(int),
        x=np.stack([col["x"], col["y"], col["z"]], axis=1),
        v=np.stack([col["vx"], col["vy"], col["vz"]], axis=1),
        omega=np.stack([col["omegax"], col["omegay"], col["omegaz"]], axis=1),
        radius=col["radius"],
        f=np.stack([col["fx"], col["fy"], col["fz"]], axis=1),
        tq=np.stack([col["tqx"], col["tqy"], col["tqz"]], axis=1),
        temperature=col.get("c_pT"),
    )
    return atoms, lo_hi[:, 1] - lo_hi[:, 0], periodic


def compare(atoms, ref):
    """Max relative differences of forces and torques (see the module docstring)."""
    df = np.sqrt(((atoms["f"] - ref["f"]) ** 2).sum(axis=1))
    dt = np.sqrt(((atoms["tq"] - ref["t"]) ** 2).sum(axis=1))
    s = np.where(ref["scale"] > 0.0, ref["scale"], 1.0)
    ts = np.where(ref["tscale"] > 0.0, ref["tscale"], 1.0)
    out = dict(max_rel_force=float((df / s).max()),
               max_abs_force=float(df.max()),
               max_force=float(np.sqrt((ref["f"] ** 2).sum(axis=1)).max()),
               max_rel_torque=float((dt / ts).max()),
               max_abs_torque=float(dt.max()),
               max_torque=float(np.sqrt((ref["t"] ** 2).sum(axis=1)).max()))
    out["max_rel"] = max(out["max_rel_force"], out["max_rel_torque"])
    return out


# ------------------------------------------------------------------------------------------
# the LAMMPS side


def check_deck(model, nx, ny, steps, seed, vrms, disp_a, disp_b):
    c = dict(PAPER)
    if model == "full":
        c.update(FULL_EXTRA)
    elif model != "paper":
        raise ValueError(f"model must be 'paper' or 'full', not {model!r}")
    T = MASS * vrms * vrms / (2.0 * KB)
    dump = ("write_dump all custom {name} id radius x y z vx vy vz omegax omegay omegaz "
            "fx fy fz tqx tqy tqz c_pT modify format float %.17g sort id\n")
    counters = 'print "DM2CHECK{n} $(c_dm2[2]) $(c_dm2[3]) $(c_dm2[4])"\n'
    deck = f"""# pair dm2 force check ({model}), written by bench/forcecheck.py
units si
dimension 2
boundary p p p
atom_style sphere
atom_modify map array
comm_modify vel yes
lattice custom {D} a1 1 0 0 a2 0 {math.sqrt(3.0)!r} 0 a3 0 0 1 basis 0 0 0 basis 0.5 0.5 0
region box block 0 {nx} 0 {ny} -0.5 0.5
create_box 1 box
create_atoms 1 box
set type 1 mass {MASS}
set type 1 diameter {D}
displace_atoms all random {disp_a} {disp_a} 0 {seed} units box
fix T all property/atom temperature ghost yes
variable Tset atom 300+600*random(0,1,{seed + 1})
set group all temperature {'v_Tset' if model == 'full' else 300}
velocity all create {T!r} {seed + 2} dist gaussian units box
"""
    if model == "full":
        deck += f"variable wz atom normal(0,{2.0 * vrms / D},{seed + 3})\n"
        deck += "set group all omega 0 0 v_wz\n"
    deck += f"""pair_style dm2 {CUTOFF} link/init {RLINK[model]}
pair_coeff 1 1 {coeff_string(c)}
neighbor 2.0e-7 bin
neigh_modify delay 0 every 1 check yes
fix nve all nve/sphere disc
fix 2d all enforce2d
compute dm2 all pair dm2
compute pT all property/atom temperature
thermo_style custom step c_dm2[2] c_dm2[3] c_dm2[4]
timestep 1.0e-11
run 0
""" + counters.format(n=0) + dump.format(name="setup.txt")
    deck += (f"displace_atoms all random {disp_b} {disp_b} 0 {seed + 4} units box\n"
             "run 0 post no\n" + counters.format(n=1) + dump.format(name="displaced.txt"))
    if steps > 0:
        deck += (f"run {steps} post no\nrun 0 post no\n" + counters.format(n=2)
                 + dump.format(name="after.txt"))
    return c, deck


def _counters(text, tag):
    for line in text.splitlines():
        if line.startswith(tag + " "):
            return [float(s) for s in line.split()[1:4]]
    raise RuntimeError(f"no {tag} line in the LAMMPS output")


def check_forces(model="paper", nx=12, ny=7, steps=20, np_=1, seed=4711, vrms=20.0,
                 disp=None, tol=1.0e-10, workdir=None, lmp=None, env=None, keep=False):
    """Run pair dm2 and the numpy reference on one configuration; return the differences.

    model: 'paper' or 'full'; nx x ny cells of 2 elements; steps: for 'paper', also compare
    after that many steps (0: no such snapshot; 'full' has none). np_: MPI ranks.
    disp: (dispA, dispB) random displacements (m), default DISP[model]. lmp: the executable
    (default: lmp on the PATH of env). env: environment (default: that of env.sh).
    workdir: where to run (default: a temporary folder, removed unless keep).
    Raises RuntimeError if LAMMPS fails.
    """
    env = env or dm2_env()
    disp_a, disp_b = DISP[model] if disp is None else disp
    if model == "full":
        steps = 0
    c, deck = check_deck(model, nx, ny, steps, seed, vrms, disp_a, disp_b)
    tmp = None
    if workdir is None:
        tmp = tempfile.mkdtemp(prefix=f"dm2check_{model}_")
        workdir = tmp
    workdir = Path(workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    (workdir / "check.in").write_text(deck)
    cmd = lmp_command(env, np_, lmp) + ["-nocite", "-in", "check.in", "-log", "log.lammps"]
    proc = subprocess.run(cmd, cwd=workdir, env=env, capture_output=True, text=True,
                          timeout=600)
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed in {workdir}:\n{proc.stdout[-3000:]}"
                           f"\n{proc.stderr[-2000:]}")
    result = dict(model=model, nx=nx, ny=ny, np=np_, seed=seed, steps=steps, tol=tol,
                  coeffs=c, rlink=RLINK[model], disp=[disp_a, disp_b], snapshots=[])
    snaps = [("setup", "setup.txt"), ("displaced", "displaced.txt")]
    if steps > 0:
        snaps.append((f"after {steps} steps", "after.txt"))
    links = None
    nbreak_exp = nform_exp = 0
    for n, (label, name) in enumerate(snaps):
        atoms, box, periodic = read_dump(workdir / name)
        if links is None:
            links = linked_set(atoms, box, periodic, c, RLINK[model])
        elif n == 1:
            links, nb, nf = update_links(links, atoms, box, periodic, c)
            nbreak_exp += nb
            nform_exp += nf
        # n == 2: the link set of the displaced configuration, unchanged by the run
        ref = reference_forces(atoms, box, periodic, c, links)
        nbreak, nformed, nlinks = _counters(proc.stdout, f"DM2CHECK{n}")
        snap = dict(label=label, natoms=int(len(atoms["id"])), npairs=ref["npairs"],
                    nlinked_numpy=ref["nlinked"], nlinks_lammps=int(nlinks),
                    ncapped=ref["ncapped"], ncontact=ref["ncontact"],
                    broken_lammps=int(nbreak), broken_numpy=nbreak_exp,
                    formed_lammps=int(nformed), formed_numpy=nform_exp)
        snap.update(compare(atoms, ref))
        snap["links_agree"] = (snap["nlinked_numpy"] == snap["nlinks_lammps"]
                               and nbreak == nbreak_exp and nformed == nform_exp)
        result["snapshots"].append(snap)
    result["max_rel"] = max(s["max_rel"] for s in result["snapshots"])
    result["passed"] = bool(result["max_rel"] < tol
                            and all(s["links_agree"] for s in result["snapshots"]))
    if tmp and not keep:
        shutil.rmtree(tmp, ignore_errors=True)
    else:
        result["workdir"] = str(workdir)
    return result


def check_fastpath(model="paper", nx=12, ny=7, steps=20, np_=1, seed=4711, vrms=20.0,
                   tol=1.0e-10, lmp=None, env=None):
    """The inline loop of pair dm2 against its general law ("the unoptimised path"): the deck
    of check_forces() (setup, random displacement, then `steps` steps of a run, in which the
    shear and friction springs of the full model grow), once with `pair_style dm2 ...
    fastpath yes` (the default) and once with `fastpath no`; forces and torques of the last
    step of the run (a step of the run, not a setup: the inline loop at work) compared per
    element relative to the largest force (torque) of the run. Returns a dict with max_rel
    and passed (max_rel < tol; the two paths differ by round-off, ~1e-15)."""
    env = env or dm2_env()
    disp_a, disp_b = DISP[model]
    frames = {}
    for fast in ("yes", "no"):
        _, deck = check_deck(model, nx, ny, 0, seed, vrms, disp_a, disp_b)
        deck = deck.replace(f"pair_style dm2 {CUTOFF} ", f"pair_style dm2 {CUTOFF} fastpath {fast} ")
        deck += (f"dump fp all custom {steps} run.txt id fx fy fz tqx tqy tqz\n"
                 "dump_modify fp format float %.17g sort id\n"
                 f"run {steps} post no\n")
        work = Path(tempfile.mkdtemp(prefix=f"dm2fast_{model}_{fast}_"))
        (work / "check.in").write_text(deck)
        cmd = lmp_command(env, np_, lmp) + ["-nocite", "-in", "check.in", "-log", "log.lammps"]
        proc = subprocess.run(cmd, cwd=work, env=env, capture_output=True, text=True,
                              timeout=600)
        if proc.returncode != 0:
            raise RuntimeError(f"{' '.join(cmd)} failed in {work}:\n{proc.stdout[-3000:]}")
        lines = (work / "run.txt").read_text().splitlines()
        last = max(n for n, l in enumerate(lines) if l.startswith("ITEM: TIMESTEP"))
        ka = next(n for n in range(last, len(lines)) if lines[n].startswith("ITEM: ATOMS"))
        frames[fast] = np.array([[float(v) for v in l.split()] for l in lines[ka + 1:]])
        shutil.rmtree(work, ignore_errors=True)
    a, b = frames["yes"], frames["no"]
    if not np.array_equal(a[:, 0], b[:, 0]):
        raise RuntimeError("the two runs dumped different elements")
    fscale = np.sqrt((b[:, 1:4] ** 2).sum(axis=1)).max()
    tscale = np.sqrt((b[:, 4:7] ** 2).sum(axis=1)).max()
    rel_f = float(np.sqrt(((a[:, 1:4] - b[:, 1:4]) ** 2).sum(axis=1)).max() / fscale)
    rel_t = (float(np.sqrt(((a[:, 4:7] - b[:, 4:7]) ** 2).sum(axis=1)).max() / tscale)
             if tscale > 0 else 0.0)
    res = dict(model=model, np=np_, steps=steps, natoms=int(len(a)), max_rel_force=rel_f,
               max_rel_torque=rel_t, max_rel=max(rel_f, rel_t), tol=tol)
    res["passed"] = bool(res["max_rel"] < tol)
    return res


def format_fastpath(res):
    return (f"fast path {res['model']:5s} np {res['np']}: {res['natoms']} elements, step "
            f"{res['steps']} of a run, inline loop vs general law: max rel diff force "
            f"{res['max_rel_force']:.2e} torque {res['max_rel_torque']:.2e} (tol "
            f"{res['tol']:.0e}) -> {'PASS' if res['passed'] else 'FAIL'}")


def format_result(res):
    lines = []
    for s in res["snapshots"]:
        lines.append(
            f"force check {res['model']:5s} np {res['np']} {s['label']:>15s}: {s['natoms']} "
            f"elements, {s['npairs']} pairs ({s['nlinked_numpy']} linked, lammps "
            f"{s['nlinks_lammps']}, {s['ncontact']} contacts, {s['ncapped']} at the tension cap; "
            f"broken {s['broken_lammps']}/{s['broken_numpy']}), max rel diff force "
            f"{s['max_rel_force']:.2e} torque {s['max_rel_torque']:.2e}")
    lines.append(f"force check {res['model']}: max relative difference {res['max_rel']:.2e} "
                 f"(tol {res['tol']:.0e}) -> {'PASS' if res['passed'] else 'FAIL'}")
    return "\n".join(lines)


def main(argv=None):
    import argparse
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--model", choices=["paper", "full", "both"], default="both")
    ap.add_argument("--nx", type=int, default=12)
    ap.add_argument("--ny", type=int, default=7)
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--keep", action="store_true", help="keep the work folder (printed)")
    ap.add_argument("--np", type=int, default=1, dest="np_")
    ap.add_argument("--json", help="write the results here")
    args = ap.parse_args(argv)
    models = ["paper", "full"] if args.model == "both" else [args.model]
    results = [check_forces(m, nx=args.nx, ny=args.ny, steps=args.steps, np_=args.np_,
                            keep=args.keep)
               for m in models]
    for res in results:
        print(format_result(res))
        if "workdir" in res:
            print(f"  work folder: {res['workdir']}")
    fast = [check_fastpath(m, nx=args.nx, ny=args.ny, steps=max(args.steps, 1), np_=args.np_)
            for m in models]
    for res in fast:
        print(format_fastpath(res))
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=1))
    return 0 if all(r["passed"] for r in results + fast) else 1


if __name__ == "__main__":
    sys.exit(main())

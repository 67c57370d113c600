"""Synthetic DM2 runs with known answers, for the tests and for trying the analyses out.

Everything here writes what the impact decks write (a LAMMPS custom dump with the impact
columns, ``run.json``, ``fs_grains.txt``, ``breaks.dump``), so the readers are exercised too:

* :func:`hex_lattice` — element centres of a dense hexagonal packing (1 um elements);
* :func:`voronoi_grains` — grain (molecule) ids from random seeds, periodic in x;
* :func:`lamb_oseen_field` — Lamb-Oseen vortices of known centre and core radius in a uniform
  flow;
* :func:`write_dump`, :func:`write_run_json`, :func:`write_fs_grains`, :func:`write_breaks`,
  :func:`write_complete` (the ``complete.json`` marker of a run that reached its end);
* :func:`step_front_run` — a plane-ish step front moving at a known U_s;
* :func:`demo_run` — a synthetic polycrystal run with a front, vortices, free-surface grains of
  known spread and ejecta (no stress columns), with its known answers;
* :func:`TINY_DECK` — a small real LAMMPS deck (single-crystal blocks on a frozen wall) that
  writes a run directory of the impact decks' schema.
"""

import gzip
import json
import math
from pathlib import Path

import numpy as np

from .copper import COPPER

D = COPPER.d
MASS = COPPER.mass

DUMP_COLUMNS = ("id", "mol", "type", "x", "y", "z", "vx", "vy", "vz", "omegaz", "temp",
                "sxx", "sxy", "syx", "syy", "press", "links")


def hex_lattice(nx, ny, d=D, y0=0.0):
    """Centres of an nx x ny (cells of d x sqrt(3) d, two elements each) hexagonal packing.

    Returns (2 nx ny, 2) positions, rows along x; the width nx d is periodic.
    """
    i, j = np.meshgrid(np.arange(nx), np.arange(ny), indexing="xy")
    a = np.stack([i * d, y0 + j * math.sqrt(3) * d], axis=-1).reshape(-1, 2)
    b = a + [0.5 * d, 0.5 * math.sqrt(3) * d]
    pos = np.concatenate([a, b])
    return pos[np.lexsort((pos[:, 0], pos[:, 1]))]


def voronoi_grains(pos, n_grains, width, rng):
    """Grain ids 1..n_grains: nearest of n_grains random seeds (periodic in x)."""
    lo, hi = pos.min(axis=0), pos.max(axis=0)
    seeds = rng.uniform(lo, hi, size=(n_grains, 2))
    dx = np.mod(pos[:, None, 0] - seeds[None, :, 0] + width / 2, width) - width / 2
    dy = pos[:, None, 1] - seeds[None, :, 1]
    return np.argmin(dx * dx + dy * dy, axis=1) + 1


def lamb_oseen_field(pos, vortices, background=(0.0, 0.0), width=None):
    """Velocity at ``pos`` of Lamb-Oseen vortices in a uniform flow ``background``.

    ``vortices``: iterable of (x0, y0, core_radius, peak circumferential velocity, sign); the
    peak v_theta is at r = 1.1209 r_c. Periodic images in x are added when ``width`` is given.
    """
    from .analysis.vortices import LAMB_OSEEN_VMAX, lamb_oseen

    vel = np.zeros_like(pos, dtype=np.float64) + np.asarray(background, dtype=np.float64)
    shifts = (0.0,) if width is None else (-width, 0.0, width)
    for x0, y0, rc, vmax, sign in vortices:
        circulation = sign * vmax * 2 * np.pi * rc / LAMB_OSEEN_VMAX
        for s in shifts:
            u, v = lamb_oseen(pos[:, 0] - x0 - s, pos[:, 1] - y0, circulation, rc)
            vel[:, 0] += u
            vel[:, 1] += v
    return vel


def write_dump(path, frames, box, columns=DUMP_COLUMNS):
    """Write a LAMMPS custom dump (gzipped if ``path`` ends in .gz).

    ``frames``: iterable of (step, dict column -> (N,) array); missing columns of ``columns``
    are written as 0 (``id`` as 1..N, ``type`` 1). ``box``: (xlo, xhi, ylo, yhi).
    """
    path = Path(path)
    opener = gzip.open if path.suffix == ".gz" else open
    with opener(path, "wt") as f:
        for step, data in frames:
            n = len(next(iter(data.values())))
            cols = []
            for c in columns:
                if c in data:
                    cols.append(np.asarray(data[c]))
                elif c == "id":
                    cols.append(np.arange(1, n + 1))
                elif c in ("type", "mol"):
                    cols.append(np.ones(n, dtype=int))
                else:
                    cols.append(np.zeros(n))
            f.write(f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n{n}\n")
            f.write(f"ITEM: BOX BOUNDS pp ss pp\n{box[0]:.16e} {box[1]:.16e}\n"
                    f"{box[2]:.16e} {box[3]:.16e}\n-5e-07 5e-07\n")
            f.write("ITEM: ATOMS " + " ".join(columns) + "\n")
            ints = {"id", "mol", "type", "links"}
            fmt = " ".join("%d" if c in ints else "%.9g" for c in columns)
            table = np.column_stack([c.astype(np.float64) for c in cols])
            np.savetxt(f, table, fmt=fmt)


def write_run_json(path, **params):
    """Write ``run.json`` with the given keys (see :class:`dm2tools.rundir.RunParams`)."""
    Path(path).write_text(json.dumps(params, indent=2) + "\n")


def write_fs_grains(path, steps, grains, vy, counts=None):
    """Write a ``fix ave/chunk`` file (``compress yes`` layout) of per-grain mean vy."""
    counts = np.full(len(grains), 10) if counts is None else counts
    with open(path, "w") as f:
        f.write("# Chunk-averaged data for fix fs and group top\n"
                "# Timestep Number-of-chunks Total-count\n# Chunk OrigID Ncount vy\n")
        for step, row in zip(steps, vy):
            f.write(f"{step} {len(grains)} {int(np.sum(counts))}\n")
            for k, (g, c, val) in enumerate(zip(grains, counts, row), start=1):
                f.write(f"  {k} {g} {c} {val:.9g}\n")


#: copper and the 1 um elements, the run.json keys every analysis needs besides v, dt,
#: dump_every, n_steps, width and y_wall (see dm2tools.rundir.REQUIRED_KEYS)
MATERIAL_KEYS = {"d": D, "rho0": COPPER.rho0, "c0": COPPER.c0, "s": COPPER.s}


def write_complete(path, last_step, resumed=0):
    """Write the ``complete.json`` marker the impact decks write last (via a .tmp file renamed,
    as they do): the run reached step ``last_step`` (= run.json's n_steps)."""
    path = Path(path)
    folder = path if path.is_dir() else path.parent
    tmp = folder / "complete.json.tmp"
    tmp.write_text(json.dumps({"complete": True, "last_step": int(last_step),
                               "resumed": int(resumed)})
                   + "\n")
    tmp.replace(folder / "complete.json")


def write_breaks(path, events, box=(0, 1, 0, 1), every=None, n_steps=None):
    """Write a ``dump local`` of broken links: events (step, dict of BREAK_COLUMNS arrays).

    With ``every`` and ``n_steps``, a block (empty unless in ``events``) at every multiple of
    ``every`` up to n_steps, as LAMMPS writes them."""
    if every is not None and n_steps is not None:
        given = dict(events)
        events = [(st, given.get(st)) for st in range(0, n_steps + 1, every)]
        extra = sorted(set(given) - {st for st, _ in events})
        if extra:
            raise ValueError(f"break steps {extra} are not multiples of {every} <= {n_steps}")
    with open(path, "w") as f:
        for step, ev in events:
            n = len(ev["time"]) if ev else 0
            f.write(f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ENTRIES\n{n}\n"
                    f"ITEM: BOX BOUNDS pp ss pp\n{box[0]} {box[1]}\n{box[2]} {box[3]}\n"
                    "-5e-07 5e-07\nITEM: ENTRIES time id1 id2 x y z gb kind\n")
            for k in range(n):
                f.write(" ".join(f"{ev[c][k]:.9g}" for c in
                                 ("time", "id1", "id2", "x", "y", "z", "gb", "kind")) + "\n")


def step_front_run(path, v=89.0, us=4000.0, nx=24, ny=30, wobble=3e-6, wavelength=None,
                   width_rise=1.5e-6, noise=2.0, dt=1e-11, every=50, nframes=12, seed=1,
                   delay=0.0):
    """A run directory with a front of shock speed ``us`` (relative to the material ahead, which
    moves at -v): in the lab at y_wall + (us - v) max(t - delay, 0) + wobble sin(2 pi x /
    wavelength) (``delay``: the front leaves the wall that late).

    Ahead of the front the elements move at -v, behind it at rest, with a tanh rise of width
    ``width_rise`` and Gaussian noise of ``noise`` m/s on each velocity component. Positions do
    not move (the front analysis does not need them to). Returns the path.
    """
    rng = np.random.default_rng(seed)
    path = Path(path)
    path.mkdir(parents=True, exist_ok=True)
    pos = hex_lattice(nx, ny, y0=0.5e-6)
    width = nx * D
    wavelength = width if wavelength is None else wavelength
    y_wall = 0.0
    frames = []
    for k in range(nframes):
        step = k * every
        t = step * dt
        yf = (y_wall + (us - v) * max(t - delay, 0.0)
              + wobble * np.sin(2 * np.pi * pos[:, 0] / wavelength))
        u = v * 0.5 * (1 - np.tanh((pos[:, 1] - yf) / (0.5 * width_rise)))
        vel = np.zeros_like(pos)
        vel[:, 1] = u - v
        vel += rng.normal(0, noise, vel.shape)
        frames.append((step, {"x": pos[:, 0], "y": pos[:, 1], "vx": vel[:, 0],
                              "vy": vel[:, 1], "press": np.zeros(len(pos))}))
    write_dump(path / "dump.lammpstrj.gz", frames, (0, width, -1e-9, pos[:, 1].max() + 1e-9))
    n_steps = (nframes - 1) * every
    write_run_json(path / "run.json", v=v, dt=dt, dump_every=every, n_steps=n_steps,
                   width=width, length=float(pos[:, 1].max()), y_wall=y_wall,
                   n_elements=len(pos), **MATERIAL_KEYS)
    write_complete(path, n_steps)
    return path


def smooth_step(x):
    """0 -> 1 over x in about (-2, 2): (1 + tanh x) / 2."""
    return 0.5 * (1.0 + np.tanh(x))


def demo_run(path, v=89.0, us=4000.0, nx=48, ny=40, n_grains=40, sigma_fs=6.0, noise=1.0,
             dt=1e-11, every=50, t_end=30e-9, write_fs=True, seed=3):
    """A synthetic polycrystal run with every feature the analyses look for, and its answers.

    * Voronoi grains on a hexagonal lattice;
    * a shock of speed ``us`` relative to the material ahead: the specimen comes down at -v
      until the front, at (us - v) t in the lab (plus a 1 um sine across the width), stops it
      (u_y = v behind it); after the front reaches the top at t_arrival = L / us the release
      brings the top to u_y = 2v (positions then stay, except the ejecta's);
    * two Lamb-Oseen vortices behind the front, each present in a known window of time;
    * the surface elements of each grain g (those within 1 d of the top of their column) rise
      as 2v S((t - t_arrival - 2 ns)/1 ns) + delta_g h(t) with h(t) = exp(-((t - t_h)/3 ns)^2),
      so the dispersion at the median point is sigma_fs h(t_median) exactly (the delta_g have a
      sample standard deviation of exactly sigma_fs) and largest at t_h;
    * an ejected cluster of elements that detaches at t_arrival + 4 ns and moves at 1.3 times
      the mean free-surface velocity, with the breaks of its links in breaks.dump.

    Returns a dict of the known answers.
    """
    from .rundir import surface_mask

    rng = np.random.default_rng(seed)
    path = Path(path)
    path.mkdir(parents=True, exist_ok=True)
    pos0 = hex_lattice(nx, ny, y0=2e-6)
    width = nx * D
    mol = voronoi_grains(pos0, n_grains, width, rng)
    # a frozen wall of two rows below
    wall = hex_lattice(nx, 1, y0=2e-6 - math.sqrt(3) * D)
    y_wall = wall[:, 1].max()
    pos0 = np.concatenate([wall, pos0])
    mol = np.concatenate([np.zeros(len(wall), dtype=int), mol])
    spec = np.arange(len(pos0)) >= len(wall)
    y_imp = pos0[spec, 1].min() - 0.5 * D
    top = pos0[spec, 1].max()
    length = top - y_imp
    t_arr = length / us
    surf = surface_mask(pos0, spec, 0.0, width, D, D)
    grains = np.unique(mol[surf])
    counts = np.array([np.sum(mol[surf] == g) for g in grains])
    big = grains[counts >= 3]
    delta = rng.normal(0, 1, len(big))
    delta = (delta - delta.mean()) / delta.std(ddof=1) * sigma_fs
    dmap = dict(zip(big, delta))
    dsurf = np.array([dmap.get(g, 0.0) for g in mol])
    t_rise, w_rise = t_arr + 2e-9, 1e-9
    t_h = t_rise + 0.4e-9

    def h(t):
        return np.exp(-((t - t_h) / 3e-9) ** 2)

    vortices = [  # x0, y0 (above the impact end), rc, vmax, sign, t_first, t_last
        (12e-6, 12e-6, 3e-6, 40.0, 1, 5e-9, 8e-9),
        (34e-6, 30e-6, 2e-6, 30.0, -1, 9e-9, 11.5e-9)]
    # the ejected cluster: the elements of the top row within 1.6 um of x = 30.5 um
    cand = np.nonzero(spec & (np.abs(pos0[:, 0] - 30.5e-6) < 1.6e-6))[0]
    ejected = cand[pos0[cand, 1] > top - 1e-9]
    t_ej = t_arr + 4e-9
    frames, t_all = [], []
    nframes = int(round(t_end / (dt * every))) + 1
    h0 = pos0[:, 1] - y_imp
    for k in range(nframes):
        step = k * every
        t = step * dt
        # the material comes down at v until the front reaches it (at t = h0 / us)
        pos = pos0.copy()
        pos[spec, 1] = y_imp + h0[spec] - v * np.minimum(t, h0[spec] / us)
        yrel = pos[:, 1] - y_imp
        front = (us - v) * t + 1.0e-6 * np.sin(2 * np.pi * pos0[:, 0] / width)
        u = np.where(yrel < front, v, 0.0) + rng.normal(0, noise, len(pos0))
        ux = rng.normal(0, noise, len(pos0))
        if t > t_arr:
            u = np.where(h0 > length - us * (t - t_arr), 2 * v, u)
        for x0, y0, rc, vmax, sign, t1, t2 in vortices:
            if t1 - 1e-12 <= t <= t2 + 1e-12:
                vel = lamb_oseen_field(pos, [(x0, y_imp + y0, rc, vmax, sign)], width=width)
                ux += vel[:, 0]
                u += vel[:, 1]
        us_fs = 2 * v * smooth_step((t - t_rise) / (0.5 * w_rise)) + dsurf * h(t)
        u = np.where(surf, us_fs, u)
        if t > t_ej:
            u_fs_mean = 2 * v * smooth_step((t - t_rise) / (0.5 * w_rise))
            u[ejected] = 1.3 * u_fs_mean
            ux[ejected] = 0.0
            pos[ejected, 1] += (1.3 - 1.0) * u_fs_mean * (t - t_ej) + 0.05e-6
        u[~spec] = 0.0
        ux[~spec] = 0.0
        vy = np.where(spec, u - v, 0.0)
        frames.append((step, {"id": np.arange(1, len(pos) + 1), "mol": mol,
                              "type": np.where(spec, 1, 2), "x": pos[:, 0], "y": pos[:, 1],
                              "vx": ux, "vy": vy, "links": np.full(len(pos), 6)}))
        t_all.append(t)
    columns = tuple(c for c in DUMP_COLUMNS if c not in STRESS_FREE)
    write_dump(path / "dump.lammpstrj.gz", frames, (0, width, pos0[:, 1].min() - 0.5e-6,
                                                     top + 5e-6), columns)
    n_steps = (nframes - 1) * every
    write_run_json(path / "run.json", v=v, seed=seed, dt=dt, dump_every=every,
                   n_steps=n_steps, fs_every=10, width=width, length=length,
                   y_wall=float(y_wall), n_elements=int(spec.sum()), n_grains=n_grains,
                   eta=COPPER.cn(v), **MATERIAL_KEYS)
    if write_fs:
        fs_steps = np.arange(0, n_steps + 1, 10)
        ts = fs_steps * dt
        vy_g = np.array([[2 * v * smooth_step((t - t_rise) / (0.5 * w_rise)) + dmap[g] * h(t)
                          for g in big] for t in ts]) - v
        write_fs_grains(path / "fs_grains.txt", fs_steps, big, vy_g)
    # breaks: the links of the ejected cluster to the rest
    from scipy.spatial import cKDTree
    tree = cKDTree(np.column_stack([np.mod(pos0[:, 0], width), pos0[:, 1]]),
                   boxsize=[width, 1.0])
    ev = {c: [] for c in ("time", "id1", "id2", "x", "y", "z", "gb", "kind")}
    for a in ejected:
        for b in tree.query_ball_point([np.mod(pos0[a, 0], width), pos0[a, 1]], COPPER.rmax):
            if b != a and b not in ejected:
                ev["time"].append(t_ej + 0.1e-9)
                ev["id1"].append(a + 1)
                ev["id2"].append(b + 1)
                ev["x"].append(0.5 * (pos0[a, 0] + pos0[b, 0]))
                ev["y"].append(0.5 * (pos0[a, 1] + pos0[b, 1]))
                ev["z"].append(0.0)
                ev["gb"].append(int(mol[a] != mol[b]))
                ev["kind"].append(1)
    ev = {c: np.array(val) for c, val in ev.items()}
    step_ev = int(np.ceil((t_ej + 0.1e-9) / (dt * every))) * every
    write_breaks(path / "breaks.dump", [(step_ev, ev)], every=every, n_steps=n_steps)
    write_complete(path, n_steps)
    t_med_rel = 0.0      # S(0) = 1/2: the mean crosses v at t_rise
    return {"shock_speed": us, "t_arrival": t_arr, "t_median": t_rise + t_med_rel,
            "du_fs": float(sigma_fs * h(t_rise)), "t_max_dispersion": t_h,
            "n_surface_grains": int(len(big)), "vortices": vortices,
            "ejected_ids": sorted(int(a + 1) for a in ejected), "ejecta_ratio": 1.3,
            "n_breaks": int(len(ev["time"])), "frame_interval": dt * every,
            "y_impact": float(y_imp)}


STRESS_FREE = ("sxx", "sxy", "syx", "syy", "press", "temp", "omegaz")


#: A small real DM2 run with the impact decks' outputs (run.json written by the deck).
#: Variables: v (m/s), seed, out (directory, must exist), steps; a specimen 20 x 41.6 um of
#: 16 single-crystal blocks 5 x 10.5 um (molecule ids 1-16) on two rows of frozen wall elements.
#: Copper's numbers are those of inputs/copper.in (:data:`dm2tools.copper.COPPER`, C_n at
#: 89 m/s whatever v); alpha is the deck's own (53.4 mJ/m, an earlier calibration).
_TINY_DECK = r'''# tiny impact: dm2tools' own test deck (not one of the paper's runs)
variable v     index 89.0
variable seed  index 1
variable out   index .
variable steps index 2000
variable d     equal @d@
units           si
dimension       2
boundary        p s p
atom_style      sphere
atom_modify     map array
comm_modify     vel yes
lattice         custom ${d} a1 1 0 0 a2 0 1.7320508075688772 0 a3 0 0 1 &
                basis 0 0 0 basis 0.5 0.5 0
region          box block 0 20 0 24 -0.5 0.5
create_box      1 box
create_atoms    1 box
fix             props all property/atom mol temperature ghost yes
set             type 1 mass @mass@
set             type 1 diameter ${d}
set             group all temperature 300
variable        grain atom 1+floor(x/5.0e-6)+4*floor(y/10.5e-6)
set             group all mol v_grain
pair_style      dm2 @cutoff@ link/init @rlink@
pair_coeff      1 1 53.4e-3 1 2 @d@ @rmin@ @rmax@ @cn@
neighbor        2e-7 bin
neigh_modify    delay 0 every 1 check yes
region          wall block INF INF INF 1.2e-6 INF INF units box
group           wall region wall
set             group wall mol 100
group           body subtract all wall
region          top block INF INF 39.5e-6 INF INF INF units box
group           top region top
velocity        body set 0 -${v} 0 units box
velocity        body create 1e13 ${seed} dist gaussian sum yes units box
fix             int body nve/sphere disc
fix             hold wall setforce 0 0 0
fix             2d all enforce2d
compute         a all dm2/atom
compute         pt all property/atom temperature
compute         s all dm2/stress/atom
compute         fsc top chunk/atom molecule compress yes
fix             fs top ave/chunk 10 1 10 fsc vy file ${out}/fs_grains.txt
compute         brk all dm2/break/local
dump            b all local 50 ${out}/breaks.dump c_brk[1] c_brk[2] c_brk[3] c_brk[4] &
                c_brk[5] c_brk[6] c_brk[7] c_brk[8]
dump_modify     b colname 1 time colname 2 id1 colname 3 id2 colname 4 x colname 5 y &
                colname 6 z colname 7 gb colname 8 kind
dump            d all custom 50 ${out}/dump.lammpstrj.gz id mol type x y z vx vy vz omegaz &
                c_pt c_s[1] c_s[2] c_s[3] c_s[4] c_s[5] c_a[1] radius
dump_modify     d colname c_pt temp colname c_s[1] sxx colname c_s[2] sxy colname c_s[3] syx &
                colname c_s[4] syy colname c_s[5] press colname c_a[1] links
variable        binary index 0      # 1: the same frames also as the impact deck's dump.bin
if "${binary} == 1" then &
   "dump b2 all custom 50 ${out}/dump.bin id mol type x y z vx vy vz omegaz c_pt c_s[1] c_s[2] c_s[3] c_s[4] c_s[5] c_a[1] radius" &
   "dump_modify b2 sort id colname c_pt temp colname c_s[1] sxx colname c_s[2] sxy colname c_s[3] syx colname c_s[4] syy colname c_s[5] press colname c_a[1] links"
print           """{"v": ${v}, "seed": ${seed}, "dt": 1e-11, "dump_every": 50, "fs_every": 10,
 "n_steps": ${steps}, "checkpoint_every": 0, "d": @d@,
 "width": 2e-05, "length": 4.04e-05, "y_wall": 1.2e-06, "n_elements": 940, "n_grains": 16,
 "rho0": @rho0@, "c0": @c0@, "s": @s@, "eta": @cn@}""" file ${out}/run.json screen no
timestep        1e-11
thermo          500
run             ${steps}
print           """{"complete": true, "last_step": $(step), "resumed": 0}""" &
                file ${out}/complete.json.tmp screen no
shell           mv ${out}/complete.json.tmp ${out}/complete.json
'''


def _copper_deck(text):
    values = {"d": COPPER.d, "mass": COPPER.mass, "cutoff": COPPER.cutoff,
              "rlink": COPPER.rlink, "rmin": COPPER.rmin, "rmax": COPPER.rmax,
              "cn": COPPER.cn(89.0), "rho0": COPPER.rho0, "c0": COPPER.c0, "s": COPPER.s}
    for name, value in values.items():
        text = text.replace(f"@{name}@", repr(value))
    return text


TINY_DECK = _copper_deck(_TINY_DECK)

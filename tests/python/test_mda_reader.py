"""dm2tools.rundir.DM2DumpReader and open_dump (RunDir.universe) against the raw dump text:
absolute positions, times step x dt in s, masses (dump column, data file, run.json, copper).

MDAnalysis's own LAMMPS reader (format="LAMMPSDUMP") shifts every frame's box to the origin,
reports ts.time = step x its dt and guesses all masses 1.0; the project's reader does none of
that. The analyses' numbers (Frame) stay those of the shifting reader: checked bit for bit.
"""

import gzip
import json
import warnings

import MDAnalysis as mda
import numpy as np
import pytest

from dm2tools.copper import COPPER, element_mass
from dm2tools.rundir import Frame, FrameStore, RunDir, data_file_masses, open_dump
from dm2tools.synthetic import DUMP_COLUMNS, hex_lattice, write_dump, write_run_json

from test_analysis_lammps import run_tiny


def raw_frames(path):
    """(step, lo (3,), hi (3,), column names, rows sorted by id (float64)) of every frame of
    a dump, parsed here from its text, independently of dm2tools."""
    opener = gzip.open if str(path).endswith(".gz") else open
    with opener(path, "rt") as f:
        lines = f.read().splitlines()
    k, out = 0, []
    while k < len(lines):
        assert lines[k] == "ITEM: TIMESTEP"
        step, n = int(lines[k + 1]), int(lines[k + 3])
        box = np.array([[float(w) for w in lines[k + j].split()] for j in (5, 6, 7)])
        names = lines[k + 8].split()[2:]
        rows = np.array([[float(w) for w in line.split()] for line in lines[k + 9:k + 9 + n]])
        rows = rows[np.argsort(rows[:, names.index("id")])]
        out.append((step, box[:, 0], box[:, 1], names, rows))
        k += 9 + n
    return out


@pytest.fixture(scope="module")
def tiny(tmp_path_factory, dm2_env, lmp):
    """The tiny real impact (dm2tools.synthetic.TINY_DECK), 100 steps: three frames."""
    return RunDir(run_tiny(lmp, dm2_env, tmp_path_factory.mktemp("tinymda") / "run", steps=100))


def check_against_text(u, path, params):
    dt = params.dt
    frames = raw_frames(path)
    traj = u.trajectory
    assert traj.n_frames == len(frames)
    for ts, (step, lo, hi, names, rows) in zip(traj, frames):
        col = {c: i for i, c in enumerate(names)}
        xyz = rows[:, [col["x"], col["y"], col["z"]]]
        # positions: the dump's x y z, absolute, exactly (float32 of the text's number)
        assert np.array_equal(ts.positions, xyz.astype(np.float32))
        assert np.array_equal(ts.velocities,
                              rows[:, [col["vx"], col["vy"], col["vz"]]].astype(np.float32))
        assert ts.data["step"] == step and ts.time == step * dt
        assert np.array_equal(ts.data["origin"], lo)
        assert np.array_equal(ts.dimensions[:3], (hi - lo).astype(np.float32))
        for key in set(ts.data) & set(names):
            assert np.array_equal(ts.data[key], rows[:, col[key]]), key
        # the plain MDAnalysis reader's shifted positions + the corner: the analyses' numbers
        # (Frame) are the same as before, bit for bit
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            plain = mda.Universe(str(path), format="LAMMPSDUMP", topology_format="LAMMPSDUMP",
                                 dt=1.0)
        pts = plain.trajectory[ts.frame]
        assert np.array_equal(pts.positions, (xyz.astype(np.float32) - lo).astype(np.float32))
        fr = Frame.from_ts(ts, params)
        assert np.array_equal(fr.pos, pts.positions[:, :2].astype(np.float64) + lo[:2])
    return frames


def test_real_dump_positions_times_masses(tiny):
    """A dump written by lmp: positions = the text's x y z, ts.time = step x run.json's dt
    (s), trajectory.dt the frame interval, masses copper's element mass (no mass column)."""
    u = tiny.universe
    dt = tiny.params.dt
    frames = check_against_text(u, tiny.dump_path, tiny.params)
    assert [f[0] for f in frames] == [0, 50, 100]
    assert frames[0][1][1] < -1e-9                    # the box corner is not 0: shifted before
    assert u.trajectory.dt == 50 * dt
    assert u.trajectory[2].time == pytest.approx(1e-9, rel=1e-12)
    assert "mass" not in frames[0][3]
    assert np.all(u.atoms.masses == element_mass(tiny.params.rho0, tiny.params.d))
    assert u.atoms.masses[0] == pytest.approx(COPPER.mass, rel=1e-15)   # the deck's mass
    assert "copper" in u.dm2_mass_source and "no mass column" in u.dm2_mass_source
    # the README's one-liner: run.json next to the dump gives dt and the masses
    v = open_dump(tiny.dump_path)
    assert v.trajectory[1].time == 50 * dt
    assert np.array_equal(v.trajectory[1].positions, u.trajectory[1].positions)
    assert np.array_equal(v.atoms.masses, u.atoms.masses)


def synthetic_dump(folder, offset=(1.0e-3, -2.5e-4), mass=True):
    """A two-frame dump of a 6 x 4 lattice in a box whose corner is far from 0, with a
    ``mass`` column (two masses), and its run.json (dt 2e-11 s, every 25 steps)."""
    pos = hex_lattice(6, 4) + np.array(offset)
    n = len(pos)
    masses = np.where(np.arange(n) % 2 == 0, 1.5e-9, 2.25e-9)
    box = (offset[0], offset[0] + 6e-6, offset[1] - 1e-7, offset[1] + 7e-6)
    frames = []
    for k, step in enumerate((0, 25)):
        data = {"x": pos[:, 0] + 1e-8 * k, "y": pos[:, 1] - 3e-9 * k, "z": np.zeros(n),
                "vx": np.full(n, 1.25), "vy": np.full(n, -89.0), "mol": 1 + np.arange(n) % 3,
                "press": np.linspace(-1e9, 2e9, n)}
        if mass:
            data["mass"] = masses
        frames.append((step, data))
    columns = DUMP_COLUMNS + (("mass",) if mass else ())
    path = folder / "dump.lammpstrj"
    write_dump(path, frames, box, columns=columns)
    write_run_json(folder / "run.json", v=89.0, dt=2e-11, dump_every=25, n_steps=25,
                   width=6e-6, y_wall=0.0, d=COPPER.d, rho0=COPPER.rho0, c0=COPPER.c0,
                   s=COPPER.s)
    return path, masses


def test_synthetic_dump_with_mass_column(tmp_path):
    path, masses = synthetic_dump(tmp_path)
    run = RunDir(tmp_path)
    u = run.universe
    check_against_text(u, path, run.params)
    assert u.trajectory[1].time == 25 * 2e-11 and u.trajectory.dt == 25 * 2e-11
    assert np.array_equal(u.atoms.masses, masses)
    assert u.dm2_mass_source == "the dump's mass column"


def test_masses_from_a_data_file_and_run_json(tmp_path):
    path, _ = synthetic_dump(tmp_path, mass=False)
    n = 48
    d = np.where(np.arange(n) < 24, 1e-6, 2e-6)
    rho = 8930.0
    lines = ["LAMMPS data file via write_data, units = si", "", f"{n} atoms", "1 atom types",
             "", "Atoms # sphere", ""]
    lines += [f"{i + 1} 1 {d[i]:.6g} {rho} 0 0 0 0 0 0" for i in range(n)]
    lines += ["", "Velocities", ""] + [f"{i + 1} 0 0 0 0 0 0" for i in range(n)]
    data = tmp_path / "specimen.data"
    data.write_text("\n".join(lines) + "\n")
    want = rho * np.pi / 6.0 * d ** 3                 # read_data's mass of atom_style sphere
    by_id = data_file_masses(data)
    assert np.array_equal([by_id[i + 1] for i in range(n)], want)
    u = open_dump(path, data=data)
    assert np.array_equal(u.atoms.masses, want)
    assert u.dm2_mass_source == f"the data file {data}"
    # an atomic-style data file: the masses of the types
    atomic = tmp_path / "atomic.data"
    atomic.write_text("title\n\n48 atoms\n2 atom types\n\nMasses\n\n1 3.5e-9\n2 4.5e-9 # B\n\n"
                      "Atoms # atomic\n\n"
                      + "".join(f"{i + 1} {1 + i % 2} 0 0 0\n" for i in range(n)))
    assert np.array_equal(open_dump(path, data=atomic).atoms.masses,
                          np.where(np.arange(n) % 2 == 0, 3.5e-9, 4.5e-9))
    # run.json's mass
    rj = json.loads((tmp_path / "run.json").read_text())
    rj["mass"] = 7.25e-9
    (tmp_path / "run.json").write_text(json.dumps(rj))
    u = open_dump(path)
    assert np.all(u.atoms.masses == 7.25e-9) and u.dm2_mass_source == "run.json's mass"


def test_no_time_step_is_an_error(tmp_path):
    path, _ = synthetic_dump(tmp_path)
    (tmp_path / "run.json").unlink()
    with pytest.raises(ValueError, match="no MD time step"):
        open_dump(path)
    u = open_dump(path, dt=1e-12)
    assert u.trajectory[1].time == 25e-12


def test_resumed_run_mixing_dumps_with_and_without_radius(tmp_path):
    """A run started before the dumps had a radius column and resumed after: the resume
    appends (a second gzip member) frames with ``radius``. Both readers take every frame, with
    the raw numbers of each (columns found per frame); ``radius`` is read where present."""
    pos = hex_lattice(6, 4) + np.array([1.0e-3, -2.5e-4])
    n = len(pos)
    box = (1.0e-3, 1.0e-3 + 6e-6, -2.5e-4 - 1e-7, -2.5e-4 + 7e-6)

    def frames(steps):
        return [(s, {"x": pos[:, 0] + 1e-9 * s, "y": pos[:, 1] - 2e-10 * s, "z": np.zeros(n),
                     "vx": np.full(n, 0.5 * s), "vy": np.full(n, -89.0), "mol": 1 + np.arange(n) % 3,
                     "press": np.full(n, 1e6 * s), "radius": np.full(n, 5e-7)}) for s in steps]

    old, new = tmp_path / "old.gz", tmp_path / "new.gz"
    write_dump(old, frames((0, 25)), box)                                  # no radius
    write_dump(new, frames((50, 75)), box, columns=DUMP_COLUMNS + ("radius",))
    path = tmp_path / "dump.lammpstrj.gz"
    path.write_bytes(old.read_bytes() + new.read_bytes())  # two gzip members, as a resume
    write_run_json(tmp_path / "run.json", v=89.0, dt=2e-11, dump_every=25, n_steps=75,
                   width=6e-6, y_wall=0.0, d=COPPER.d, rho0=COPPER.rho0, c0=COPPER.c0,
                   s=COPPER.s)
    run = RunDir(tmp_path)
    with pytest.warns(UserWarning, match="first frame has no column.* radius"):
        u = open_dump(path, columns=("mol", "press", "radius"))
    check_against_text(u, path, run.params)
    got = [(ts.data["step"], "radius" in ts.data) for ts in u.trajectory]
    assert got == [(0, False), (25, False), (50, True), (75, True)]
    assert np.all(u.trajectory[3].data["radius"] == 5e-7)
    assert np.allclose(u.trajectory[2].data["press"], 5e7)
    # the analyses' reader: every frame, the same positions as MDAnalysis's
    store = FrameStore(path)
    assert list(store.steps) == [0, 25, 50, 75]
    for i, ts in enumerate(u.trajectory):
        f = Frame.from_ts(ts, run.params)
        assert np.array_equal(store.frame(i, run.params).pos, f.pos)

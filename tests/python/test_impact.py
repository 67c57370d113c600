"""The impact decks (inputs/impact.in and its wrappers) on a small specimen (24 x 36 um): the
deck builds its specimen when missing, conserves momentum up to the wall's impulse and energy
up to the integration error, writes what the analysis reads, and gives the same free-surface
history on 1 and 2 MPI ranks.
"""

import json
import shutil

import numpy as np
import pytest

from dm2tools import lammpsbin

SMALL = ["-var", "width", "24e-6", "-var", "length", "36e-6", "-var", "seed", "4242"]


@pytest.fixture(scope="module")
def specimen(tmp_path_factory, repo_root, dm2_env, lmp):
    """A small specimen built by the impact deck itself (it is missing), then a 1-ns impact."""
    import subprocess
    work = tmp_path_factory.mktemp("impact")
    spec = work / "spec"
    out = work / "first"
    cmd = [lmp, "-nocite", "-in", "impact.in", "-log", "none", "-var", "v", "89",
           "-var", "specimen", str(spec), "-var", "out", str(out), "-var", "tend", "1e-9",
           *SMALL]
    proc = subprocess.run(cmd, cwd=repo_root / "inputs", env=dm2_env, capture_output=True,
                          text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout[-3000:]
    assert "building the specimen" in proc.stdout
    return dict(work=work, spec=spec, first=out)


def run_impact(repo_root, dm2_env, lmp, specimen, name, np_=1, extra=(), tend="20e-9"):
    import subprocess
    out = specimen["work"] / name
    cmd = [lmp, "-nocite", "-in", "impact.in", "-log", "none", "-var", "v", "89",
           "-var", "specimen", str(specimen["spec"]), "-var", "out", str(out),
           "-var", "tend", tend, *SMALL, *extra]
    if np_ > 1:
        cmd = [shutil.which("mpirun", path=dm2_env["PATH"]), "-np", str(np_)] + cmd
    proc = subprocess.run(cmd, cwd=repo_root / "inputs", env=dm2_env, capture_output=True,
                          text=True, timeout=900)
    assert proc.returncode == 0, proc.stdout[-3000:]
    assert "building the specimen" not in proc.stdout, "the existing specimen was rebuilt"
    return out


def read_fs(path):
    """fs_grains.txt -> times (steps), grain IDs, mean vy per grain [nt, ngrains]."""
    steps, rows = [], []
    lines = [l for l in path.read_text().splitlines() if l and not l.startswith("#")]
    i = 0
    while i < len(lines):
        step, n = (int(x) for x in lines[i].split()[:2])
        block = np.array([[float(x) for x in l.split()] for l in lines[i + 1:i + 1 + n]])
        steps.append(step)
        rows.append(block)
        i += 1 + n
    ids = rows[0][:, 1]
    return np.array(steps), ids, np.array([r[:, 3] for r in rows])


def test_outputs_for_the_analysis(specimen):
    """The first run wrote every file the analysis reads, and the dump has its columns."""
    out = specimen["first"]
    for name in ("log.lammps", "dump.bin", "fs_grains.txt", "breaks.dump",
                 "energy.txt", "run.json"):
        assert (out / name).is_file(), name
    assert not (out / "dump.lammpstrj.gz").exists()
    meta = json.loads((out / "run.json").read_text())
    assert meta["v"] == 89 and meta["dt"] == 1.0e-11 and meta["n_elements"] > 500
    assert meta["dump_binary"] == 1
    frames = lammpsbin.whole_frames(out / "dump.bin")
    assert [fr.step for fr in frames] == list(range(0, meta["n_steps"] + 1, meta["dump_every"]))
    assert frames[0].columns == ["id", "mol", "type", "x", "y", "z", "vx", "vy", "vz",
                                 "omegaz", "temp", "sxx", "sxy", "syx", "syy", "press",
                                 "links", "radius"]


def test_momentum_changes_by_the_wall_impulse_and_energy_balance(repo_root, dm2_env, lmp,
                                                                 specimen):
    """Total momentum of the specimen changes only by the impulse of the wall (the forces on
    the frozen wall elements, from fix setforce, summed over the steps), to 1e-4 of the initial
    momentum (the sum is a rectangle rule of the trapezoid that velocity Verlet applies: its
    error is half a step of the last force); kinetic + potential + thermal stays within 1e-3
    of the initial kinetic energy."""
    out = run_impact(repo_root, dm2_env, lmp, specimen, "momentum", tend="10e-9",
                     extra=["-var", "dump_ns", "10"])
    text = (out / "energy.txt").read_text().splitlines()
    rows = np.array([[float(x) for x in l.split()] for l in text if not l.startswith("#")])
    e = rows[:, 6]
    assert np.max(np.abs(e - e[0])) < 1e-3 * rows[0, 2]
    log = (out / "log.lammps").read_text()
    assert "MOMENTUM" in log
    vals = [l.split() for l in log.splitlines() if l.startswith("MOMENTUM")]
    p0, p1, impulse = (float(x) for x in vals[-1][1:4])
    assert abs((p1 - p0) - impulse) < 1e-4 * abs(p0), (p0, p1, impulse)


def test_free_surface_history_same_on_two_ranks(repo_root, dm2_env, lmp, specimen):
    """The mean free-surface velocity history (over the surface grains) agrees between 1 and 2
    MPI ranks within 1 % of the impact velocity over 20 ns (sums in another order: the
    trajectories part slowly, the grain means do not)."""
    a = run_impact(repo_root, dm2_env, lmp, specimen, "np1", extra=["-var", "dump_ns", "10"])
    b = run_impact(repo_root, dm2_env, lmp, specimen, "np2", np_=2,
                   extra=["-var", "dump_ns", "10"])
    sa, ida, va = read_fs(a / "fs_grains.txt")
    sb, idb, vb = read_fs(b / "fs_grains.txt")
    assert np.array_equal(sa, sb) and np.array_equal(ida, idb)
    assert len(ida) >= 2
    ma, mb = va.mean(axis=1), vb.mean(axis=1)
    assert np.max(np.abs(ma - mb)) < 0.01 * 89.0
    assert ma[-1] > ma[0] + 50.0, "the free surface did not rise in 20 ns"


def test_analysis_of_an_impact_deck_run(repo_root, dm2_env, lmp, specimen):
    """`dm2 analyze` end to end on a run written by the impact deck: it reads the deck's dump,
    free-surface file and breaks, finds the front (U_s 0.68 of the jump conditions, as the
    full-size specimens: the polycrystal is softer than the crystal alpha was calibrated on) and
    a free-surface dispersion, and writes report.md with the validation table."""
    import subprocess
    out = run_impact(repo_root, dm2_env, lmp, specimen, "analyzed", tend="15e-9",
                     extra=["-var", "dump_ns", "0.5"])
    dm2 = shutil.which("dm2", path=dm2_env["PATH"])
    assert dm2, "no dm2 command in the venv"
    proc = subprocess.run([dm2, "analyze", str(out), "--quiet", "--no-figures"], env=dm2_env,
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    metrics = json.loads((out / "analysis" / "metrics.json").read_text())
    front = metrics["front"]
    # U_s / U_s(jump conditions): measured 0.681 here (2774 +- 109 m/s, the fit's error, against
    # 4073 m/s); the full-size specimens of the validation campaign give 2777 +- 57 m/s over 5
    # seeds (docs/validation/report.md, R2), 0.682. Band +-0.08, 3x this run's fit error.
    # U_s is the front's speed in the wall's frame plus u_p = 89 m/s (by definition, round-off)
    assert 0.60 < front["shock_speed"] / front["shock_speed_jump"] < 0.76, front
    assert front["shock_speed_err"] < 200.0, front
    assert front["shock_speed"] - front["front_speed"] == pytest.approx(89.0, rel=1e-9), front
    report = (out / "report.md").read_text()
    assert "| R5 |" in report and "| R2 |" in report

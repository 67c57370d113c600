"""Checkpoints, resume and guarded run folders of inputs/impact.in (runfolder.sh).

A run killed with kill -9 after a checkpoint and resumed with -var resume yes must give the
outputs of the uninterrupted run, with the binary dump (the default, dump.bin: every number to
1e-6 of its column's largest, see DUMP_RTOL_BINARY) and the text one (-var dump_format text):
every dump frame once, equal in every column to the 7 digits the text dump writes (positions, velocities, temperatures, links, stress), the energy
series to round-off, the free-surface series and the broken links identical. Measured (24 x
36 um specimen, 89 m/s, 100 ns, killed after the checkpoint at step 4000): positions,
temperatures and links are equal in every frame; velocities and stresses differ at most by a
flip of their 7th digit (1.2e-7 of the largest value of the column); energy.txt differs by at
most 1.3e-13 of the total energy (4e-15 J, in the potential energy: its sum runs over other
neighbour lists after the resume);
the box bounds in the dump headers differ by 4e-10 m, the shrink-wrapped y extent of the
box, which LAMMPS sets anew when the resumed run starts. Without pair dm2's continuation of
the checkpoint's step (the damping forces recomputed from full-step velocities), the energy
series differs by ~1e-6 and the dumps in their 5th digit: the tolerances below catch that.

No assertion depends on when the kill lands. An impact run is stopped at a known step by
impact.in's -var halt_at (the run halts at the first dump step at or after it, HALT_PAST steps
after the checkpoint, and waits there): the test kills it there with kill -9 once its outputs
reach that checkpoint, however fast or loaded the machine (watching the files alone, a run of
10,000 steps in 2 s finished before a loaded watcher saw step 4000), and the resume goes on
from that checkpoint. A build is killed once its checkpoint of a stage is written: the test
reads the stage of the checkpoint left, and what it asserts holds whichever stage that is.
"""

import gzip
import json
import re
import shutil
import signal
import subprocess
import time
import zlib

import numpy as np
import pytest

SMALL = ["-var", "width", "24e-6", "-var", "length", "36e-6", "-var", "seed", "4242",
         "-var", "v", "89", "-var", "dump_ns", "0.5"]
# 10000 steps, checkpoints every 2000: killed after the one at step 4000
RUN = ["-var", "tend", "100e-9", "-var", "checkpoint_ns", "20"]
KILL_AFTER = 4000
# where a killed run halts (-var halt_at): this many steps after its checkpoint, 10 dump
# frames, so that the tail of the gzip stream that a kill -9 loses (less than one frame) cannot
# take the checkpoint's frame with it
HALT_PAST = 500


def halt(after_step):
    """The -var that stops a run HALT_PAST steps after the checkpoint of after_step."""
    return ["-var", "halt_at", str(after_step + HALT_PAST)]
# energy.txt: difference resumed vs straight relative to the total energy (measured 1.3e-13;
# a damping force from full-step velocities gives ~1e-6)
ENERGY_RTOL = 1e-11
# dump columns: difference relative to the column's largest value (the text dump has 7 digits)
DUMP_RTOL = 5e-7
# the binary dump's float64 numbers: round-off of the sums made in another order after the
# resume, grown over 6000 steps of a chaotic packing, relative to the column's largest value
# (measured 5.2e-10 and 8.6e-10 on 1 and 2 ranks, then 1.1e-8 on 1 rank after a change of the
# inline cases that moved the round-off: it varies by 20x with the order of the sums). 1e-6
# keeps 100x above that and 10x below the ~1e-5 of a damping force from full-step velocities
DUMP_RTOL_BINARY = 1e-6


@pytest.fixture(scope="module")
def spec(tmp_path_factory, repo_root, dm2_env, lmp):
    work = tmp_path_factory.mktemp("resume")
    prefix = work / "spec"
    cmd = [lmp, "-nocite", "-in", "build_polycrystal.in", "-log", "none", "-var", "prefix",
           str(prefix), *SMALL[:6]]
    proc = subprocess.run(cmd, cwd=repo_root / "inputs", env=dm2_env, capture_output=True,
                          text=True, timeout=900)
    assert proc.returncode == 0, proc.stdout[-3000:]
    return dict(work=work, spec=prefix)


def command(lmp, dm2_env, spec, out, np_=1, extra=()):
    # extra first: of a -var given twice LAMMPS keeps the first
    cmd = [lmp, "-nocite", "-in", "impact.in", "-log", "none", "-var", "specimen",
           str(spec["spec"]), "-var", "out", str(out), *extra, *SMALL, *RUN]
    if np_ > 1:
        cmd = [shutil.which("mpirun", path=dm2_env["PATH"]), "-np", str(np_)] + cmd
    return cmd


def run(repo_root, dm2_env, cmd, ok=True):
    proc = subprocess.run(cmd, cwd=repo_root / "inputs", env=dm2_env, capture_output=True,
                          text=True, timeout=900)
    if ok:
        assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-2000:]
    return proc


def _gz_text(path):
    """The text of a gzip file being written (what of it decompresses so far)."""
    d = zlib.decompressobj(wbits=31)
    try:
        return d.decompress(path.read_bytes()).decode(errors="replace")
    except (OSError, zlib.error):
        return ""


def _last_int(pattern, text):
    found = re.findall(pattern, text, re.M)
    return int(found[-1]) if found else -1


def _dump_last_step(out):
    """The step of the last frame of the run's dump begun so far (binary: the last whole one)."""
    if (out / "dump.bin").is_file():
        from dm2tools import lammpsbin
        try:
            steps = [fr.step for fr in lammpsbin.whole_frames(out / "dump.bin")]
        except (OSError, lammpsbin.BinaryDumpError):
            return -1
        return steps[-1] if steps else -1
    return _last_int(r"^ITEM: TIMESTEP\n(\d+)", _gz_text(out / "dump.lammpstrj.gz"))


def outputs_reach(out, step):
    """What runfolder.sh asks of a checkpoint to resume from, from the test's side: listed in
    checkpoints.txt, and in the dump, energy.txt, fs_grains.txt and breaks.dump a later frame,
    row or block begun than that of ``step`` (so that one is whole; the dump goes through a gzip
    pipe, whose buffer a kill -9 loses)."""
    try:
        listed = str(step) in (out / "checkpoints.txt").read_text().split()
        energy = _last_int(r"^(\d+)\s", (out / "energy.txt").read_text())
        fs = _last_int(r"^(\d+) \d+ \d+\s*$", (out / "fs_grains.txt").read_text())
        breaks = _last_int(r"^ITEM: TIMESTEP\n(\d+)", (out / "breaks.dump").read_text())
    except OSError:
        return False
    frames = _dump_last_step(out)
    if not (out / "dump.bin").is_file():
        # gzip -dc, which runfolder.sh reads the text dump with, leaves out the tail of a
        # stream cut short that zlib gives here (a flaky kill on a loaded machine): one frame
        # more begun
        frames = _last_int(r"^ITEM: TIMESTEP\n(\d+)", _gz_text(out / "dump.lammpstrj.gz")
                           .rsplit("ITEM: TIMESTEP", 1)[0])
    return listed and min(frames, energy, fs, breaks) > step


def listed_checkpoints(out):
    """The steps of the checkpoints the killed run listed in checkpoints.txt (written whole):
    the resume goes on from one of them."""
    return {int(s) for s in (out / "checkpoints.txt").read_text().split() if s.isdigit()}


def resumed_step(proc):
    """The step the resumed deck says it goes on from."""
    found = re.findall(r"from its checkpoint at step (\d+)", proc.stdout + proc.stderr)
    assert len(found) == 1, (proc.stdout + proc.stderr)[-3000:]
    return int(found[0])


def run_killed(repo_root, dm2_env, cmd, out, after_step):
    """Start cmd (with halt(after_step): it halts there and waits), kill -9 its process group
    once it can be resumed from the checkpoint of after_step (outputs_reach)."""
    assert "halt_at" in cmd, "a killed run must halt at a known step"
    proc = subprocess.Popen(cmd, cwd=repo_root / "inputs", env=dm2_env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    t0 = time.time()
    while not outputs_reach(out, after_step):
        assert proc.poll() is None, "the run ended before its outputs reached the checkpoint"
        assert time.time() - t0 < 600, f"no resumable checkpoint {after_step} after 600 s"
        time.sleep(0.05)
    kill9(proc, out)
    assert not (out / "complete.json").exists(), "the run completed before it was killed"


def kill9(proc, tag):
    """kill -9 the process group of proc and every process whose command line holds tag (the
    MPI ranks: Open MPI starts them in process groups of their own)."""
    import os
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    for pid in os.listdir("/proc"):
        if not pid.isdigit():
            continue
        try:
            with open(f"/proc/{pid}/cmdline", "rb") as f:
                cmdline = f.read().replace(b"\0", b" ").decode(errors="replace")
        except OSError:
            continue
        if str(tag) in cmdline and int(pid) != os.getpid():
            try:
                os.kill(int(pid), signal.SIGKILL)
            except OSError:
                pass
    time.sleep(0.5)


def dump_frames(path):
    """{step: (header lines but the box bounds, atom rows)} of a text dump, every frame once."""
    opener = gzip.open if str(path).endswith(".gz") else open
    with opener(path, "rt") as f:
        lines = f.read().splitlines()
    frames, i = {}, 0
    while i < len(lines):
        assert lines[i].startswith("ITEM: TIMESTEP"), lines[i]
        step, n = int(lines[i + 1]), int(lines[i + 3])
        assert step not in frames, f"frame {step} twice in {path}"
        head = [lines[i + 2], lines[i + 4], lines[i + 8]]
        frames[step] = (head, lines[i + 9:i + 9 + n])
        i += 9 + n
    return frames


def binary_frames(path):
    """{step: ((atoms, columns), table)} of a binary dump, every whole frame once, and no bytes
    beyond its frames."""
    from dm2tools import lammpsbin
    from dm2tools.rundir import binary_table
    frames = {}
    infos = list(lammpsbin.frames(path))
    assert infos and all(fr.whole for fr in infos), f"{path}: a frame cut short"
    assert infos[-1].end == path.stat().st_size, f"{path}: bytes after its last frame"
    with open(path, "rb") as f:
        for fr in infos:
            assert fr.step not in frames, f"frame {fr.step} twice in {path}"
            frames[fr.step] = ((fr.natoms, tuple(fr.columns)), binary_table(f, fr))
    return frames


def compare(straight, resumed, fmt="binary"):
    if fmt == "binary":
        a, b = binary_frames(straight / "dump.bin"), binary_frames(resumed / "dump.bin")
        rtol = DUMP_RTOL_BINARY
    else:
        a = dump_frames(straight / "dump.lammpstrj.gz")
        b = dump_frames(resumed / "dump.lammpstrj.gz")
        rtol = DUMP_RTOL
    assert sorted(a) == sorted(b), "the resumed dump has other frames"
    assert len(a) == 201, f"{len(a)} frames, not 0 .. 10000 every 50 steps"
    for step in a:
        assert a[step][0] == b[step][0], f"dump frame {step}: other header"
        if fmt == "binary":
            va, vb = a[step][1], b[step][1]
        else:
            va = np.array([r.split() for r in a[step][1]], float)
            vb = np.array([r.split() for r in b[step][1]], float)
        # text: at most a flip of the 7th (last written) digit: relative to the largest value
        # of the column, 1.2e-7 measured (syy), 2.9e-8 for vx; positions, temperatures, links
        # equal. Binary: the float64 numbers, round-off (see DUMP_RTOL_BINARY)
        scale = np.abs(va).max(axis=0)
        assert np.all(np.abs(va - vb) <= rtol * scale), \
            f"dump frame {step} differs: {np.max(np.abs(va - vb) / np.maximum(scale, 1e-300))}"
    ea = np.loadtxt(straight / "energy.txt")
    eb = np.loadtxt(resumed / "energy.txt")
    assert ea.shape == eb.shape
    assert np.array_equal(ea[:, 0], eb[:, 0])
    # the energies against the total (the potential energy falls to 1e-4 J late in the run,
    # where its round-off is 4e-15 J); the broken-link count equal
    scale = np.abs(ea[0, 6])
    assert np.max(np.abs(eb[:, 2:7] - ea[:, 2:7])) <= ENERGY_RTOL * scale
    assert np.array_equal(ea[:, 7], eb[:, 7])
    assert (straight / "fs_grains.txt").read_text() == (resumed / "fs_grains.txt").read_text()
    ba = dump_frames(straight / "breaks.dump")
    bb = dump_frames(resumed / "breaks.dump")
    assert ba == bb, "the broken links differ"
    assert sum(len(rows) for _, rows in ba.values()) > 100, "too few broken links to compare"


@pytest.mark.parametrize("np_,fmt", [(1, "binary"), (2, "binary"), (1, "text")])
def test_killed_run_resumed_equals_straight_run(repo_root, dm2_env, lmp, spec, np_, fmt,
                                               tmp_path):
    straight = spec["work"] / f"straight{np_}{fmt}"
    killed = tmp_path / f"killed{np_}{fmt}"
    fmtvar = ["-var", "dump_format", fmt]
    if not straight.is_dir():    # once per session (a test repeated in it reuses the run)
        run(repo_root, dm2_env, command(lmp, dm2_env, spec, straight, np_, fmtvar))
    assert json.loads((straight / "complete.json").read_text()) == \
        {"complete": True, "last_step": 10000, "resumed": 0}
    assert not list(straight.glob("checkpoint.*")), "checkpoints left after the run"

    run_killed(repo_root, dm2_env, command(lmp, dm2_env, spec, killed, np_,
                                           fmtvar + halt(KILL_AFTER)), killed, KILL_AFTER)
    # without resume or overwrite the deck refuses the folder and leaves it as it is
    before = sorted(p.name for p in killed.iterdir())
    proc = run(repo_root, dm2_env, command(lmp, dm2_env, spec, killed, np_, fmtvar), ok=False)
    assert proc.returncode != 0
    assert "holds an incomplete run: -var resume yes continues it" in proc.stdout
    assert sorted(p.name for p in killed.iterdir()) == before

    assert listed_checkpoints(killed) == {2000, 4000}
    proc = run(repo_root, dm2_env,
               command(lmp, dm2_env, spec, killed, np_, fmtvar + ["-var", "resume", "yes"]))
    assert resumed_step(proc) == KILL_AFTER
    assert json.loads((killed / "complete.json").read_text()) == \
        {"complete": True, "last_step": 10000, "resumed": 1}
    assert sorted(p.name for p in killed.iterdir() if not p.name.startswith(".")) == \
        sorted(p.name for p in straight.iterdir() if not p.name.startswith("."))
    assert (straight / ("dump.bin" if fmt == "binary" else "dump.lammpstrj.gz")).is_file()
    compare(straight, killed, fmt)
    # the momentum balance of the resumed part (from the checkpoint to the end) closes
    log = (killed / "log.lammps").read_text()
    p0, p1, impulse = (float(x) for x in
                       [l for l in log.splitlines() if l.startswith("MOMENTUM")][-1].split()[1:4])
    assert abs((p1 - p0) - impulse) < 1e-9 * abs(p0), (p0, p1, impulse)


def test_run_folder_guard(repo_root, dm2_env, lmp, spec, tmp_path):
    out = tmp_path / "guard"
    short = ["-var", "tend", "2e-9"]
    run(repo_root, dm2_env, command(lmp, dm2_env, spec, out, extra=short))
    first = (out / "run.json").read_text()
    # a complete run is not overwritten, nor resumed
    proc = run(repo_root, dm2_env, command(lmp, dm2_env, spec, out, extra=short), ok=False)
    assert proc.returncode != 0
    assert "holds a complete run: -var overwrite yes replaces it" in proc.stdout
    assert (out / "run.json").read_text() == first
    proc = run(repo_root, dm2_env,
               command(lmp, dm2_env, spec, out, extra=short + ["-var", "resume", "yes"]),
               ok=False)
    assert "holds a complete run: nothing to resume" in proc.stdout
    proc = run(repo_root, dm2_env, command(lmp, dm2_env, spec, out, extra=short + [
        "-var", "resume", "yes", "-var", "overwrite", "yes"]), ok=False)
    assert "resume yes and overwrite yes exclude each other" in proc.stdout
    # overwrite yes replaces it: another dt is in run.json, the old outputs are gone
    run(repo_root, dm2_env, command(lmp, dm2_env, spec, out, extra=short + [
        "-var", "overwrite", "yes", "-var", "dt", "5e-12"]))
    assert json.loads((out / "run.json").read_text())["dt"] == 5e-12
    assert json.loads((out / "complete.json").read_text())["last_step"] == 400
    # an empty folder has nothing to resume
    proc = run(repo_root, dm2_env, command(lmp, dm2_env, spec, tmp_path / "empty", extra=[
        "-var", "resume", "yes"]), ok=False)
    assert "holds no run to resume (no run.json)" in proc.stdout


def test_resume_with_other_parameters_is_refused(repo_root, dm2_env, lmp, spec, tmp_path):
    out = tmp_path / "other"
    run_killed(repo_root, dm2_env, command(lmp, dm2_env, spec, out, extra=halt(2000)), out,
               2000)
    # a checkpoint torn by a kill (written at the step of the last energy row, the kill before
    # the deck listed it in checkpoints.txt) is passed over for the last listed one
    last = int(np.loadtxt(out / "energy.txt")[-1, 0])
    torn = out / f"checkpoint.{last}.restart"
    if not torn.exists():
        torn.write_bytes(b"LAMMPS restart torn by kill -9")
    assert listed_checkpoints(out) == {2000}
    proc = run(repo_root, dm2_env, command(lmp, dm2_env, spec, out, extra=[
        "-var", "resume", "yes", "-var", "v", "90"]), ok=False)
    assert proc.returncode != 0
    assert "the parameters of this deck differ from those of the run" in proc.stdout
    assert not (out / "complete.json").exists()
    # with its own parameters it resumes
    proc = run(repo_root, dm2_env, command(lmp, dm2_env, spec, out, extra=["-var", "resume", "yes"]))
    assert resumed_step(proc) == 2000
    assert json.loads((out / "complete.json").read_text())["resumed"] == 1


def test_incomplete_run_without_checkpoint(repo_root, dm2_env, lmp, spec, tmp_path):
    out = tmp_path / "nockpt"
    run_killed_early = command(lmp, dm2_env, spec, out, extra=["-var", "checkpoint_ns", "0",
                                                               "-var", "halt_at", "2000"])
    proc = subprocess.Popen(run_killed_early, cwd=repo_root / "inputs", env=dm2_env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    t0 = time.time()
    while _last_int(r"^(\d+)\s", (out / "energy.txt").read_text()
                    if (out / "energy.txt").is_file() else "") < 2000:
        assert proc.poll() is None and time.time() - t0 < 600
        time.sleep(0.02)
    kill9(proc, out)
    assert not (out / "complete.json").exists()
    proc = run(repo_root, dm2_env, command(lmp, dm2_env, spec, out, extra=[
        "-var", "resume", "yes", "-var", "checkpoint_ns", "0"]), ok=False)
    assert "holds an incomplete run without a checkpoint: it cannot be resumed" in proc.stdout
    proc = run(repo_root, dm2_env, command(lmp, dm2_env, spec, out, extra=[
        "-var", "checkpoint_ns", "0"]), ok=False)
    assert "holds an incomplete run without a checkpoint: -var overwrite yes" in proc.stdout


def assert_same_specimen(a, b):
    """Two builds' summaries: the same integers (cycles, links, boundary states, broken and
    formed links), the floats to round-off: a build resumed after a cycle sums its forces in
    another order (measured: width 5e-13 relative, residual stress maxima 2e-12 GPa, mean
    stresses 8e-4 Pa; in 3D 1e-13 relative)."""
    assert a.keys() == b.keys()
    for key, va in a.items():
        if key in ("wall_time_s", "resumed_after_stage"):
            continue
        if isinstance(va, (bool, str)) or float(va).is_integer():
            assert b[key] == va, key
        elif key.endswith("_Pa"):    # mean stresses of ~0.3 MPa: measured 8e-4 Pa apart
            assert b[key] == pytest.approx(va, abs=0.1), key
        elif key.endswith("_GPa"):    # residual stresses of ~0.01 GPa: measured 2e-12 GPa
            assert b[key] == pytest.approx(va, abs=1e-10), key
        else:
            assert b[key] == pytest.approx(va, rel=1e-9), key


def checkpoint_stage(ckvars):
    """The stage of a build's checkpoint (its .ckpt.vars is replaced whole, by mv)."""
    found = re.findall(r"^variable bld_stage equal (\d+)", ckvars.read_text(), re.M)
    assert len(found) == 1, ckvars.read_text()
    return int(found[0])


def test_killed_build_resumed_equals_straight_build(repo_root, dm2_env, lmp, spec, tmp_path):
    """build_polycrystal.in killed after the checkpoint of its first cycle (in whichever
    cycle the kill lands: the test reads the stage of the checkpoint left) and resumed gives
    the straight build's specimen (assert_same_specimen)."""
    prefix = tmp_path / "killedbuild"
    base = [lmp, "-nocite", "-in", "build_polycrystal.in", "-log", "none", "-var", "prefix",
            str(prefix), *SMALL[:6]]
    proc = subprocess.Popen(base, cwd=repo_root / "inputs", env=dm2_env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    ckvars = prefix.with_name(prefix.name + ".ckpt.vars")
    t0 = time.time()
    while not (ckvars.is_file() and "bld_stage equal 1" in ckvars.read_text()):
        assert proc.poll() is None, "the build ended before its first cycle's checkpoint"
        assert time.time() - t0 < 600
        time.sleep(0.05)
    kill9(proc, prefix)
    summary = prefix.with_name(prefix.name + "_summary.json")
    assert not summary.exists(), "the build ended before it was killed"
    # the stage of the last whole checkpoint (the kill may land in any later cycle)
    stage = checkpoint_stage(ckvars)
    assert stage >= 1
    # refused without resume; resumed with it
    out = run(repo_root, dm2_env, base, ok=False)
    assert "is a started build with a checkpoint: -var resume yes continues it" in out.stdout
    out = run(repo_root, dm2_env, base + ["-var", "t_hold", "21e-9", "-var", "resume", "yes"],
              ok=False)
    assert "the -var values differ from those the build" in out.stdout
    out = run(repo_root, dm2_env, base + ["-var", "resume", "yes"])
    assert "resuming" in out.stdout and f"after stage {stage} " in out.stdout
    assert not ckvars.exists(), "the checkpoint was left"
    a = json.loads(spec["spec"].with_name("spec_summary.json").read_text())
    b = json.loads(summary.read_text())
    assert b["resumed_after_stage"] == stage and a["resumed_after_stage"] == -1
    assert_same_specimen(a, b)
    # a finished specimen is not built again
    out = run(repo_root, dm2_env, base, ok=False)
    assert "is a finished specimen" in out.stdout and "-var overwrite yes builds it again" in out.stdout


def test_killed_3d_build_resumed_equals_straight_build(repo_root, dm2_env, lmp, spec, tmp_path):
    """build_polycrystal_3d.in (12 x 18 x 12 um) killed after the checkpoint of its placement
    and resumed gives the straight build's specimen: exactly when resumed from the placement
    (measured: every value of the summary equal), to round-off when the kill landed after a
    later cycle's checkpoint (measured 1e-13 relative: the sums run in another atom order)."""
    small = ["-var", "width", "12e-6", "-var", "length", "18e-6", "-var", "seed", "2468"]

    def build(prefix, extra=()):
        return [lmp, "-nocite", "-in", "build_polycrystal_3d.in", "-log", "none", "-var",
                "prefix", str(prefix), *extra, *small]

    straight = spec["work"] / "straight3d"
    if not straight.with_name("straight3d_summary.json").is_file():    # once per session
        run(repo_root, dm2_env, build(straight))
    prefix = tmp_path / "killed"
    proc = subprocess.Popen(build(prefix), cwd=repo_root / "inputs", env=dm2_env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    ckvars = tmp_path / "killed.ckpt.vars"
    t0 = time.time()
    while not (ckvars.is_file() and "bld_stage equal 0" in ckvars.read_text()):
        assert proc.poll() is None, "the build ended before its placement's checkpoint"
        assert time.time() - t0 < 600
        time.sleep(0.05)
    kill9(proc, prefix)
    assert not (tmp_path / "killed_summary.json").exists(), "the build ended before the kill"
    stage = checkpoint_stage(ckvars)
    out = run(repo_root, dm2_env, build(prefix, ["-var", "resume", "yes"]))
    assert f"after stage {stage} " in out.stdout
    a = json.loads(straight.with_name("straight3d_summary.json").read_text())
    b = json.loads((tmp_path / "killed_summary.json").read_text())
    assert b["resumed_after_stage"] == stage and a["resumed_after_stage"] == -1
    if stage == 0:    # from the placement on, the same operations in the same order
        a.pop("wall_time_s"), b.pop("wall_time_s")
        a.pop("resumed_after_stage"), b.pop("resumed_after_stage")
        assert a == b
    else:
        assert_same_specimen(a, b)
    assert not ckvars.exists()

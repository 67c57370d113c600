"""The binary dump (dump.bin, LAMMPS' binary custom dump: the impact deck's default) against the
text dump of the same frames, and a binary dump cut short.

One run of dm2tools.synthetic.TINY_DECK with ``-var binary 1`` writes each frame twice: as
text (dump.lammpstrj.gz, LAMMPS' default %g: 6 significant digits) and as binary (the float64
numbers). So every number of the binary dump must round to the text's: the difference is at
most half a unit of the 6th digit, 5e-6 of the value (1e-5 below, for the %g of the
smallest values). The readers (FrameStore for the analyses, DM2BinaryDumpReader for
MDAnalysis) must give the same frames from either file, and a binary dump cut inside a frame
(a killed run) is read to its last whole frame and reported damaged.
"""

import json
import shutil
import subprocess
import sys

import numpy as np
import pytest

from dm2tools import lammpsbin
from dm2tools.rundir import (DM2BinaryDumpReader, FrameStore, RunDir,
                             check_run, dump_columns, first_step, iter_dump_frames, open_dump,
                             scan_dump)
from test_analysis_lammps import STEPS
from test_ovito_render import OVITO_PYTHON, needs_ovito, script

RTOL = 1.0e-5      # %g keeps 6 significant digits: half a unit of the 6th is 5e-6 relative


@pytest.fixture(scope="module")
def both(tmp_path_factory, dm2_env, lmp):
    folder = tmp_path_factory.mktemp("bindump") / "run"
    folder.mkdir(parents=True)
    deck = folder / "in.tiny"
    from dm2tools.synthetic import TINY_DECK
    deck.write_text(TINY_DECK)
    cmd = [lmp, "-nocite", "-log", str(folder / "log.lammps"), "-in", str(deck), "-var", "out",
           str(folder), "-var", "steps", str(STEPS), "-var", "v", "89", "-var", "seed", "1",
           "-var", "binary", "1"]
    proc = subprocess.run(cmd, cwd=folder, env=dm2_env, capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-2000:]
    assert (folder / "dump.bin").is_file() and (folder / "dump.lammpstrj.gz").is_file()
    return folder


def text_only(folder, tmp_path):
    """A copy of the run folder without its dump.bin (the text dump is then read)."""
    copy = tmp_path / "text"
    shutil.copytree(folder, copy)
    (copy / "dump.bin").unlink()
    return copy


def test_every_number_is_the_texts(both):
    text = list(iter_dump_frames(both / "dump.lammpstrj.gz"))
    binary = list(iter_dump_frames(both / "dump.bin"))
    assert len(binary) == len(text) == STEPS // 50 + 1
    for (s1, b1, n1, t1), (s2, b2, n2, t2) in zip(text, binary):
        assert s1 == s2 and n1 == n2
        assert np.allclose(b1, b2, rtol=RTOL, atol=0)
        t1 = t1[np.argsort(t1[:, 0])]
        assert np.array_equal(t1[:, :3], t2[:, :3])             # id mol type: exact
        assert np.allclose(t1, t2, rtol=RTOL, atol=1e-300), f"step {s1}"
    # the binary dump holds doubles, more than the text's 6 digits and more than a float32's
    # (a slip that rounds through float32 leaves every value a float32; measured: all of
    # this column's values are not)
    last = binary[-1][3][:, 6]
    assert len(last) > 100
    assert np.mean(last.astype(np.float32).astype(np.float64) != last) > 0.9
    assert len({f"{x:.17g}" for x in last}) > len({f"{x:.6g}" for x in last})


def test_the_run_folder_reads_the_binary_dump_first(both, tmp_path):
    run = RunDir(both)
    assert run.dump_path.name == "dump.bin"
    assert dump_columns(run.dump_path) == dump_columns(both / "dump.lammpstrj.gz")
    assert first_step(run.dump_path) == 0
    text = RunDir(text_only(both, tmp_path))
    assert text.dump_path.name == "dump.lammpstrj.gz"
    a, b = FrameStore(run.dump_path), FrameStore(text.dump_path)
    assert np.array_equal(a.steps, b.steps) and np.array_equal(a.ids, b.ids)
    for i in range(len(a)):
        fa, fb = a.frame(i, run.params), b.frame(i, text.params)
        assert np.allclose(fa.pos, fb.pos, rtol=0, atol=RTOL * 4.2e-5)   # the box is 42 um
        assert np.allclose(fa.vel, fb.vel, rtol=RTOL, atol=1e-3)
        for key in fa.data:
            assert np.allclose(fa.data[key], fb.data[key], rtol=RTOL, atol=1e-300), key
    assert check_run(both) == [] and check_run(text.path) == []


def test_mdanalysis_universe_of_the_binary_dump(both):
    ub = open_dump(both / "dump.bin")
    ut = open_dump(both / "dump.lammpstrj.gz")
    assert isinstance(ub.trajectory, DM2BinaryDumpReader)
    assert ub.trajectory.n_frames == ut.trajectory.n_frames == STEPS // 50 + 1
    assert ub.trajectory.dt == ut.trajectory.dt == pytest.approx(5e-10, rel=1e-12)
    assert np.array_equal(ub.atoms.ids, ut.atoms.ids)
    assert np.array_equal(ub.atoms.types, ut.atoms.types)
    assert np.array_equal(ub.atoms.masses, ut.atoms.masses)
    assert ub.atoms.n_residues == ut.atoms.n_residues == 17        # 16 grains and the wall
    assert ub.dm2_mass_source == ut.dm2_mass_source
    for i in (0, 7, 3, ub.trajectory.n_frames - 1):                # random access, then back
        tb, tt = ub.trajectory[i], ut.trajectory[i]
        assert tb.frame == tt.frame == i and tb.data["step"] == tt.data["step"] == 50 * i
        assert tb.time == tt.time
        assert np.allclose(tb.positions, tt.positions, rtol=0, atol=RTOL * 4.2e-5)
        assert np.allclose(tb.velocities, tt.velocities, rtol=RTOL, atol=1e-3)
        assert np.allclose(tb.data["origin"], tt.data["origin"], rtol=RTOL)
        for key in ("mol", "temp", "press", "links"):
            assert np.allclose(tb.data[key], tt.data[key], rtol=RTOL, atol=1e-300), key
    steps = [ts.data["step"] for ts in ub.trajectory]             # a whole pass, in order
    assert steps == list(range(0, STEPS + 1, 50))


def test_a_binary_dump_cut_short(both, tmp_path):
    run = tmp_path / "cut"
    shutil.copytree(both, run)
    (run / "dump.lammpstrj.gz").unlink()
    frames = lammpsbin.whole_frames(run / "dump.bin")
    # cut inside the numbers of frame 40 (the run was killed while LAMMPS wrote it)
    cut = frames[40].chunks[0][0] + 8 * 100
    data = (run / "dump.bin").read_bytes()
    (run / "dump.bin").write_bytes(data[:cut])
    scan = scan_dump(run / "dump.bin")
    assert scan.steps == [50 * k for k in range(40)]
    assert "step 2000 is cut short" in scan.damage
    problems = check_run(run)
    assert problems and any("cut short" in str(p) for p in problems)
    assert len(FrameStore(run / "dump.bin", n_frames=40)) == 40
    assert open_dump(run / "dump.bin").trajectory.n_frames == 40
    # the script runfolder.sh runs (any python3, standard library): the whole frames' steps,
    # and the frames cut to a step range, byte for byte
    script = lammpsbin.__file__
    out = subprocess.run([sys.executable, "-I", script, "steps", str(run / "dump.bin")],
                         capture_output=True, text=True, check=True).stdout.split()
    assert out == [str(50 * k) for k in range(40)]
    part = subprocess.run([sys.executable, "-I", script, "cut", str(run / "dump.bin"), "500",
                           "1000"], capture_output=True, check=True).stdout
    assert part == data[frames[11].offset:frames[21].offset]
    # a header cut short: the frames before it, and the damage said
    (run / "dump.bin").write_bytes(data[:frames[40].offset + 30])
    scan = scan_dump(run / "dump.bin")
    assert len(scan.steps) == 40 and "header cut short" in scan.damage


def test_not_a_binary_dump(tmp_path):
    bad = tmp_path / "dump.bin"
    bad.write_bytes(b"ITEM: TIMESTEP\n0\n")
    assert not lammpsbin.is_binary_dump(bad)
    wrong = tmp_path / "wrong.bin"
    wrong.write_bytes(np.array([-10], np.int64).tobytes() + b"DUMPCUSTOM"
                      + np.array([1, 1], np.int32).tobytes())
    assert lammpsbin.is_binary_dump(wrong)
    with pytest.raises(lammpsbin.BinaryDumpError, match="revision 1, only 2 is read"):
        list(lammpsbin.frames(wrong))
    assert "revision 1" in scan_dump(wrong).damage


@needs_ovito
def test_ovito_reads_the_binary_dump(both, tmp_path):
    """OVITO opens dump.bin with no column mapping (LAMMPS writes the column names in each
    frame): the radius, the grains, the dump's own columns, the 2D cell."""
    run = tmp_path / "binonly"
    shutil.copytree(both, run)
    (run / "dump.lammpstrj.gz").unlink()
    got = json.loads(script(OVITO_PYTHON, run, "--info", "--frame", "5").splitlines()[-1])
    assert got["frames"] == STEPS // 50 + 1 and got["count"] == 980
    assert got["radius_min"] == pytest.approx(0.5e-6) and got["is2D"] is True
    for name in ("Radius", "Molecule Identifier", "Velocity", "temp", "press", "links"):
        assert name in got["properties"], name
    assert got["molecules"] == 17

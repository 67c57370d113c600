"""The analysis checks what it reads (issue 14, item 3): dm2tools.rundir.check_run before every
entry point, --partial, the complete.json marker, elements at the periodic boundary.

Damaged copies of a synthetic run folder (dm2tools.synthetic.demo_run: no LAMMPS) go through
``dm2 analyze`` (dm2tools.cli.main in this process; one through ``python -m dm2tools``): each
asserts the exit status, the message and that nothing was written.
"""

import gzip
import json
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

from dm2tools import cli
from dm2tools.catalog import REGISTRY
from dm2tools.campaign import ImpactDeck, plan, run_is_complete, run_mode
from dm2tools.rundir import check_run, inspect_run
from dm2tools.synthetic import demo_run, write_complete

DUMP = "dump.lammpstrj.gz"
T_END = 30e-9            # the demo run: 61 frames, steps 0 ... 3000 every 50
N_STEPS = 3000
T_KILLED = 27e-9         # where the killed run stops: 90 %, step 2700 (frame 55 of 61)


@pytest.fixture(scope="module")
def base(tmp_path_factory):
    """A whole demo run folder (complete.json, n_steps), copied by each test."""
    path = tmp_path_factory.mktemp("integrity") / "demo"
    demo_run(path, t_end=T_END)
    return path


@pytest.fixture
def run(base, tmp_path):
    dst = tmp_path / "run"
    shutil.copytree(base, dst)
    return dst


def dm2(capsys, *args):
    """cli.main in this process: (exit status, stdout, stderr)."""
    rc = cli.main([str(a) for a in args])
    out, err = capsys.readouterr()
    return rc, out, err


def refused(capsys, run, *args, command="analyze"):
    """``dm2 analyze RUN --quiet --no-figures``, which must refuse: returns stderr."""
    extra = ("--no-figures",) if command == "analyze" else ()
    rc, out, err = dm2(capsys, command, run, "--quiet", *extra, *args)
    assert rc == 1, f"not refused:\n{out}\n{err}"
    assert f"dm2 {command}: error: {run} is not a whole, consistent run folder; nothing " \
           "written:" in err
    assert "Traceback" not in err
    assert not (run / "analysis").exists() and not (run / "report.md").exists()
    return err


def read_json(path):
    return json.loads(path.read_text())


def edit_json(path, **changes):
    data = read_json(path)
    for k, v in changes.items():
        if v is None:
            data.pop(k, None)
        else:
            data[k] = v
    path.write_text(json.dumps(data))


def frames(path):
    """The dump's frames as text (bytes), in file order."""
    text = gzip.decompress(path.read_bytes())
    parts = text.split(b"ITEM: TIMESTEP\n")
    return [b"ITEM: TIMESTEP\n" + p for p in parts[1:]]


def write_frames(path, texts):
    path.write_bytes(gzip.compress(b"".join(texts)))


def step_of(frame):
    return int(frame.split(b"\n")[1])


def test_a_whole_run_has_no_problem(run, capsys):
    assert check_run(run) == []
    rc, out, err = dm2(capsys, "analyze", run, "--quiet", "--no-figures")
    assert rc == 0, err
    m = read_json(run / "analysis" / "metrics.json")
    assert m["partial"] is False and m["problems"] == []
    assert (run / "report.md").read_text().startswith("# DM2 validation report")


# ------------------------------------------------------------------- the run is not complete


def test_no_complete_json(run, capsys):
    (run / "complete.json").unlink()
    err = refused(capsys, run)
    assert f"{run / 'complete.json'}: missing: the run did not reach its end" in err
    assert "--partial analyses what there is" in err


def test_last_step_short(run, capsys):
    write_complete(run, N_STEPS - 500)
    err = refused(capsys, run)
    assert f"{run / 'complete.json'}: last_step 2500 is not run.json's n_steps 3000" in err


def test_dump_ends_before_n_steps(run, capsys):
    edit_json(run / "run.json", n_steps=N_STEPS + 200)
    write_complete(run, N_STEPS + 200)
    err = refused(capsys, run)
    assert f"{run / DUMP}: ends at step 3000, before the run's last frame at step 3200 " \
           "(n_steps = 3200)" in err


# ----------------------------------------------------------------------------------- run.json


@pytest.mark.parametrize("key", ["dump_every", "y_wall", "dt", "width", "n_steps"])
def test_run_json_without_a_key(run, capsys, key):
    edit_json(run / "run.json", **{key: None})
    err = refused(capsys, run)
    assert f"{run / 'run.json'}: lacks the key(s) {key} (no defaults: each changes the " \
           "numbers of the analysis)  [--partial cannot go past this]" in err
    err = refused(capsys, run, "--partial")          # --partial does not go past it
    assert f"lacks the key(s) {key}" in err


def test_run_json_keys_are_exact(run, capsys):
    """An alias (the old reader's dump_interval for dump_every) is not read."""
    data = read_json(run / "run.json")
    data["dump_interval"] = data.pop("dump_every")
    (run / "run.json").write_text(json.dumps(data))
    assert "lacks the key(s) dump_every" in refused(capsys, run)


def test_run_json_invalid(run, capsys):
    text = (run / "run.json").read_text()
    (run / "run.json").write_text(text[: len(text) // 2])
    err = refused(capsys, run)
    assert f"{run / 'run.json'}: not valid JSON (" in err


def test_run_json_missing(run, capsys):
    (run / "run.json").unlink()
    err = refused(capsys, run)
    assert f"{run / 'run.json'}: missing: every run folder needs its run.json" in err


# ------------------------------------------------------------------------- the dump's frames


def test_dump_spacing_is_not_dump_every(run, capsys):
    edit_json(run / "run.json", dump_every=100)
    err = refused(capsys, run)
    assert f"{run / DUMP}: frames are 50 steps apart but run.json says every 100 steps: the " \
           "file and run.json are not of the same run" in err


def test_dump_of_another_run(run, capsys):
    """A deck re-run into an old folder: run.json of the new run (dt 5 times smaller, the
    same 0.5 ns between frames: dump_every 250, n_steps 15000), the dump of the old one."""
    data = read_json(run / "run.json")
    edit_json(run / "run.json", dt=data["dt"] / 5, dump_every=250, n_steps=5 * N_STEPS)
    write_complete(run, 5 * N_STEPS)
    err = refused(capsys, run)
    assert f"{run / DUMP}: frames are 50 steps apart but run.json says every 250 steps" in err


def test_box_width_is_not_run_json_width(run, capsys):
    width = read_json(run / "run.json")["width"]
    edit_json(run / "run.json", width=1.5 * width)
    err = refused(capsys, run)
    assert f"{run / DUMP}: the box is {width:.9g} m wide but run.json width is " \
           f"{1.5 * width:.9g} m: the dump and run.json are not of the same run" in err


def test_duplicate_frame(run, capsys):
    fr = frames(run / DUMP)
    write_frames(run / DUMP, fr[:21] + [fr[20]] + fr[21:])
    err = refused(capsys, run)
    assert f"{run / DUMP}: step 1000 follows step 1000: duplicate or out-of-order frames" in err


def test_missing_frame(run, capsys):
    fr = frames(run / DUMP)
    write_frames(run / DUMP, fr[:20] + fr[21:])
    err = refused(capsys, run)
    assert f"{run / DUMP}: frames missing between steps 950 and 1050 (every 50 steps " \
           "expected)" in err


def test_first_frame_not_at_step_0(run, capsys):
    fr = frames(run / DUMP)
    write_frames(run / DUMP, fr[1:])
    err = refused(capsys, run)
    assert f"{run / DUMP}: the first frame is at step 50, not 0" in err


def test_frame_with_the_wrong_number_of_atom_lines(run, capsys):
    fr = frames(run / DUMP)
    lines = fr[30].split(b"\n")
    n = int(lines[3])
    fr[30] = b"\n".join(lines[:12] + lines[13:])             # one atom line less
    write_frames(run / DUMP, fr)
    err = refused(capsys, run)
    assert f"{run / DUMP}: the frame of step 1500 has {n - 1} atom lines, not {n} (ITEM: " \
           "NUMBER OF ATOMS); 30 whole frames before it" in err


def test_truncated_gzip(run, capsys):
    """The compressed file cut in the middle (of a frame): named, no EOFError traceback;
    --partial analyses the whole frames before the cut."""
    raw = (run / DUMP).read_bytes()
    (run / DUMP).write_bytes(raw[: len(raw) // 2])
    err = refused(capsys, run)
    assert f"{run / DUMP}: the gzip stream ends before its end marker (a truncated file" in err
    check = inspect_run(run)
    whole = check.n_frames
    assert 20 < whole < 40
    rc, out, err = dm2(capsys, "analyze", run, "--quiet", "--no-figures", "--partial")
    assert rc == 0, err
    m = read_json(run / "analysis" / "metrics.json")
    assert m["partial"] is True
    assert any("truncated file" in p for p in m["problems"])
    assert (run / "report.md").read_text().splitlines()[0].startswith("PARTIAL RUN: ")


def test_corrupt_gzip_bytes(run, capsys):
    """Garbage in the middle of the compressed stream: refused, the dump named; --partial
    analyses the whole frames before the garbage."""
    raw = bytearray((run / DUMP).read_bytes())
    mid = len(raw) // 2
    raw[mid: mid + 64] = bytes(range(64))
    (run / DUMP).write_bytes(bytes(raw))
    err = refused(capsys, run)
    assert f"{run / DUMP}: the frame of step 1450 has " in err
    assert "whole frames before it" in err
    assert inspect_run(run).n_frames == 29
    rc, out, err = dm2(capsys, "analyze", run, "--quiet", "--no-figures", "--partial")
    assert rc == 0, err
    assert read_json(run / "analysis" / "metrics.json")["partial"] is True


def test_corrupt_gzip_crc(run, capsys):
    """A wrong CRC in the gzip trailer (every frame decompresses, the check fails at the end):
    zlib's error named with the file; the frames before the last are whole."""
    raw = bytearray((run / DUMP).read_bytes())
    raw[-8:-4] = bytes(b ^ 0xFF for b in raw[-8:-4])
    (run / DUMP).write_bytes(bytes(raw))
    err = refused(capsys, run)
    assert f"{run / DUMP}: corrupt data (BadGzipFile: CRC check failed" in err
    assert inspect_run(run).n_frames == 60


def test_not_a_gzip_file(run, capsys):
    raw = bytearray((run / DUMP).read_bytes())
    raw[:4] = b"junk"
    (run / DUMP).write_bytes(bytes(raw))
    err = refused(capsys, run, "--partial")           # nothing readable: --partial refuses
    assert f"{run / DUMP}: corrupt data (BadGzipFile: Not a gzipped file" in err


def test_no_traceback_through_python_m(run):
    """``python -m dm2tools analyze`` on a truncated gzip: exit status 1, one message."""
    raw = (run / DUMP).read_bytes()
    (run / DUMP).write_bytes(raw[: len(raw) // 3])
    proc = subprocess.run([sys.executable, "-m", "dm2tools", "analyze", str(run), "--quiet"],
                          capture_output=True, text=True, env=dict(os.environ), timeout=300)
    assert proc.returncode == 1
    assert "Traceback" not in proc.stderr
    assert f"{run / DUMP}: the gzip stream ends before its end marker" in proc.stderr
    assert not (run / "analysis").exists()


# ------------------------------------------------------------------------ the other outputs


def test_breaks_missing_for_the_ejecta(run, capsys):
    (run / "breaks.dump").unlink()
    err = refused(capsys, run)
    assert f"{run / 'breaks.dump'}: missing: the broken links" in err
    # the front analysis does not need it
    rc, out, err = dm2(capsys, "front", run, "--quiet")
    assert rc == 0, err


def test_fs_grains_ending_early(run, capsys):
    """fs_grains.txt (a block every fs_every = 10 steps) cut after the block of step 1500."""
    lines = (run / "fs_grains.txt").read_text().splitlines(keepends=True)
    cut = next(k for k, line in enumerate(lines) if line.split()[:1] == ["1510"])
    (run / "fs_grains.txt").write_text("".join(lines[:cut]))
    err = refused(capsys, run)
    assert f"{run / 'fs_grains.txt'}: ends at step 1500, before the run's last block at step " \
           "3000" in err
    # the free-surface analysis alone needs it too; the front analysis does not
    assert "fs_grains.txt: ends at step 1500" in refused(capsys, run, command="freesurface")
    rc, out, err = dm2(capsys, "front", run, "--quiet")
    assert rc == 0, err


def test_fs_grains_cut_in_a_block(run, capsys):
    lines = (run / "fs_grains.txt").read_text().splitlines(keepends=True)
    cut = next(k for k, line in enumerate(lines) if line.split()[:1] == ["1510"])
    (run / "fs_grains.txt").write_text("".join(lines[:cut + 3]))     # 2 rows of the block
    err = refused(capsys, run)
    assert f"{run / 'fs_grains.txt'}: a block is cut short or not numbers after the last " \
           "whole one (step 1500)" in err


def test_breaks_ending_early(run, capsys):
    text = (run / "breaks.dump").read_text().split("ITEM: TIMESTEP\n")
    (run / "breaks.dump").write_text("ITEM: TIMESTEP\n".join(text[:40]))
    err = refused(capsys, run)
    assert f"{run / 'breaks.dump'}: ends at step 1900, before the run's last block at step " \
           "3000" in err


# ------------------------------------------------------------------------------- --partial


def kill(path, step):
    """Make ``path`` a run killed after ``step``: no complete.json, every output cut there
    (the fs_grains.txt in the middle of its next block, as a kill leaves it)."""
    (path / "complete.json").unlink()
    fr = frames(path / DUMP)
    write_frames(path / DUMP, [f for f in fr if step_of(f) <= step])
    blocks = (path / "breaks.dump").read_text().split("ITEM: TIMESTEP\n")
    keep = [b for b in blocks[1:] if int(b.split("\n")[0]) <= step]
    (path / "breaks.dump").write_text("".join("ITEM: TIMESTEP\n" + b for b in keep))
    lines = (path / "fs_grains.txt").read_text().splitlines(keepends=True)
    out = []
    for line in lines:
        head = line.split()
        if not line.startswith("#") and len(head) == 3 and int(head[0]) > step:
            out.append(line)
            break
        out.append(line)
    out += lines[len(out): len(out) + 2]                     # half of the next block
    (path / "fs_grains.txt").write_text("".join(out))


def strip(m):
    return {k: v for k, v in m.items() if k not in ("run", "partial", "problems", "notes")}


def test_partial_on_a_killed_run(run, tmp_path, capsys):
    """A run killed at 90 %: refused; with --partial the report's first line says PARTIAL
    RUN:, metrics.json "partial": true, and the metrics are those of a run that ended there
    (the same demo run made to that end)."""
    kill(run, 2700)
    err = refused(capsys, run)
    assert f"{run / 'complete.json'}: missing" in err
    assert f"{run / DUMP}: ends at step 2700, before the run's last frame at step 3000" in err
    rc, out, err = dm2(capsys, "analyze", run, "--quiet", "--no-figures", "--partial")
    assert rc == 0, err
    first = (run / "report.md").read_text().splitlines()[0]
    assert first.startswith("PARTIAL RUN: ")
    assert "complete.json: missing" in first and "ends at step 2700" in first
    m = read_json(run / "analysis" / "metrics.json")
    assert m["partial"] is True
    assert any("complete.json: missing" in p for p in m["problems"])
    assert read_json(run / "metrics.json")["partial"] is True
    short = tmp_path / "short"
    demo_run(short, t_end=T_KILLED)
    assert check_run(short) == []
    rc, out, err = dm2(capsys, "analyze", short, "--quiet", "--no-figures")
    assert rc == 0, err
    ref = read_json(short / "analysis" / "metrics.json")
    assert strip(m) == strip(ref)


def test_partial_on_a_single_analysis(run, capsys):
    (run / "complete.json").unlink()
    err = refused(capsys, run, command="front")
    assert "complete.json: missing" in err
    assert not (run / "analysis" / "front.json").exists()
    rc, out, err = dm2(capsys, "front", run, "--quiet", "--partial")
    assert rc == 0, err
    assert out.splitlines()[0].startswith("PARTIAL RUN: ")
    s = read_json(run / "analysis" / "front.json")
    assert s["partial"] is True and "complete.json: missing" in s["problems"][0]


def test_report_of_partial_metrics_needs_partial(run, tmp_path, capsys):
    (run / "complete.json").unlink()
    rc, _, err = dm2(capsys, "analyze", run, "--quiet", "--no-figures", "--partial",
                     "--only", "front")
    assert rc == 0, err
    out = tmp_path / "rep"
    rc, _, err = dm2(capsys, "report", run, "--out", out, "--no-detector-check")
    assert rc == 1 and "complete.json: missing" in err and not out.exists()
    # a folder of metrics alone (no run.json): its metrics' "partial" flag
    alone = tmp_path / "alone"
    (alone / "analysis").mkdir(parents=True)
    shutil.copy(run / "analysis" / "metrics.json", alone / "analysis" / "metrics.json")
    rc, _, err = dm2(capsys, "report", alone, "--out", out, "--no-detector-check")
    assert rc == 1 and not out.exists()
    assert f"{alone}: analysis/metrics.json is of a partial analysis (" in err
    for folder in (run, alone):
        rc, _, err = dm2(capsys, "report", folder, "--out", out, "--no-detector-check",
                         "--partial")
        assert rc == 0, err
        assert (out / "report.md").read_text().startswith("PARTIAL RUN: ")
        assert read_json(out / "metrics.json")["partial"] is True


# ------------------------------------------------------------- the periodic boundary in x


def set_x(path, values):
    """Rewrite the dump with element id -> x (exact, %.17g) in every frame."""
    out = []
    for f in frames(path):
        lines = f.split(b"\n")
        names = lines[8].split()[2:]
        ix, iid = names.index(b"x"), names.index(b"id")
        for k in range(9, len(lines)):
            words = lines[k].split()
            if words and int(words[iid]) in values:
                words[ix] = b"%.17g" % values[int(words[iid])]
                lines[k] = b" ".join(words)
        out.append(b"\n".join(lines))
    write_frames(path, out)


def test_elements_at_the_periodic_boundary(run, tmp_path, capsys):
    """One element at x = -2.5e-22 m (just below 0 of the box [0, width)) and one at
    width (1 - 1e-16): every analysis and figure runs, and gives the numbers of the same run
    with the x wrapped into [0, width)."""
    width = read_json(run / "run.json")["width"]
    first = frames(run / DUMP)[0].split(b"\n")
    rows = np.array([line.split() for line in first[9:] if line], dtype=float)
    names = first[8].decode().split()[2:]
    spec = rows[:, names.index("type")] == 1
    at0 = rows[spec & (rows[:, names.index("x")] == 0.0), names.index("id")].astype(int)
    a, b = int(at0[0]), int(at0[len(at0) // 2])
    wrapped = tmp_path / "wrapped"
    shutil.copytree(run, wrapped)
    edge = width * (1 - 1e-16)
    assert edge < width
    set_x(run / DUMP, {a: -2.5e-22, b: edge})
    set_x(wrapped / DUMP, {a: 0.0, b: edge})        # -2.5e-22 wrapped into [0, width)
    rc, out, err = dm2(capsys, "analyze", run, "--quiet")             # with the figures
    assert rc == 0, err
    assert (run / "analysis" / "ejecta.png").is_file()
    for name in REGISTRY.frame_analyses():
        rc, out, err = dm2(capsys, name, run, "--quiet")
        assert rc == 0, f"{name}: {err}"
    rc, out, err = dm2(capsys, "analyze", wrapped, "--quiet", "--no-figures")
    assert rc == 0, err
    m = read_json(run / "analysis" / "metrics.json")
    w = read_json(wrapped / "analysis" / "metrics.json")
    assert strip(m) == strip(w)


def test_wrap_periodic():
    from dm2tools.rundir import wrap_periodic
    w = 9.7868985209640844102e-05
    x = np.array([-2.5e-22, 0.0, w * (1 - 1e-16), w, w + 1e-6, -1e-6])
    got = wrap_periodic(x, 0.0, w)
    assert np.all((got >= 0) & (got < w))
    assert got[0] == 0.0 and got[3] == 0.0
    assert got[4] == pytest.approx(1e-6) and got[5] == pytest.approx(w - 1e-6)


# -------------------------------------------------------------------------------- campaign


def test_campaign_done_from_the_marker_only(tmp_path):
    deck = ImpactDeck(tmp_path / "impact.in")
    out = tmp_path / "camp" / "v89_s1"
    out.mkdir(parents=True)
    # a log that ended is not enough
    (out / "run.json").write_text("{}")
    (out / DUMP).write_bytes(gzip.compress(b""))
    (out / "log.lammps").write_text("Total wall time: 0:01:00\n")
    assert not run_is_complete(out)
    assert run_mode(out) == ("overwrite", "incomplete without checkpoint, to run again from "
                                          "the start")
    (out / "checkpoint.1000.restart").write_text("")
    assert run_mode(out)[0] == "resume"
    write_complete(out, 3000)
    assert run_is_complete(out)
    assert run_mode(out) == ("skip", "done, skipped")
    assert run_mode(out, force=True)[0] == "overwrite"
    assert run_mode(tmp_path / "camp" / "new") == (None, "to run")


def test_campaign_commands(tmp_path):
    deck = ImpactDeck(tmp_path / "impact.in")
    root = tmp_path / "camp"
    for seed, files in ((1, ["run.json"]), (2, ["run.json", "checkpoint.500.restart"]),
                        (3, [])):
        (root / f"v89_s{seed}").mkdir(parents=True)
        for f in files:
            (root / f"v89_s{seed}" / f).write_text("{}")
    write_complete(root / "v89_s3", 100)
    runs = {r.seed: r for r in plan(deck, [89.0], [1, 2, 3, 4], root)}
    assert runs[1].cmd[-3:] == ["-var", "overwrite", "yes"] and not runs[1].done
    assert runs[2].cmd[-3:] == ["-var", "resume", "yes"] and not runs[2].done
    assert runs[3].done and "resume" not in runs[3].cmd and "overwrite" not in runs[3].cmd
    assert "resume" not in runs[4].cmd and "overwrite" not in runs[4].cmd
    forced = {r.seed: r for r in plan(deck, [89.0], [3], root, force=True)}
    assert forced[3].cmd[-3:] == ["-var", "overwrite", "yes"] and not forced[3].done

"""tools/run: the ranks (nproc by default, -np N, no mpirun on one core), the deck, and the
analysis after an impact deck (the run folder the deck writes), by its dry run
(DM2_RUN_DRY=1: prints the commands, runs nothing); and end to end on the tiny deck with
--analyze (the real 89 m/s impact takes minutes: not run here)."""

import os
import subprocess
from pathlib import Path

from dm2tools.synthetic import TINY_DECK

REPO = Path(__file__).resolve().parents[2]
RUN = REPO / "tools" / "run"
INPUTS = REPO / "inputs"


def tools_run(*args, env=None, check=True, cwd=None, timeout=60):
    full = dict(os.environ)
    full.update(env or {})
    proc = subprocess.run([str(RUN), *map(str, args)], env=full, capture_output=True,
                          text=True, timeout=timeout, cwd=cwd)
    if check:
        assert proc.returncode == 0, proc.stdout + proc.stderr
    return proc


def dry(*args, env=None, **kw):
    """The commands of a dry run: {"setup": ..., "lmp": ..., "analysis": ...}."""
    proc = tools_run(*args, env={"DM2_RUN_DRY": "1", **(env or {})}, **kw)
    lines = [x[len("[run] dry: "):] for x in proc.stdout.splitlines()
             if x.startswith("[run] dry: ")]
    assert len(lines) == 3, proc.stdout
    return {"setup": lines[0], "lmp": lines[1], "analysis": lines[2]}


def fake_nproc(tmp_path, n):
    """A PATH whose nproc says n."""
    bin_ = tmp_path / "bin"
    bin_.mkdir(exist_ok=True)
    (bin_ / "nproc").write_text(f"#!/bin/sh\necho {n}\n")
    (bin_ / "nproc").chmod(0o755)
    return {"PATH": f"{bin_}:{os.environ['PATH']}"}


def test_default_is_the_89_impact_on_every_core_then_its_analysis():
    cmds = dry()
    n = int(subprocess.run(["nproc"], capture_output=True, text=True, check=True).stdout)
    assert cmds["setup"] == f"{REPO}/tools/setup"
    deck = f"lmp -in {INPUTS / 'impact_89.in'}"
    assert cmds["lmp"] == f"cd {INPUTS} && " + (f"mpirun -np {n} {deck}" if n > 1 else deck)
    assert cmds["analysis"] == f"dm2 analyze {REPO / 'out' / 'impact_89'}"


def test_one_core_runs_lmp_without_mpirun(tmp_path):
    cmds = dry(env=fake_nproc(tmp_path, 1))
    assert cmds["lmp"] == f"cd {INPUTS} && lmp -in {INPUTS / 'impact_89.in'}"
    cmds = dry(env=fake_nproc(tmp_path, 8))
    assert cmds["lmp"] == f"cd {INPUTS} && mpirun -np 8 lmp -in {INPUTS / 'impact_89.in'}"


def test_np_chooses_the_ranks(tmp_path):
    env = fake_nproc(tmp_path, 8)
    assert dry("-np", 3, env=env)["lmp"].endswith(f"&& mpirun -np 3 lmp -in "
                                                  f"{INPUTS / 'impact_89.in'}")
    assert dry("-np", 1, env=env)["lmp"] == f"cd {INPUTS} && lmp -in {INPUTS / 'impact_89.in'}"
    for bad in ("0", "x", ""):
        proc = tools_run("-np", bad, env={"DM2_RUN_DRY": "1"}, check=False)
        assert proc.returncode == 2 and "-np" in proc.stderr and proc.stdout == ""


def test_the_run_folder_of_an_impact_deck(tmp_path):
    env = fake_nproc(tmp_path, 1)
    out = REPO / "out"
    # v from -var v (rounded as the deck rounds it), from the wrapper, -var out as given
    assert dry("-var", "v", "175.4", env=env)["analysis"] == f"dm2 analyze {out / 'impact_175'}"
    c = dry("impact_250.in", "-var", "seed", "7", env=env)
    assert c["lmp"] == f"cd {INPUTS} && lmp -in {INPUTS / 'impact_250.in'} -var seed 7"
    assert c["analysis"] == f"dm2 analyze {out / 'impact_250'}"
    assert dry("impact.in", env=env)["analysis"] == f"dm2 analyze {out / 'impact_89'}"
    assert dry("impact.in", "-var", "out", "../out/mine", env=env)["analysis"] == \
        f"dm2 analyze {out / 'mine'}"
    assert dry("-var", "out", tmp_path / "abs", env=env)["analysis"] == \
        f"dm2 analyze {tmp_path / 'abs'}"
    # the 3D impact is not analysed (the analysis is 2D); neither is a deck that is no impact
    assert "no analysis" in dry("impact_89_3d.in", env=env)["analysis"]
    assert "no analysis" in dry("impact.in", "-var", "dim", "3", env=env)["analysis"]
    c = dry("smoke.in", env=env)
    assert c["lmp"] == f"cd {INPUTS} && lmp -in {INPUTS / 'smoke.in'}"
    assert "not an impact deck: no analysis" in c["analysis"]
    # unless told: --analyze DIR (relative to where tools/run is started), --no-analyze
    c = dry("--analyze", "runs/a", "smoke.in", env=env, cwd=tmp_path)
    assert c["analysis"] == f"dm2 analyze {tmp_path / 'runs' / 'a'}"
    assert "no analysis" in dry("--no-analyze", env=env)["analysis"]
    proc = tools_run("nosuch.in", env={"DM2_RUN_DRY": "1"}, check=False)
    assert proc.returncode == 1 and "no such deck" in proc.stderr


def test_a_real_run_then_its_analysis(dm2_env, tmp_path):
    """The tiny deck through tools/run (its setup done: DM2_RUN_NO_SETUP), analysed with
    --analyze; the last line is the report's path."""
    deck = tmp_path / "tiny.in"
    deck.write_text(TINY_DECK.replace("variable steps index 2000",
                                      "variable steps index 1500"))
    run = tmp_path / "run"
    run.mkdir()
    proc = tools_run("-np", 2, "--analyze", run, deck, "-var", "out", run, "-log",
                     run / "log.lammps", env={**dm2_env, "DM2_RUN_NO_SETUP": "1"},
                     timeout=600)
    lines = proc.stdout.strip().splitlines()
    assert lines[0] == f"[run] {deck} on 2 rank(s), in {INPUTS}"
    assert lines[-1] == f"[run] report: {run / 'report.md'}"
    assert (run / "report.md").is_file() and (run / "metrics.json").is_file()
    figs = sorted((run / "analysis").glob("*.png"))
    assert figs and f"[run] figures: {run}/analysis/ ({len(figs)} figures)" in proc.stdout


def test_help():
    out = tools_run("--help").stdout
    assert out.startswith("tools/run — the main job")
    assert "tools/run -np 4 [deck.in]" in out and "DM2_RUN_DRY=1" in out

"""The in-tree route: DM2's sources compiled into LAMMPS itself (tools/build-intree).

This builds a second LAMMPS (mostly from ccache), so it runs in CI (CI=true, as .ci/run sets)
or when asked with DM2_TEST_INTREE=1; otherwise it is reported as skipped, with the reason.
"""

import os
import subprocess
from pathlib import Path

import pytest

from dm2decks import EXAMPLE_NAMES, EXAMPLES, check_example_log, run_deck, run_every_style

pytestmark = pytest.mark.skipif(
    os.environ.get("CI") != "true" and os.environ.get("DM2_TEST_INTREE") != "1",
    reason="in-tree build is checked when CI=true or DM2_TEST_INTREE=1",
)


@pytest.fixture(scope="module")
def intree_lmp(dm2_env, repo_root):
    proc = subprocess.run(
        [str(repo_root / "tools" / "build-intree")], env=dm2_env, stdout=subprocess.PIPE,
        stderr=subprocess.PIPE, text=True, timeout=3600,
    )
    assert proc.returncode == 0, f"tools/build-intree failed:\n{proc.stderr[-4000:]}"
    lmp = Path(proc.stdout.strip().splitlines()[-1])
    assert lmp.is_file() and os.access(lmp, os.X_OK), f"not an executable: {lmp}"
    return lmp


def test_intree_lmp_uses_its_own_library(intree_lmp, dm2_env):
    ldd = subprocess.run(["ldd", str(intree_lmp)], env=dm2_env, capture_output=True, text=True)
    line = next(ln for ln in ldd.stdout.splitlines() if "liblammps.so" in ln)
    assert str(intree_lmp.parent) in line, f"in-tree lmp links {line.strip()}"


@pytest.mark.parametrize("np", [1, 2])
def test_intree_lmp_runs_smoke_input(intree_lmp, run_lmp, repo_root, np):
    deck = repo_root / "inputs" / "smoke.in"
    assert deck.is_file(), f"{deck} is missing"
    run = run_lmp(infile=deck, cwd=deck.parent, np=np, exe=intree_lmp,
                  unset=["LAMMPS_PLUGIN_PATH"]).check()
    assert "Total wall time" in run.log
    assert "Loading plugin" not in run.log, "the in-tree lmp loaded a plugin"


@pytest.mark.parametrize("name", EXAMPLE_NAMES)
def test_intree_lmp_runs_the_examples_and_exits_cleanly(intree_lmp, dm2_env, tmp_path, name):
    """The examples with the in-tree lmp: exit status 0 and the thermo output of the plugin's
    reference log (same sources, same build options: the same numbers)."""
    env = {k: v for k, v in dm2_env.items() if k != "LAMMPS_PLUGIN_PATH"}
    screen = run_deck(intree_lmp, env, tmp_path, EXAMPLES / f"in.{name}", {}, cwd=tmp_path,
                      timeout=300)
    assert "Loading plugin" not in screen
    check_example_log(name, (tmp_path / "log.lammps").read_text())



def test_intree_lmp_exits_cleanly_with_every_dm2_style(intree_lmp, dm2_env, tmp_path):
    """Every DM2 style at once (pair, fix dm2/heat, the five computes, dumped): exit status 0
    after the run too, when LAMMPS deletes its styles. Force is deleted before Modify, so a fix
    or compute that tells the pair style it goes must not follow the null Force then (fix
    dm2/heat's destructor did: a segmentation fault at exit, after a finished run)."""
    env = {k: v for k, v in dm2_env.items() if k != "LAMMPS_PLUGIN_PATH"}
    run_every_style(intree_lmp, env, tmp_path)

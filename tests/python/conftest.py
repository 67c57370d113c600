"""Fixtures for the LAMMPS-level tests: the environment of env.sh, lmp, and LAMMPS runners.

Run through tools/test (which runs tools/setup and sources env.sh). Run directly with the venv's
python (`.venv/bin/python -m pytest tests`), env.sh is read here. A test that needs something
tools/setup makes (env.sh, lmp, the plugin, the Python module) fails when it is missing: no skip.
"""

import os
import re
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
ENV_SH = REPO / "env.sh"
PLUGIN = REPO / "build" / "dm2plugin.so"

# generous: a 2-core machine may be busy with a build
RUN_TIMEOUT = 300


def read_env_sh():
    """The environment after `source env.sh`, as a dict (None if env.sh does not exist)."""
    if not ENV_SH.is_file():
        return None
    out = subprocess.run(
        ["bash", "-c", 'source "$1" && env -0', "bash", str(ENV_SH)],
        check=True, capture_output=True,
    ).stdout.decode()
    return dict(item.split("=", 1) for item in out.split("\0") if "=" in item)


@pytest.fixture(scope="session")
def repo_root():
    return REPO


@pytest.fixture(scope="session")
def dm2_env():
    """os.environ as after `source env.sh`; also applied to this process (for the Python module)."""
    env = read_env_sh()
    if env is None:
        pytest.fail(f"{ENV_SH} is missing: run tools/setup (or tools/test, which runs it)")
    for key in ("DM2_LAMMPS_INSTALL", "DM2_LAMMPS_BUILD", "DM2_LAMMPS_SRC", "LAMMPS_PLUGIN_PATH"):
        if not env.get(key):
            pytest.fail(f"env.sh does not set {key}: re-run tools/setup")
    os.environ.update(env)
    return env


@pytest.fixture(scope="session")
def lmp(dm2_env):
    """Path of the lmp of the project's LAMMPS build (first on PATH after env.sh)."""
    path = shutil.which("lmp", path=dm2_env["PATH"])
    if path is None:
        pytest.fail("no lmp on PATH after sourcing env.sh: re-run tools/setup")
    expected = Path(dm2_env["DM2_LAMMPS_INSTALL"]) / "bin" / "lmp"
    assert Path(path) == expected, f"lmp on PATH is {path}, not the project's {expected}"
    return path


@pytest.fixture(scope="session")
def plugin_file():
    if not PLUGIN.is_file():
        pytest.fail(f"{PLUGIN} is missing: build it (tools/setup, or ninja -C build)")
    return PLUGIN


@dataclass
class Run:
    """Result of one LAMMPS run: exit code, screen output, log file text."""

    returncode: int
    stdout: str
    log: str
    cmd: list

    @property
    def text(self):
        """Screen output and log together (`info` writes to the screen only)."""
        return self.stdout + "\n" + self.log

    def check(self):
        assert self.returncode == 0, (
            f"{' '.join(self.cmd)} exited with {self.returncode}:\n{self.stdout[-4000:]}"
        )
        return self


@pytest.fixture
def run_lmp(dm2_env, lmp, tmp_path):
    """run_lmp(text=None, np=1, env=None, unset=(), exe=None, infile=None, cwd=None) -> Run.

    Runs `lmp -in` on `text` (written to an input file in a fresh folder) or on `infile`,
    through `mpirun -np N` when np > 1, in `cwd` (default: the fresh folder), with the log
    file in the fresh folder. `env` adds variables, `unset` removes them (e.g.
    LAMMPS_PLUGIN_PATH), `exe` replaces the lmp executable.
    """
    counter = iter(range(1000))

    def run(text=None, np=1, env=None, unset=(), exe=None, infile=None, cwd=None):
        workdir = tmp_path / f"run{next(counter)}"
        workdir.mkdir()
        if infile is None:
            infile = workdir / "in.lmp"
            infile.write_text(text)
        logfile = workdir / "log.lammps"
        run_env = dict(dm2_env)
        run_env.update(env or {})
        for key in unset:
            run_env.pop(key, None)
        cmd = [str(exe or lmp), "-nocite", "-in", str(infile), "-log", str(logfile)]
        if np > 1:
            mpirun = shutil.which("mpirun", path=run_env["PATH"])
            assert mpirun, "no mpirun on PATH after sourcing env.sh"
            cmd = [mpirun, "-np", str(np)] + cmd
        proc = subprocess.run(
            cmd, cwd=cwd or workdir, env=run_env, stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT, text=True, timeout=RUN_TIMEOUT,
        )
        log = logfile.read_text() if logfile.is_file() else ""
        return Run(proc.returncode, proc.stdout, log, cmd)

    return run


@pytest.fixture
def make_lammps(dm2_env):
    """make_lammps(extra_cmdargs=()) -> a lammps.lammps object (closed after the test)."""
    import lammps  # fails (not skips) if the venv lacks the LAMMPS module

    made = []

    def make(extra=()):
        lmp = lammps.lammps(cmdargs=["-nocite", "-log", "none", "-screen", "none", *extra])
        made.append(lmp)
        return lmp

    yield make
    for lmp in made:
        lmp.close()


def plugin_list_entries(text):
    """The (style, name) pairs of the `N: <style> style plugin <name>` lines of `plugin list`."""
    return re.findall(r"^\s*\d+: (\S+) style plugin (\S+)\s*$", text, flags=re.M)


@pytest.fixture(scope="session")
def plugin_entries():
    return plugin_list_entries


@pytest.fixture
def live_process():
    """A process that lives through the test (a sleep), its pid: the holder of a run folder
    or a specimen that is still running."""
    proc = subprocess.Popen(["sleep", "300"])
    yield proc.pid
    proc.kill()
    proc.wait()

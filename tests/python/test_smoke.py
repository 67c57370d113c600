"""Smoke tests: the DM2 plugin loads into the project's LAMMPS, every way it is meant to.

- auto-loading from LAMMPS_PLUGIN_PATH (no `plugin load` line), serial and on 2 MPI ranks;
- an explicit `plugin load <repo>/build/dm2plugin.so` with LAMMPS_PLUGIN_PATH unset;
- through the LAMMPS Python module;
- a plugin built for another LAMMPS version refuses to load, with a clear message;
- the smallest real DM2 input (inputs/smoke.in) runs, serial and on 2 ranks.
"""

import re
import subprocess
import sys
import time
from pathlib import Path

import pytest

PLUGIN_SOURCE = Path(__file__).resolve().parents[2] / "lammps-pkg-dm2" / "src" / "dm2plugin.cpp"


def registered_styles():
    """(style, name) of each entry of the STYLES table in dm2plugin.cpp."""
    table = PLUGIN_SOURCE.read_text().split("STYLES[] = {", 1)[1].split("};", 1)[0]
    return re.findall(r'\{\s*"(\w+)",\s*"([^"]+)"', table)


# The styles `plugin list` must name: the table's, which must include pair dm2.
DM2_STYLES = registered_styles()
assert ("pair", "dm2") in DM2_STYLES, f"pair dm2 not in the STYLES table of {PLUGIN_SOURCE}"

COMM_INFO = "info communication\n"


def lammps_version(dm2_env):
    text = (Path(dm2_env["DM2_LAMMPS_SRC"]) / "src" / "version.h").read_text()
    return re.search(r'#define LAMMPS_VERSION "([^"]+)"', text).group(1)


def nprocs(screen):
    match = re.search(r"Nprocs = (\d+)", screen)
    assert match, "no 'Nprocs = N' (info communication) on the screen"
    return int(match.group(1))


# ---------------------------------------------------------------------------------------------
# lmp


@pytest.mark.parametrize("np", [1, 2])
def test_autoload_from_plugin_path(run_lmp, plugin_entries, dm2_env, np):
    run = run_lmp("plugin list\n" + COMM_INFO, np=np).check()
    plugin_dir = dm2_env["LAMMPS_PLUGIN_PATH"]
    assert re.search(rf"Loaded [1-9]\d* plugins from {re.escape(plugin_dir)}", run.log)
    entries = plugin_entries(run.log)
    for style in DM2_STYLES:
        assert entries.count(style) == 1, f"{style} not listed once in:\n{run.log}"
    assert nprocs(run.stdout) == np


@pytest.mark.parametrize("np", [1, 2])
def test_explicit_plugin_load(run_lmp, plugin_entries, plugin_file, np):
    run = run_lmp(f"plugin load {plugin_file}\nplugin list\n" + COMM_INFO, np=np,
                  unset=["LAMMPS_PLUGIN_PATH"]).check()
    assert "Loading plugin: DM2" in run.log
    assert "Loaded" not in run.log.split("Loading plugin")[0], "auto-loaded although unset"
    entries = plugin_entries(run.log)
    for style in DM2_STYLES:
        assert entries.count(style) == 1, f"{style} not listed once in:\n{run.log}"
    assert nprocs(run.stdout) == np


def test_no_dm2_without_plugin(run_lmp, plugin_entries):
    """Control: without LAMMPS_PLUGIN_PATH and without `plugin load`, LAMMPS has no dm2."""
    run = run_lmp("plugin list\npair_style dm2\n", unset=["LAMMPS_PLUGIN_PATH"])
    assert run.returncode != 0
    assert ("pair", "dm2") not in plugin_entries(run.log)
    assert "Unrecognized pair style 'dm2'" in run.text


def test_lmp_knows_pair_dm2_as_a_style(run_lmp):
    """`info styles pair` of a stock lmp lists dm2 once the plugin is auto-loaded."""
    run = run_lmp("info styles pair\n").check()
    section = run.stdout.split("Pair styles:", 1)[1].split("Info-Info", 1)[0]
    assert "dm2" in section.split()


# ---------------------------------------------------------------------------------------------
# Python module


def test_python_module_autoloads_plugin(make_lammps, dm2_env):
    lmp = make_lammps()
    assert lmp.has_style("pair", "dm2")
    # the module's library is the version of the headers the plugin was built with
    want = time.strptime(lammps_version(dm2_env).replace(" ", ""), "%d%b%Y")
    assert lmp.version() == int(time.strftime("%Y%m%d", want))


EXPLICIT_LOAD = """
import sys, lammps
lmp = lammps.lammps(cmdargs=["-nocite", "-log", "none", "-screen", "none"])
print(lmp.has_style("pair", "dm2"))
lmp.command("plugin load " + sys.argv[1])
print(lmp.has_style("pair", "dm2"))
lmp.close()
"""


def test_python_module_explicit_load(dm2_env, plugin_file):
    """Without LAMMPS_PLUGIN_PATH, in a fresh process (LAMMPS 4 Jul 2026 restores the plugins
    an earlier instance of the process loaded into each new one): no pair dm2 until `plugin
    load`."""
    env = {k: v for k, v in dm2_env.items() if k != "LAMMPS_PLUGIN_PATH"}
    proc = subprocess.run([sys.executable, "-c", EXPLICIT_LOAD, str(plugin_file)], env=env,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["False", "True"]


def test_python_module_is_this_build(dm2_env):
    import lammps

    module_dir = Path(lammps.__file__).resolve().parent
    venv = Path(dm2_env["VIRTUAL_ENV"]).resolve()
    assert venv in module_dir.parents, f"lammps module {module_dir} is not in {venv}"


# ---------------------------------------------------------------------------------------------
# version check


FAKE_VERSION = "1 Jan 2000"


@pytest.fixture(scope="session")
def mismatched_plugin(dm2_env, repo_root, tmp_path_factory):
    """dm2plugin.so built from this checkout but claiming LAMMPS version FAKE_VERSION."""
    build = tmp_path_factory.mktemp("mismatch-build")
    configure = [
        "cmake", "-S", str(repo_root), "-B", str(build), "-G", "Ninja",
        f"-DLAMMPS_SOURCE_DIR={dm2_env['DM2_LAMMPS_SRC']}",
        f"-DLAMMPS_INSTALL_DIR={dm2_env['DM2_LAMMPS_INSTALL']}",
        f"-DDM2_LAMMPS_VERSION_OVERRIDE={FAKE_VERSION}", "-DDM2_BUILD_TESTS=OFF",
    ]
    for cmd in (configure, ["ninja", "-C", str(build), "dm2plugin"]):
        proc = subprocess.run(cmd, env=dm2_env, capture_output=True, text=True, timeout=900)
        assert proc.returncode == 0, f"{' '.join(cmd)} failed:\n{proc.stdout}\n{proc.stderr}"
    plugin = build / "dm2plugin.so"
    assert plugin.is_file()
    return plugin


def assert_refused(run, dm2_env, plugin_entries):
    text = run.text
    assert run.returncode == 1, f"expected a clean error exit (1), got {run.returncode}:\n{text}"
    assert (f"compiled for LAMMPS version '{FAKE_VERSION}' but is loaded into LAMMPS version "
            f"'{lammps_version(dm2_env)}'") in text
    assert "rebuild the plugin" in text
    assert "ERROR" in text
    assert ("pair", "dm2") not in plugin_entries(text)


@pytest.mark.parametrize("np", [1, 2])
def test_version_mismatch_refused_on_plugin_load(run_lmp, mismatched_plugin, dm2_env,
                                                 plugin_entries, np):
    run = run_lmp(f"plugin load {mismatched_plugin}\nplugin list\n", np=np,
                  unset=["LAMMPS_PLUGIN_PATH"])
    assert_refused(run, dm2_env, plugin_entries)


def test_version_mismatch_refused_on_autoload(run_lmp, mismatched_plugin, dm2_env,
                                              plugin_entries):
    run = run_lmp("plugin list\n", env={"LAMMPS_PLUGIN_PATH": str(mismatched_plugin.parent)})
    assert_refused(run, dm2_env, plugin_entries)


# ---------------------------------------------------------------------------------------------
# the smallest real DM2 input


@pytest.mark.parametrize("np", [1, 2])
def test_smoke_input_runs(run_lmp, repo_root, np):
    deck = repo_root / "inputs" / "smoke.in"
    assert deck.is_file(), f"{deck} is missing"
    run = run_lmp(infile=deck, cwd=deck.parent, np=np).check()
    assert "Total wall time" in run.log
    assert nprocs_from_grid(run.log) == np


def nprocs_from_grid(log):
    match = re.search(r"(\d+) by (\d+) by (\d+) MPI processor grid", log)
    assert match, "no 'MPI processor grid' line in the log"
    a, b, c = (int(g) for g in match.groups())
    return a * b * c

"""Several LAMMPS instances in one Python process with pair dm2. LAMMPS (4 Feb 2025) registers a
plugin's styles once per process, so a second instance made while the first is open would have
no pair dm2: the plugin puts its styles into each instance itself (dm2plugin.cpp), so plain
lammps.lammps() instances all know them and run; dm2tools.lmp.new_lammps does the same for
a LAMMPS without LAMMPS_PLUGIN_PATH, and without a plugin file it refuses with a message that
says why and what to do."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

from dm2decks import hex_lattice
from dm2tools.lmp import new_lammps


def small_run(lmp, steps=50):
    """A DM2 lattice run of ``steps`` steps; returns its potential energy."""
    lmp.commands_string(hex_lattice(6, 4))
    lmp.command("velocity all create 300 4928459 dist gaussian")
    lmp.command("timestep 1e-11")
    lmp.command(f"run {steps}")
    return lmp.get_thermo("pe")


@pytest.mark.parametrize("close_first", ["first", "second"])
def test_plain_instances_know_pair_dm2(dm2_env, close_first):
    """Plain lammps.lammps() (the plugin auto-loaded from LAMMPS_PLUGIN_PATH): a second
    instance made while the first is open knows every DM2 style and runs the same numbers;
    closing either leaves the other working, and a third instance knows them too."""
    import lammps

    args = ["-nocite", "-log", "none", "-screen", "none"]
    a = lammps.lammps(cmdargs=args)
    b = c = None
    try:
        b = lammps.lammps(cmdargs=args)
        for lmp in (a, b):
            for style, name in (("pair", "dm2"), ("fix", "dm2/heat"), ("compute", "dm2/energy"),
                                ("compute", "dm2/break/local")):
                assert lmp.has_style(style, name), (style, name)
        pe = small_run(a)
        assert small_run(b) == pytest.approx(pe, rel=1e-12)
        (a if close_first == "first" else b).close()
        other = b if close_first == "first" else a
        other.command("run 20")
        c = lammps.lammps(cmdargs=args)
        assert small_run(c) == pytest.approx(pe, rel=1e-12)
        other.command("run 20")
    finally:
        for lmp in (a, b, c):
            if lmp is not None:
                lmp.close()


@pytest.mark.parametrize("close_first", ["first", "second"])
def test_concurrent_instances_know_pair_dm2(dm2_env, close_first):
    a = new_lammps()
    b = new_lammps()
    c = None
    try:
        for lmp in (a, b):
            for style, name in (("pair", "dm2"), ("fix", "dm2/heat"), ("compute", "dm2/energy"),
                                ("compute", "dm2/stress/atom")):
                assert lmp.has_style(style, name), (style, name)
        pe_a = small_run(a)
        pe_b = small_run(b)
        assert pe_a == pytest.approx(pe_b, rel=1e-12)     # the same run in both
        # closing either leaves the other working, and a third instance knows dm2
        (a if close_first == "first" else b).close()
        other = b if close_first == "first" else a
        other.command("run 20")
        c = new_lammps()
        assert c.has_style("pair", "dm2")
        assert small_run(c) == pytest.approx(pe_a, rel=1e-12)
        other.command("run 20")
    finally:
        for lmp in (a, b, c):
            if lmp is not None:
                lmp.close()


# Without LAMMPS_PLUGIN_PATH, in a fresh process: LAMMPS 4 Jul 2026 restores the plugins an
# earlier instance of the process loaded (other tests) into each new instance
NO_PLUGIN_PATH = """
import sys
import pytest
from dm2tools.lmp import PluginNotLoaded, new_lammps
from test_lammps_instances import small_run
import lammps

plain = lammps.lammps(cmdargs=["-nocite", "-log", "none", "-screen", "none"])
assert not plain.has_style("pair", "dm2"), "auto-loaded without LAMMPS_PLUGIN_PATH"
if sys.argv[1] == "missing":
    with pytest.raises(PluginNotLoaded, match="no pair style dm2 and there is no "
                                              "dm2plugin.so in .*nosuch.*build the plugin"):
        new_lammps(plugin=sys.argv[2] + "/nosuch/dm2plugin.so")
else:
    a = new_lammps(plugin=sys.argv[2])
    b = new_lammps(plugin=sys.argv[2])
    pa, pb = small_run(a), small_run(b)
    assert pa == pytest.approx(pb, rel=1e-12), (pa, pb)
    a.close(); b.close()
plain.close()
print("ok")
"""


def no_plugin_path(dm2_env, *args):
    env = {k: v for k, v in dm2_env.items() if k != "LAMMPS_PLUGIN_PATH"}
    env["PYTHONPATH"] = os.pathsep.join([str(Path(__file__).parent), env.get("PYTHONPATH", "")])
    proc = subprocess.run([sys.executable, "-c", NO_PLUGIN_PATH, *map(str, args)], env=env,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0 and proc.stdout.split()[-1:] == ["ok"], proc.stderr[-3000:]


def test_no_plugin_file_is_a_clear_error(dm2_env, tmp_path):
    """A LAMMPS started without LAMMPS_PLUGIN_PATH (no auto-load) and a plugin file that is
    not there: PluginNotLoaded says why and what to do."""
    no_plugin_path(dm2_env, "missing", tmp_path)


def test_new_lammps_without_plugin_path(dm2_env, repo_root):
    """Without LAMMPS_PLUGIN_PATH nothing is auto-loaded: new_lammps loads the plugin file into
    each instance, two open at once, and both run the same numbers."""
    no_plugin_path(dm2_env, "load", repo_root / "build" / "dm2plugin.so")

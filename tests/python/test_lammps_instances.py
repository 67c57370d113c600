"""Several LAMMPS instances in one Python process with pair dm2: LAMMPS registers a plugin's
styles once per process, so a second instance made while the first is open has no pair dm2
(the control); dm2tools.lmp.new_lammps makes each instance know the DM2 styles, and both run;
without a plugin file it refuses with a message that says why and what to do."""

import pytest

from dm2decks import hex_lattice
from dm2tools.lmp import PluginNotLoaded, new_lammps


def small_run(lmp, steps=50):
    """A DM2 lattice run of ``steps`` steps; returns its potential energy."""
    lmp.commands_string(hex_lattice(6, 4))
    lmp.command("velocity all create 300 4928459 dist gaussian")
    lmp.command("timestep 1e-11")
    lmp.command(f"run {steps}")
    return lmp.get_thermo("pe")


def test_a_second_plain_instance_lacks_pair_dm2(dm2_env):
    """The LAMMPS behaviour the helper is for (auto-load from LAMMPS_PLUGIN_PATH)."""
    import lammps

    args = ["-nocite", "-log", "none", "-screen", "none"]
    first = lammps.lammps(cmdargs=args)
    try:
        second = lammps.lammps(cmdargs=args)
        try:
            assert first.has_style("pair", "dm2")
            assert not second.has_style("pair", "dm2")
        finally:
            second.close()
    finally:
        first.close()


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


def test_no_plugin_file_is_a_clear_error(dm2_env, tmp_path, monkeypatch):
    import lammps

    args = ["-nocite", "-log", "none", "-screen", "none"]
    first = lammps.lammps(cmdargs=args)         # holds DM2's registration in this process
    try:
        with pytest.raises(PluginNotLoaded, match="no pair style dm2 and there is no "
                                                  "dm2plugin.so in .*nosuch.*build the plugin"):
            new_lammps(plugin=tmp_path / "nosuch" / "dm2plugin.so")
    finally:
        first.close()

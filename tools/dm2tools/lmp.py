"""New LAMMPS instances (the LAMMPS Python module) that know the DM2 styles, one or several at a
time in one Python process.

LAMMPS loads the plugins of ``LAMMPS_PLUGIN_PATH`` into each new instance. LAMMPS up to 4 Feb
2025 keeps *one* list of loaded plugins per process: while an instance that loaded
``dm2plugin.so`` is open, a second one finds DM2's styles in that list and skips them. The
plugin then puts its styles into that instance's style maps itself (``dm2plugin.cpp``), so a
plain ``lammps.lammps()`` knows ``pair dm2`` however many instances are open; LAMMPS 4 Jul 2026
restores loaded plugins into each new instance on its own.

:func:`new_lammps` is for a process started without ``LAMMPS_PLUGIN_PATH``: when the new
instance lacks ``pair dm2`` it loads the plugin file (:func:`plugin_file`) into it. If the
instance still lacks them it raises :class:`PluginNotLoaded`, saying why and what to do.

    from dm2tools.lmp import new_lammps
    a = new_lammps()               # -nocite -log none -screen none
    b = new_lammps(["-log", "b.log"])
"""

import os
from pathlib import Path

from .repo import PACKAGE_REPO

PLUGIN_NAME = "dm2plugin.so"
DEFAULT_ARGS = ("-nocite", "-log", "none", "-screen", "none")


class PluginNotLoaded(RuntimeError):
    """A new LAMMPS instance does not know the DM2 styles."""


def plugin_file():
    """The DM2 plugin: the first ``dm2plugin.so`` in the folders of ``LAMMPS_PLUGIN_PATH``
    (where LAMMPS loads it from), else the repository's ``build/dm2plugin.so``; None if none."""
    for d in os.environ.get("LAMMPS_PLUGIN_PATH", "").split(os.pathsep):
        if d and (Path(d) / PLUGIN_NAME).is_file():
            return Path(d) / PLUGIN_NAME
    built = PACKAGE_REPO / "build" / PLUGIN_NAME
    return built if built.is_file() else None


def ensure_dm2(lmp, plugin=None):
    """Make the instance ``lmp`` know the DM2 styles (see the module's text); returns it.
    ``plugin``: the plugin file (default :func:`plugin_file`). Raises :class:`PluginNotLoaded`."""
    if lmp.has_style("pair", "dm2"):
        return lmp
    path = Path(plugin) if plugin is not None else plugin_file()
    if path is None or not path.is_file():
        where = path if path is not None else (
            f"LAMMPS_PLUGIN_PATH ({os.environ.get('LAMMPS_PLUGIN_PATH', 'not set')}) nor "
            f"{PACKAGE_REPO / 'build'}")
        raise PluginNotLoaded(
            f"this LAMMPS instance has no pair style dm2 and there is no {PLUGIN_NAME} in "
            f"{where}: build the plugin (tools/setup, or ninja -C build) and source env.sh")
    lmp.command(f"plugin load {path}")
    if not lmp.has_style("pair", "dm2"):
        raise PluginNotLoaded(
            f"this LAMMPS instance has no pair style dm2 although {path} was loaded into it "
            f"(LAMMPS {lmp.version()}, loaded plugins: {lmp.available_plugins('all')}): is "
            "it a DM2 plugin built from this repository (ninja -C build)?")
    return lmp


def new_lammps(cmdargs=DEFAULT_ARGS, plugin=None, **kwargs):
    """A new ``lammps.lammps(cmdargs=..., **kwargs)`` that knows the DM2 styles, also when other
    instances are open in this process (:func:`ensure_dm2`); closed again if it cannot."""
    import lammps

    lmp = lammps.lammps(cmdargs=list(cmdargs), **kwargs)
    try:
        ensure_dm2(lmp, plugin)
    except Exception:
        lmp.close()
        raise
    return lmp

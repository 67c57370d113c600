"""New LAMMPS instances (the LAMMPS Python module) that know the DM2 styles, one or several at a
time in one Python process.

LAMMPS loads the plugins of ``LAMMPS_PLUGIN_PATH`` into each new instance, but it keeps *one*
list of loaded plugins per process: while an instance that loaded ``dm2plugin.so`` is open, a
second one finds DM2's styles in that list and skips them (``plugin load`` does the same), so
it has no ``pair dm2`` ("Unrecognized pair style 'dm2'"). :func:`new_lammps` makes an instance
and, when it lacks ``pair dm2``, takes DM2's entries out of the process's list from this
instance (``plugin unload``: that removes the styles from this instance and from the list
only; the open instances keep theirs, and the library stays loaded, each load having opened
it once more) and loads the plugin file again, which registers the styles here. If the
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


def dm2_entries(lmp):
    """DM2's (style, name) pairs in the process's list of loaded plugins."""
    return [(style, name) for style, name in lmp.available_plugins("all")
            if name.lower().startswith("dm2")]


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
    for style, name in dm2_entries(lmp):
        # registered by another open instance of this process: out of the list, from here
        lmp.command(f"plugin unload {style} {name}")
    lmp.command(f"plugin load {path}")
    if not lmp.has_style("pair", "dm2"):
        raise PluginNotLoaded(
            f"this LAMMPS instance has no pair style dm2 although {path} was loaded into it: "
            "LAMMPS registers a plugin's styles once per process (another instance that "
            "loaded it is open). Close the other lammps instances first (lmp.close()), or "
            "make this one in another process (multiprocessing, subprocess)")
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

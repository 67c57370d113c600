"""Where the repository is: the decks (``inputs/``) and the default output folders."""

import os
from pathlib import Path

#: the repository this package sits in (tools/dm2tools/ -> the repository root)
PACKAGE_REPO = Path(__file__).resolve().parents[2]


def repo_root(start=None):
    """The repository root: the first folder up from ``start`` (default: cwd) with inputs/ and
    tools/, else the one this package sits in."""
    here = Path(start or os.getcwd()).resolve()
    for d in (here, *here.parents):
        if (d / "inputs").is_dir() and (d / "tools").is_dir():
            return d
    return PACKAGE_REPO

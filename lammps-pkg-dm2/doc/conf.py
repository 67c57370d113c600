# Sphinx configuration of the DM2 package pages (lammps-pkg-dm2/doc/*.rst), for a build of
# these pages on their own (tests/python/test_docs.py builds them with warnings as errors):
#
#   sphinx-build -W -b html lammps-pkg-dm2/doc /tmp/dm2-doc
#
# The pages are written for the LAMMPS manual (doc/src of a LAMMPS tree), so two things of
# that manual are stood in for here:
# - the ``LAMMPS`` lexer of ``.. code-block:: LAMMPS``: LAMMPS's own (doc/utils/sphinx-config/
#   LAMMPSLexer.py of the source tree in $DM2_LAMMPS_SRC, which env.sh sets), else a plain
#   text block;
# - :doc: links to LAMMPS pages (fix_enforce2d, dump, ...) that are not among these: they
#   become links to the page of that name in the LAMMPS online manual.
import os
import sys
from pathlib import Path

project = "DM2 package for LAMMPS"
root_doc = "index"
source_suffix = {".rst": "restructuredtext"}   # the .md notes beside the pages are not pages
exclude_patterns = ["_build"]
extensions = ["sphinx.ext.mathjax"]
html_theme = "alabaster"
LAMMPS_MANUAL = "https://docs.lammps.org/"


def _lammps_lexer():
    src = os.environ.get("DM2_LAMMPS_SRC")
    cfg = Path(src, "doc", "utils", "sphinx-config") if src else None
    if cfg is not None and (cfg / "LAMMPSLexer.py").is_file():
        sys.path.insert(0, str(cfg))
        try:
            import LAMMPSLexer
            return LAMMPSLexer.LAMMPSLexer(startinline=True)
        finally:
            sys.path.remove(str(cfg))
    from pygments.lexers.special import TextLexer
    return TextLexer()


def _lammps_doc(app, env, node, contnode):
    """A :doc: link to a page this build does not have: the LAMMPS manual's page."""
    from docutils import nodes
    if node.get("refdomain") != "std" or node.get("reftype") != "doc":
        return None
    target = node["reftarget"]
    if target in env.found_docs:
        return None
    ref = nodes.reference("", "", internal=False, refuri=f"{LAMMPS_MANUAL}{target}.html")
    ref += contnode
    return ref


def setup(app):
    from sphinx.highlighting import lexers
    lexers["LAMMPS"] = _lammps_lexer()
    app.connect("missing-reference", _lammps_doc)
    return {"parallel_read_safe": True}

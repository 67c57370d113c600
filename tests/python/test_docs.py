"""The package's pages (lammps-pkg-dm2/doc/*.rst) build with Sphinx with no warning (-W: a
warning is an error), with LAMMPS's lexer for ``.. code-block:: LAMMPS`` (from the LAMMPS source
tree of env.sh) and without it (a plain block), and :doc: links to LAMMPS pages that are not
in the package go to the LAMMPS manual (lammps-pkg-dm2/doc/conf.py)."""

import subprocess
import sys

import pytest

DOC = "lammps-pkg-dm2/doc"


def build(repo_root, env, out):
    proc = subprocess.run([sys.executable, "-m", "sphinx", "-W", "--keep-going", "-E", "-q",
                           "-b", "html", "-d", str(out / "doctrees"), str(repo_root / DOC),
                           str(out / "html")],
                          env=env, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-5000:]
    return out / "html"


def test_sphinx_is_installed():
    try:
        import sphinx
    except ImportError:
        pytest.fail("sphinx is missing from the venv: re-run tools/setup "
                    "(tools/requirements.txt pins it)")
    assert sphinx.__version__


def test_every_page_is_in_the_index(repo_root):
    pages = sorted(p.stem for p in (repo_root / DOC).glob("*.rst") if p.stem != "index")
    index = (repo_root / DOC / "index.rst").read_text().split()
    assert [p for p in pages if p not in index] == []


@pytest.mark.parametrize("lexer", ["lammps", "plain"])
def test_docs_build_without_warnings(repo_root, dm2_env, tmp_path, lexer):
    env = dict(dm2_env)
    if lexer == "lammps":
        lexer_py = (f"{env['DM2_LAMMPS_SRC']}/doc/utils/sphinx-config/LAMMPSLexer.py")
        assert __import__("os").path.isfile(lexer_py), f"{lexer_py} is missing"
    else:
        env.pop("DM2_LAMMPS_SRC")
    html = build(repo_root, env, tmp_path)
    page = (html / "compute_dm2_break_local.html").read_text()
    # the column list is one list of 8 items; the LAMMPS pages are linked to the manual
    assert page.count("<li>") >= 8
    assert "https://docs.lammps.org/dump.html" in page
    assert 'href="pair_dm2.html"' in page
    pair = (html / "pair_dm2.html").read_text()
    if lexer == "lammps":
        # LAMMPS's lexer marks the command names (pygments classes inside the block)
        assert '<span class="k">pair_style</span>' in pair
    else:
        assert '<span class="k">pair_style</span>' not in pair

"""The tools/ package (dm2tools): its dependencies carry the pins of tools/requirements.txt, and
`pip install tools/` (a real install, no editable) builds outside the source tree, leaving
tools/ as it was (no build/, no *.egg-info)."""

import re
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
TOOLS = REPO / "tools"
# in requirements.txt's "direct dependencies" but not a need of the package (the tests')
TEST_ONLY = {"pytest", "sphinx"}    # the test suite, not the package (sphinx: test_docs.py)


def canonical(name):
    return re.sub(r"[-_.]+", "-", name).lower()


def requirement_pins():
    """{name: version} of the "direct dependencies" section of tools/requirements.txt."""
    pins, section = {}, None
    for line in (TOOLS / "requirements.txt").read_text().splitlines():
        m = re.match(r"#\s*---\s*(.*?)\s*---", line)
        if m:
            section = m.group(1)
            continue
        line = line.split("#", 1)[0].strip()
        if line and section == "direct dependencies":
            name, _, version = line.partition("==")
            assert version, f"requirements.txt: {line} is not pinned with =="
            pins[canonical(name)] = version
    return pins


def pyproject():
    return tomllib.loads((TOOLS / "pyproject.toml").read_text())


def pins_of(specs):
    out = {}
    for spec in specs:
        m = re.fullmatch(r"\s*([A-Za-z0-9_.-]+)\s*==\s*([^\s;,]+)\s*", spec)
        assert m, f"pyproject.toml: dependency {spec!r} is not an exact pin (==)"
        out[canonical(m.group(1))] = m.group(2)
    return out


def test_dependencies_carry_the_pins_of_requirements_txt():
    req = requirement_pins()
    assert {"numpy", "scipy", "matplotlib", "mdanalysis", "tqdm", "pytest"} <= set(req)
    project = pyproject()["project"]
    deps = pins_of(project["dependencies"])
    assert deps == {k: v for k, v in req.items() if k not in TEST_ONLY}
    assert pins_of(project["optional-dependencies"]["test"]) == \
        {k: v for k, v in req.items() if k in TEST_ONLY}


def git_status(path):
    """git status of ``path``, ignored files too, but not Python's __pycache__/ (pip imports
    the build backend from tools/, which may write its bytecode there, as any import does)."""
    out = subprocess.run(["git", "status", "--porcelain", "--ignored", "--untracked-files=all",
                          "--", str(path)], cwd=REPO, capture_output=True, text=True,
                         check=True).stdout.splitlines()
    return [line for line in out if "__pycache__/" not in line]


def test_pip_install_leaves_the_source_tree_clean(tmp_path):
    before = git_status(TOOLS)
    target = tmp_path / "site"
    proc = subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps",
                           "--no-build-isolation", "--no-index", "--target", str(target),
                           str(TOOLS)], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    after = git_status(TOOLS)
    assert after == before, sorted(set(after) - set(before))
    assert not (TOOLS / "build").exists()
    assert not list(TOOLS.glob("*.egg-info")) and not list(TOOLS.glob("**/*.egg-info"))
    # the installed package: the dm2 command's module and the pins in its metadata
    assert (target / "dm2tools" / "cli.py").is_file()
    assert list((target / "dm2tools" / "analysis").glob("_lamboseen*.so"))   # tools/setup.py
    (meta,) = target.glob("dm2tools-*.dist-info/METADATA")
    requires = [line.split(":", 1)[1].strip() for line in meta.read_text().splitlines()
                if line.startswith("Requires-Dist:") and "extra ==" not in line]
    assert pins_of(requires) == pins_of(pyproject()["project"]["dependencies"])


def test_editable_build_stays_in_place_and_clean(tmp_path):
    """tools/setup's `pip install -e tools` goes through the same backend, in place: the
    editable wheel points at tools/ and leaves nothing there but the compiled module."""
    before = git_status(TOOLS)
    proc = subprocess.run([sys.executable, "-c",
                           "import sys, dm2_build_backend as b; print(b.build_editable(sys.argv[1]))",
                           str(tmp_path)], cwd=TOOLS, capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    wheel = tmp_path / proc.stdout.strip().splitlines()[-1]
    assert wheel.is_file() and wheel.name.startswith("dm2tools-")
    with zipfile.ZipFile(wheel) as z:
        text = "".join(z.read(n).decode(errors="replace") for n in z.namelist()
                       if n.endswith((".pth", ".py")))
    assert str(TOOLS) in text              # it imports from these sources
    # and nothing else changes there but the compiled module of tools/setup.py, built in place
    # (where the editable install imports it from; .gitignore ignores it)
    after = git_status(TOOLS)
    assert set(before) <= set(after)
    new = sorted(set(after) - set(before))
    assert all(re.fullmatch(r"!! tools/dm2tools/.+\.so", line) for line in new), new
    assert not (TOOLS / "build").exists() and not list(TOOLS.glob("**/*.egg-info"))

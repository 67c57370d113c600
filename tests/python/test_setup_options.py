"""tools/setup's choice of LAMMPS (--lammps VERSION, DM2_LAMMPS, the checkout's env.sh): the
options are checked before anything is done, each version's Debian names are consistent, and
this checkout's env.sh records the version it was built with."""

import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
SETUP = REPO / "tools" / "setup"
CONFIG = REPO / "tools" / "lammps-config.sh"


def setup(*args, env=None, script=SETUP):
    e = {k: v for k, v in os.environ.items() if k != "DM2_LAMMPS"}
    e.update(env or {})
    return subprocess.run(["bash", str(script), *args], capture_output=True, text=True,
                          env=e, timeout=60)


def versions():
    out = subprocess.run(["bash", "-c", 'source "$1"; echo "${DM2_LAMMPS_VERSIONS[*]}";'
                          'echo "$DM2_LAMMPS_DEFAULT"', "bash", str(CONFIG)],
                         capture_output=True, text=True, check=True).stdout.split("\n")
    return out[0].split(), out[1]


def test_versions_and_default():
    known, default = versions()
    assert "4Feb2025" in known and "4Jul2026" in known
    assert default in known


@pytest.mark.parametrize("version", versions()[0])
def test_each_version_has_consistent_debian_names(version):
    """DEB_TARBALL is lammps_<DEB_VERSION>.orig.tar.<ext>, the upstream date of DEB_VERSION is
    the version's, and LAMMPS_EXPECTED_VERSION (version.h) is the version spelt with spaces."""
    out = subprocess.run(
        ["bash", "-c", 'source "$1"; dm2_lammps_select "$2" && echo "$DEB_SUITE|$DEB_VERSION|'
         '$DEB_TARBALL|$DEB_TREE|$LAMMPS_EXPECTED_VERSION"', "bash", str(CONFIG), version],
        capture_output=True, text=True, check=True).stdout.strip()
    suite, deb_version, tarball, tree, expected = out.split("|")
    assert suite
    assert re.fullmatch(rf"lammps_{re.escape(deb_version)}\.orig\.tar\.(xz|gz|bz2)", tarball)
    day, month, year = re.fullmatch(r"(\d+)([A-Z][a-z]{2})(\d{4})", version).groups()
    months = "Jan Feb Mar Apr May Jun Jul Aug Sep Oct Nov Dec".split()
    assert deb_version.startswith(f"{year}{months.index(month) + 1:02d}{int(day):02d}+")
    assert expected == f"{int(day)} {month} {year}"
    assert tree == f"lammps-{version}"


def test_unknown_version_is_refused_before_anything_is_done():
    for args, env, source in ((["--lammps", "4Jan1999"], None, "--lammps"),
                              ([], {"DM2_LAMMPS": "4Jan1999"}, "DM2_LAMMPS")):
        proc = setup(*args, env=env)
        assert proc.returncode == 2, proc
        assert f"{source}: unknown LAMMPS version '4Jan1999'" in proc.stderr
        assert "4Feb2025" in proc.stderr and "4Jul2026" in proc.stderr
        assert "[setup]" not in proc.stdout      # not a step was taken
    proc = setup("--lammps")
    assert proc.returncode == 2 and "--lammps needs a VERSION" in proc.stderr
    proc = setup("--frobnicate")
    assert proc.returncode == 2 and "unknown argument '--frobnicate'" in proc.stderr
    assert "Usage: tools/setup [--lammps VERSION]" in proc.stderr


def test_help():
    proc = setup("--help")
    assert proc.returncode == 0 and proc.stdout.startswith("Usage: tools/setup")
    assert "--lammps VERSION" in proc.stdout and "DM2_LAMMPS" in proc.stdout


def test_the_checkouts_choice_is_read_from_env_sh(tmp_path):
    """Without --lammps and DM2_LAMMPS, setup takes the version env.sh recorded (a copy of the
    tools in a scratch checkout whose env.sh names an unknown one: refused, naming env.sh);
    the option wins over it."""
    (tmp_path / "tools").mkdir()
    for name in ("setup", "lammps-config.sh", "apt-mirror.sh"):
        shutil.copy(REPO / "tools" / name, tmp_path / "tools" / name)
    (tmp_path / "env.sh").write_text('export DM2_LAMMPS="4Jan1999"\n')
    proc = setup(script=tmp_path / "tools" / "setup", env={"DM2_CACHE": str(tmp_path / "c")})
    assert proc.returncode == 2
    assert "this checkout's env.sh (its last setup): unknown LAMMPS version '4Jan1999'" \
        in proc.stderr
    proc = setup("--lammps", "4Mar1998", script=tmp_path / "tools" / "setup",
                 env={"DM2_CACHE": str(tmp_path / "c")})
    assert "--lammps: unknown LAMMPS version '4Mar1998'" in proc.stderr


def test_env_sh_records_the_version_built(dm2_env):
    """This checkout's env.sh names the Debian LAMMPS its build is of (version.h)."""
    text = (REPO / "env.sh").read_text()
    m = re.search(r'^export DM2_LAMMPS="(\w+)"$', text, re.M)
    if m is None:
        pytest.skip("env.sh records no Debian LAMMPS (built from LAMMPS_SOURCE_DIR)")
    version_h = (Path(dm2_env["DM2_LAMMPS_SRC"]) / "src" / "version.h").read_text()
    got = re.search(r'#define LAMMPS_VERSION "(.*)"', version_h).group(1)
    assert got.replace(" ", "") == m.group(1)

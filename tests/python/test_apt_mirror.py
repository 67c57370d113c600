"""tools/apt-mirror.sh: the Debian mirror tools/setup reads the LAMMPS source package from is
the machine's own (the first Debian archive of its apt sources: one-line and deb822 files),
else the fixed fallback; on sample apt configurations."""

import subprocess
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
LIB = REPO / "tools" / "apt-mirror.sh"
FALLBACK = "http://deb.debian.org/debian"


def mirror(root=None, files=None):
    """dm2_debian_mirror on an apt configuration under ``root`` made of ``files``
    ({path under etc/apt: text})."""
    if files is not None:
        for name, text in files.items():
            path = root / "etc" / "apt" / name
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(text)
    proc = subprocess.run(["bash", "-c", 'set -euo pipefail; source "$1"; dm2_debian_mirror "$2"',
                           "bash", str(LIB), "" if root is None else str(root)],
                          capture_output=True, text=True, check=True, timeout=30)
    assert proc.stderr == ""
    return proc.stdout.strip()


DEBIAN_SOURCES = """Types: deb
# http://snapshot.debian.org/archive/debian/20250520T000000Z
URIs: http://mirror.example.org/debian/
Suites: bookworm bookworm-updates
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg

Types: deb
URIs: http://mirror.example.org/debian-security
Suites: bookworm-security
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg
"""


def test_deb822(tmp_path):
    assert mirror(tmp_path, {"sources.list.d/debian.sources": DEBIAN_SOURCES}) == \
        "http://mirror.example.org/debian"


def test_one_line_format_with_options_and_comments(tmp_path):
    text = """# deb http://commented.example.org/debian bookworm main
deb http://security.debian.org/debian-security bookworm-security main
deb [arch=amd64 signed-by=/usr/share/keyrings/debian-archive-keyring.gpg] https://ftp.de.debian.org/debian/ bookworm main contrib
deb http://later.example.org/debian bookworm main
"""
    assert mirror(tmp_path, {"sources.list": text}) == "https://ftp.de.debian.org/debian"


def test_vendor_security_and_disabled_entries_fall_back(tmp_path):
    files = {
        "sources.list.d/google-cloud-sdk.list":
            "deb https://packages.cloud.google.com/apt cloud-sdk-bookworm main\n",
        "sources.list.d/nodesource.sources":
            "Types: deb\nURIs: https://deb.nodesource.com/node_20.x\nSuites: nodistro\n"
            "Components: main\n",
        "sources.list.d/ubuntu.list": "deb http://archive.ubuntu.com/ubuntu jammy main\n",
        "sources.list.d/security.list":
            "deb http://deb.debian.org/debian-security bookworm-security main\n",
        "sources.list.d/contrib-only.list": "deb http://c.example.org/debian bookworm contrib\n",
        "sources.list.d/cdrom.list": "deb cdrom:[Debian 12]/ bookworm main\n",
        "sources.list.d/off.sources":
            "Types: deb\nURIs: http://off.example.org/debian\nSuites: bookworm\n"
            "Components: main\nEnabled: no\n",
        "sources.list.d/debian.list.disabled-by-farm":
            "deb http://disabled.example.org/debian bookworm main\n",
    }
    assert mirror(tmp_path, files) == FALLBACK


def test_no_apt_configuration_falls_back(tmp_path):
    assert mirror(tmp_path) == FALLBACK


def test_order_and_deb822_details(tmp_path):
    # sources.list first, then sources.list.d/ in name order; a disabled stanza is skipped, a
    # field may continue on the next lines, field names are case-insensitive
    files = {
        "sources.list.d/b.list": "deb http://b.example.org/debian trixie main\n",
        "sources.list.d/a.sources":
            "Types: deb\nURIs: http://off.example.org/debian\nSuites: trixie\nComponents: main\n"
            "Enabled: no\n\n"
            "types: deb-src deb\nuris:\n http://a.example.org/debian\nSuites: sid\n"
            "Components: main\n",
    }
    assert mirror(tmp_path, files) == "http://a.example.org/debian"
    (tmp_path / "etc" / "apt" / "sources.list").write_text(
        "deb http://first.example.org/debian stable-updates main non-free\n")
    assert mirror(tmp_path) == "http://first.example.org/debian"


def test_this_machine_and_tools_setup():
    assert mirror().startswith(("http://", "https://"))
    setup = (REPO / "tools" / "setup").read_text()
    assert 'source "$REPO/tools/apt-mirror.sh"' in setup
    assert "mirror=$(dm2_debian_mirror)" in setup
    assert "URIs: http://deb.debian.org" not in setup

"""The build backend of tools/ (pyproject.toml): setuptools', with wheels, sdists and their
metadata built from a copy of tools/ in a temporary folder, so that ``pip install tools/``
leaves no ``build/`` or ``dm2tools.egg-info`` in the source tree. Editable installs
(``pip install -e tools``, as tools/setup makes) are setuptools' own, in place: they point at
these sources (and leave nothing in them either)."""

import os
import shutil
import tempfile
from contextlib import contextmanager
from pathlib import Path

from setuptools import build_meta as _setuptools

HERE = Path(__file__).resolve().parent
# what a copy leaves out: build outputs of earlier in-place builds, caches
_IGNORE = shutil.ignore_patterns("build", "dist", "*.egg-info", "__pycache__", "*.pyc",
                                 ".pytest_cache")


@contextmanager
def _in_a_copy():
    with tempfile.TemporaryDirectory(prefix="dm2tools-build-") as tmp:
        src = Path(tmp) / "tools"
        shutil.copytree(HERE, src, ignore=_IGNORE, symlinks=True)
        cwd = os.getcwd()
        os.chdir(src)
        try:
            yield
        finally:
            os.chdir(cwd)


def _abs(folder):
    return None if folder is None else os.path.abspath(folder)


def get_requires_for_build_wheel(config_settings=None):
    with _in_a_copy():
        return _setuptools.get_requires_for_build_wheel(config_settings)


def prepare_metadata_for_build_wheel(metadata_directory, config_settings=None):
    metadata_directory = _abs(metadata_directory)
    with _in_a_copy():
        return _setuptools.prepare_metadata_for_build_wheel(metadata_directory, config_settings)


def build_wheel(wheel_directory, config_settings=None, metadata_directory=None):
    wheel_directory, metadata_directory = _abs(wheel_directory), _abs(metadata_directory)
    with _in_a_copy():
        return _setuptools.build_wheel(wheel_directory, config_settings, metadata_directory)


def get_requires_for_build_sdist(config_settings=None):
    with _in_a_copy():
        return _setuptools.get_requires_for_build_sdist(config_settings)


def build_sdist(sdist_directory, config_settings=None):
    sdist_directory = _abs(sdist_directory)
    with _in_a_copy():
        return _setuptools.build_sdist(sdist_directory, config_settings)


# editable installs: in place (they import from these sources)
get_requires_for_build_editable = _setuptools.get_requires_for_build_editable
prepare_metadata_for_build_editable = _setuptools.prepare_metadata_for_build_editable
build_editable = _setuptools.build_editable

# tools/lammps-config.sh — the LAMMPS this project builds, shared by tools/setup and
# tools/build-intree (sourced, not run). Changing LAMMPS_CMAKE_OPTIONS gives a new build key,
# hence a new build directory; the old one stays in the cache until removed.

# The LAMMPS versions this project builds from Debian's source packages, chosen by DM2_LAMMPS
# (tools/setup --lammps VERSION sets it). The default is Debian 13 "trixie"'s (the stable
# release: the validation report and the benchmark figures were measured with it); 4Jul2026 is
# Debian unstable's, tested with the whole suite as well.
DM2_LAMMPS_VERSIONS=(4Feb2025 4Jul2026)
DM2_LAMMPS_DEFAULT=4Feb2025
# dm2_lammps_select VERSION: sets DEB_SUITE, DEB_VERSION, DEB_TARBALL, DEB_TREE (the directory the
# source is unpacked to) and LAMMPS_EXPECTED_VERSION (version.h); returns 1 for an unknown one.
dm2_lammps_select() {
  case "$1" in
    4Feb2025)
      DEB_SUITE=trixie DEB_VERSION=20250204+dfsg.1 DEB_TARBALL=lammps_20250204+dfsg.1.orig.tar.xz
      DEB_TREE=lammps-4Feb2025 LAMMPS_EXPECTED_VERSION="4 Feb 2025" ;;
    4Jul2026)
      DEB_SUITE=unstable DEB_VERSION=20260704+dfsg DEB_TARBALL=lammps_20260704+dfsg.orig.tar.gz
      DEB_TREE=lammps-4Jul2026 LAMMPS_EXPECTED_VERSION="4 Jul 2026" ;;
    *) return 1 ;;
  esac
}
dm2_lammps_select "$DM2_LAMMPS_DEFAULT"

# The cmake options of the LAMMPS build (install prefix added by tools/setup).
LAMMPS_CMAKE_OPTIONS=(
  -DCMAKE_BUILD_TYPE=Release
  -DBUILD_SHARED_LIBS=ON -DBUILD_MPI=ON -DBUILD_OMP=ON -DFFT=FFTW3 -DLAMMPS_EXCEPTIONS=ON
  -DWITH_JPEG=OFF -DWITH_PNG=ON -DWITH_FFMPEG=OFF
  -DPKG_PLUGIN=ON -DPKG_GRANULAR=ON -DPKG_MOLECULE=ON -DPKG_BPM=ON -DPKG_EXTRA-PAIR=ON
  -DPKG_EXTRA-COMPUTE=ON -DPKG_EXTRA-FIX=ON -DPKG_EXTRA-DUMP=ON -DPKG_OPENMP=ON
  -DPKG_KSPACE=ON
  -DCMAKE_CXX_COMPILER_LAUNCHER=ccache
)
# Packages that `lmp -h` must list (KSPACE is there so that FFTW3 is really linked).
LAMMPS_REQUIRED_PACKAGES=(PLUGIN GRANULAR MOLECULE BPM EXTRA-PAIR EXTRA-COMPUTE EXTRA-FIX
  EXTRA-DUMP OPENMP KSPACE)

# The compiler cache of all LAMMPS builds. Paths under CCACHE_BASEDIR are hashed relative to the
# build directory, so builds whose sources sit at the same relative place share objects.
dm2_ccache_env() {  # $1 = DM2_CACHE
  export CCACHE_DIR=$1/ccache CCACHE_BASEDIR=$1
}

# The build key of a LAMMPS source tree: its version.h, its path and the options above.
lammps_build_key() {  # $1 = LAMMPS source tree
  { cat "$1/src/version.h"; echo "$1"; printf '%s\n' "${LAMMPS_CMAKE_OPTIONS[@]}"; } |
    sha256sum | cut -c1-12
}

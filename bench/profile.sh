#!/bin/bash
# Profile pair dm2 on the benchmark's 2D hexagonal lattice (bench/README.md, "Profile").
#
#   bench/profile.sh [paper|full] [perf|callgrind] [elements] [steps]
#
#   bench/profile.sh paper perf            # 1e5 elements, 500 steps, perf record (cpu-clock)
#   bench/profile.sh full callgrind        # 1e4 elements, 200 steps, valgrind --tool=callgrind
#
# Builds the plugin from the working tree with the project's Release flags plus -g (so the
# profiled code is the code that is benchmarked, with line information) in
# bench/work/profile/build, runs one lmp with it (LAMMPS_PLUGIN_PATH pointing there), and prints
# bench/profile_lines.py's report: by symbol, by source line (inlined helpers charged to the line
# that calls them) and by block of pair_dm2.cpp / dm2_law.cpp. Everything it writes is under
# bench/work/profile.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
repo=$(dirname "$here")
model=${1:-paper}
tool=${2:-perf}
case $tool in
  perf) n=${3:-1e5}; steps=${4:-500} ;;
  callgrind) n=${3:-1e4}; steps=${4:-200} ;;
  *) echo "tool must be perf or callgrind" >&2; exit 2 ;;
esac
case $model in paper|full) ;; *) echo "model must be paper or full" >&2; exit 2 ;; esac

# shellcheck disable=SC1091
source "$repo/env.sh"
work=$repo/bench/work/profile
mkdir -p "$work"
cmake -S "$repo" -B "$work/build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_FLAGS=-g \
  -DLAMMPS_SOURCE_DIR="$DM2_LAMMPS_SRC" -DLAMMPS_INSTALL_DIR="$DM2_LAMMPS_INSTALL" \
  -DDM2_BUILD_TESTS=OFF > "$work/cmake.log"
ninja -C "$work/build" dm2plugin > "$work/ninja.log"
so=$work/build/dm2plugin.so

deck=$work/dm2_${model}_${n}.in
python -c "
import sys
sys.path.insert(0, '$here')
import run_bench as rb
nx, ny = rb.lattice_cells(float('$n'))
g = dict(kind='lattice', nx=nx, ny=ny, label='profile')
open('$deck', 'w').write(rb.deck('dm2_$model', g, int('$steps'), 4928459, 20.0))
print(f'deck $deck: {2 * nx * ny} elements, $steps steps')
"
cd "$work"
export LAMMPS_PLUGIN_PATH=$work/build
if [ "$tool" = perf ]; then
  data=$work/$model.perf.data
  perf record -e cpu-clock -F 2000 -o "$data" lmp -nocite -in "$deck" -log "$work/$model.perf.log" \
    > /dev/null
  grep -A9 "MPI task timing" "$work/$model.perf.log"
  python "$here/profile_lines.py" perf "$data" --so "$so"
else
  out=$work/$model.callgrind.out
  valgrind --tool=callgrind --dump-instr=yes --callgrind-out-file="$out" \
    lmp -nocite -in "$deck" -log "$work/$model.callgrind.log" > "$work/$model.callgrind.screen" 2>&1
  python "$here/profile_lines.py" callgrind "$out" --so "$so"
fi

#!/usr/bin/env bash
# Per vertex per step, CPU time: TVM (github.com/ZhangTao-SJTU/tvm, Okuda 2013 in C++, periodic
# bulk only) against this project's mechanics step on a tissue of the same size. Not run in CI.
#
#   scripts/bench_tvm.sh TVM_CHECKOUT [TURINGVERTEX_BINARY]
#
# TVM_CHECKOUT: a checkout of TVM's source (read only; built out of tree in $WORK). The binary
# defaults to build/turingvertex. Environment: WORK (default /tmp/bench_tvm), L (box edge, cells
# = L^3, default 16: 4096 cells), STEPS1/STEPS2 (TVM step counts, default 50 and 250), REPEAT
# (our timed repetitions, default 50), SEED (default 1).
#
# Method (docs/performance.md "TVM"):
# - TVM: scripts/tvm_topo.py writes a periodic Voronoi tissue of L^3 cells (TVM's own generator
#   needs pyvoro). TVM is run twice, STEPS1 and STEPS2 steps (times below 0, so nothing is
#   dumped; one log line), and the difference of the process CPU times (user + sys) divided by
#   STEPS2 - STEPS1 is its time per step, without its O(N^2) loader. A TVM step: geometry,
#   volume and interface forces, drift removal, an Euler update with the thermal noise drawn
#   (T = 0, so the noise is zero but drawn), and a reconnection scan every 10th step.
# - Ours: `turingvertex generate aggregate --cells L^3` (a free aggregate, not periodic), then
#   `bench gradient` (energy + gradient: TVM's force part) and `bench step` (the full step:
#   energy + gradient + friction solve + Euler update), 1 thread, median process CPU per run.
set -euo pipefail

tvm_src=${1:?usage: bench_tvm.sh TVM_CHECKOUT [TURINGVERTEX_BINARY]}
here=$(cd "$(dirname "$0")/.." && pwd)
tv=${2:-$here/build/turingvertex}
WORK=${WORK:-/tmp/bench_tvm}
L=${L:-16}
STEPS1=${STEPS1:-50}
STEPS2=${STEPS2:-250}
REPEAT=${REPEAT:-50}
SEED=${SEED:-1}
PY=/usr/bin/python3
cells=$((L * L * L))

[ -f "$tvm_src/CMakeLists.txt" ] && [ -f "$tvm_src/tvm.cpp" ] || {
  echo "bench_tvm: $tvm_src is not a TVM checkout (no CMakeLists.txt / tvm.cpp)" >&2
  exit 2
}
[ -x "$tv" ] || { echo "bench_tvm: $tv is not an executable" >&2; exit 2; }
mkdir -p "$WORK"

if [ ! -x "$WORK/build/tvm" ]; then
  cmake -S "$tvm_src" -B "$WORK/build" -DCMAKE_BUILD_TYPE=Release >"$WORK/cmake.log"
  make -C "$WORK/build" -j2 >"$WORK/make.log"
fi
topo=$WORK/sample$cells.topo
[ -f "$topo" ] || "$PY" "$here/scripts/tvm_topo.py" "$L" "$SEED" "$topo"
nv_tvm=$(awk '$1 == "vertices" { print $2; exit }' "$topo")

# CPU seconds (user + sys) of one TVM run of n steps
tvm_run() {
  local n=$1 dir=$WORK/run$1 dt=0.005
  mkdir -p "$dir"
  ln -sf "$topo" "$dir/sample.topo"
  local t0=-100 t1
  t1=$(awk -v a=$t0 -v n="$n" -v d=$dt 'BEGIN { printf "%.6f", a + (n - 1) * d }')
  cat >"$dir/conf" <<EOF
time $t0 $t1 $dt
dump vtk 1e9
log 1e9
s0 5.40
Lth 0.02
T 0
kv 10.
box $L. $L. $L. p p p
EOF
  (cd "$dir" && /usr/bin/time -f "%U %S" -o cpu.txt "$WORK/build/tvm" >out.log 2>&1)
  awk '{ print $1 + $2 }' "$dir/cpu.txt"
}
c1=$(tvm_run "$STEPS1")
c2=$(tvm_run "$STEPS2")

mesh=$WORK/aggregate$cells.obj
[ -f "$mesh" ] || "$tv" generate aggregate --cells "$cells" --seed "$SEED" -o "$mesh" >/dev/null
grad=$("$tv" bench gradient "$mesh" --threads 1 --repeat "$REPEAT" --json)
step=$("$tv" bench step "$mesh" --threads 1 --repeat "$REPEAT" --json)

"$PY" - "$c1" "$c2" "$STEPS1" "$STEPS2" "$nv_tvm" "$cells" "$grad" "$step" <<'EOF'
import json, sys
c1, c2, n1, n2, nv, cells = float(sys.argv[1]), float(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4]), int(sys.argv[5]), int(sys.argv[6])
grad, step = json.loads(sys.argv[7]), json.loads(sys.argv[8])
tvm = 1e6 * (c2 - c1) / (n2 - n1) / nv
print(f"TVM: {cells} cells (periodic), {nv} vertices: CPU {c1:.2f} s ({n1} steps), {c2:.2f} s ({n2} steps)")
print(f"TVM step: {tvm:.4g} us CPU per vertex per step")
for name, r in (("energy+gradient", grad), ("full step (with the friction solve)", step)):
    us = r["cpu_us_per_vertex"]
    print(f"ours, {name}: {r['cells']} cells, {r['vertices']} vertices: {us:.4g} us CPU per vertex "
          f"-> TVM / ours = {tvm / us:.3g}x")
EOF

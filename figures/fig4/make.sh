#!/usr/bin/env bash
# Regenerates Fig 4: (a) constant growth to 4.6 cycles for gamma = 0.01, 1, 100; (b) then growth
# arrested for 2 cycles; (c) re-randomised at 4.6 cycles, then arrested. Renders the final states,
# plots spot counts over time, writes spots.csv.
# usage: figures/fig4/make.sh   (needs build/turingvertex: scripts/setup.sh; JOBS=2 runs two at once)
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd); root=$(cd "$here/../.." && pwd)
tv="$root/build/turingvertex"; out="${OUT:-$root/runs/fig4}"; jobs="${JOBS:-2}"
mkdir -p "$out"
run() {  # name scene gamma [extra --set ...]
  local name=$1 scene=$2 g=$3; shift 3
  [ -f "$out/$name/summary.json" ] && grep -q '"status": "ok"' "$out/$name/summary.json" && return 0
  /usr/bin/time -f "$name: %e s wall, %U s CPU, %M KiB peak" "$tv" run "$here/$scene" --out "$out/$name" \
    --overwrite --quiet --set turing.gamma=$g "$@" 2>>"$out/times.log"
}
export -f run; export tv here out
printf '%s\n' 0.01 1 100 | xargs -P "$jobs" -I{} bash -c 'run a_g{} fig4a.toml {}'
for v in b c; do
  printf '%s\n' 0.01 1 100 | xargs -P "$jobs" -I{} bash -c \
    "run ${v}_g{} fig4$v.toml {} --set tissue.path=$out/a_g{}/checkpoint_0023.tvc"
done
for g in 0.01 1 100; do
  "$tv" render "$out/a_g$g/checkpoint_0023.tvc" --color activator --size 600x600 -o "$here/a_g${g}.png" -q
  for v in b c; do
    "$tv" render "$out/${v}_g$g/checkpoint_0010.tvc" --color activator --size 600x600 -o "$here/${v}_g${g}.png" -q
  done
  "$tv" analyze "$out/a_g$g" "$out/b_g$g" "$out/c_g$g" > "$out/analyze_g$g.csv"
done
/usr/bin/python3 "$here/plot.py" "$out" "$here"
cat "$out/times.log"

#!/usr/bin/env bash
# Regenerates Fig 8: (phase 1) steady patterns on the 2000-cell vesicle for chi x gamma, (phase 2)
# activator-dependent growth for 6 cycles from them; (8a) is measured on the phase-1 patterns
# (the steady patterns without growth; gamma only rescales time there, see sweep_pattern.toml).
# Renders the diagram and measures every run (turingvertex analyze).
# usage: figures/fig8/make.sh   (JOBS=N runs at once, default all cores; see docs/sweeps.md for
# SLURM / Snakemake with the same sweep files)
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd); root=$(cd "$here/../.." && pwd)
tv="$root/build/turingvertex"; runs="$root/runs/fig8"; j=${JOBS:-$(nproc)}
"$root/scripts/sweep.py" "$here/sweep_pattern.toml" --jobs "$j"
"$root/scripts/sweep.py" "$here/sweep_grow.toml" --jobs "$j"
for d in "$runs"/grow/chi*/ "$runs"/pattern/chi*/; do
  d=${d%/}; job=$(basename "$d")
  "$tv" analyze "$d" > "$d.analyze.csv"
  last=$(ls "$d" | grep '^checkpoint_' | tail -1)
  # the diagram compares the grid at 3 cycles (checkpoint 15; SNAP_T in plot.py)
  snap=$d/checkpoint_0015.tvc; [ -f "$snap" ] || snap=$d/$last
  case "$d" in */grow/*) "$tv" render "$snap" --color activator --size 400x400 -o "$here/grid_$job.png" -q ;;
                 *) "$tv" render "$d/$last" --color activator --size 400x400 -o "$here/pattern_$job.png" -q ;; esac
done
/usr/bin/python3 "$here/plot.py" "$runs" "$here"

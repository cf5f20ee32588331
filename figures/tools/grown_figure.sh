#!/usr/bin/env bash
# Shared driver of Figs 5-7: runs (or reuses) the Fig 8 grid jobs named on the command line
# (phase 1 steady pattern, phase 2 activator-dependent growth, figures/fig8/*.toml), renders the
# grown tissues, measures them over time (turingvertex analyze) and plots the measures.
# usage: grown_figure.sh FIG_DIR COLOR JOB... (e.g. figures/fig5 activator chi0.01_gamma100)
set -euo pipefail
fig=$(cd "$1" && pwd); color=$2; shift 2
root=$(cd "$(dirname "$0")/../.." && pwd); tv="$root/build/turingvertex"; runs="$root/runs/fig8"
# phase 1 is one gamma = 1 run per chi (figures/fig8/sweep_pattern.toml)
patterns=$(for job in "$@"; do echo "${job%_gamma*}_gamma1"; done | sort -u)
# shellcheck disable=SC2086
"$root/scripts/sweep.py" "$root/figures/fig8/sweep_pattern.toml" --only $patterns --jobs "${JOBS:-2}"
"$root/scripts/sweep.py" "$root/figures/fig8/sweep_grow.toml" --only "$@" --jobs "${JOBS:-2}"
pairs=()
for job in "$@"; do
  d="$runs/grow/$job"
  "$tv" analyze "$d" > "$fig/$job.csv"
  "$tv" analyze --json "$d/$(ls "$d" | grep '^checkpoint_' | tail -1)" > "$fig/${job}_final.json"
  for n in 0015 0030; do  # 3 and 6 cycles
    [ -f "$d/checkpoint_$n.tvc" ] && "$tv" render "$d/checkpoint_$n.tvc" --color "$color" --size 500x500 -o "$fig/${job}_$n.png" -q
  done
  pairs+=("$job=$fig/$job.csv")
done
/usr/bin/python3 "$root/figures/tools/morph_plot.py" "$fig/morphology.png" "$(basename "$fig"): $*" "${pairs[@]}"

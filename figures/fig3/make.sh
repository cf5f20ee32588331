#!/usr/bin/env bash
# Regenerates Fig 3: runs both scenes, renders external and internal views, measures spots.
# usage: figures/fig3/make.sh   (from anywhere; needs build/turingvertex: run scripts/setup.sh first)
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd); root=$(cd "$here/../.." && pwd)
tv="$root/build/turingvertex"; out="${OUT:-$root/runs/fig3}"
for s in sheet aggregate; do
  /usr/bin/time -f "$s: %e s wall, %M KiB peak" "$tv" run "$here/$s.toml" --out "$out/$s" --overwrite --quiet
  last=$(ls "$out/$s"/tissue_*.vtu | tail -1)
  "$tv" render "$last" --color activator --view external --size 800x600 -o "$here/${s}_external.png" -q
  "$tv" render "$last" --color activator --view internal --size 800x600 -o "$here/${s}_internal.png" -q
  /usr/bin/python3 "$root/figures/tools/spots.py" "$out/$s" > "$here/${s}_spots.json"
  cat "$here/${s}_spots.json"
done

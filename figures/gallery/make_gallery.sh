#!/bin/sh
# Renders the builders' tissues and two Fig 3 runs into figures/gallery/*.png (800x600), external and internal.
# The activator field here is SYNTHETIC (obj_to_vtu.py: Gaussian spots), only to show the colour
# map; run outputs (VTU/checkpoints) are rendered the same way with `turingvertex render`.
#   sh figures/gallery/make_gallery.sh [path/to/turingvertex]
set -e
TV=${1:-build/turingvertex}
HERE=$(dirname "$0")
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
"$TV" generate sheet --cells 200 --seed 1 -o "$TMP/sheet.obj"
"$TV" generate vesicle --cells 200 --seed 1 -o "$TMP/vesicle.obj"
# seed 3: the aggregates of seeds 1 and 2 do not survive the OBJ round trip (a degenerate face
# after welding in 32-bit floats; reported to the builders' owner).
"$TV" generate aggregate --cells 200 --seed 3 -o "$TMP/aggregate.obj"
python3 "$HERE/obj_to_vtu.py" "$TMP/sheet.obj" "$TMP/sheet.vtu" --spots 9 --width 1.0
python3 "$HERE/obj_to_vtu.py" "$TMP/vesicle.obj" "$TMP/vesicle.vtu" --spots 8 --width 1.0
python3 "$HERE/obj_to_vtu.py" "$TMP/aggregate.obj" "$TMP/aggregate.vtu" --spots 6 --width 0.9
for k in sheet vesicle aggregate; do
  for v in external internal; do
    "$TV" render "$TMP/$k.vtu" --color activator --view $v --size 800x600 --label "activator (synthetic)" \
      -o "$HERE/${k}_$v.png"
  done
done
"$TV" render "$TMP/aggregate.obj" --color id --view internal --size 800x600 -o "$HERE/aggregate_internal_id.png"
"$TV" render "$TMP/sheet.obj" --color id --size 800x600 --camera-dir 0,0,1 --up 0,1,0 --ortho \
  -o "$HERE/sheet_top_ortho_id.png"
# Real run outputs: the Fig 3 scenes (no growth, ~3 s each), rendered from their last checkpoint.
ROOT="$HERE/../.."
"$TV" run "$ROOT/figures/fig3/sheet.toml" --out "$TMP/fig3a" --quiet
"$TV" run "$ROOT/figures/fig3/aggregate.toml" --out "$TMP/fig3b" --quiet
for v in external internal; do
  "$TV" render "$(ls "$TMP"/fig3a/checkpoint_*.tvc | tail -1)" --view $v --size 800x600 -q -o "$HERE/run_sheet_$v.png"
  "$TV" render "$(ls "$TMP"/fig3b/checkpoint_*.tvc | tail -1)" --view $v --size 800x600 -q -o "$HERE/run_aggregate_$v.png"
done
# Journal style: viridis, a UTF-8 label with a subscript (FreeType, DejaVu Sans), the run's time.
CP=$(ls "$TMP"/fig3b/checkpoint_*.tvc | tail -1)
"$TV" render "$CP" --cmap viridis --label 'ρ_A' --title 'aggregate, $χ$ = 0.05' --size 800x600 -q \
  -o "$HERE/run_aggregate_viridis.png"

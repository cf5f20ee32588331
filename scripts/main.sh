#!/usr/bin/env bash
# The main job: set up, build, and run the built-in default scene (Fig 3a's sheet pattern,
# ~200 cells, no growth). Leaves runs/default/ with series.csv, per-cell CSVs, VTU, checkpoints
# and frames/ (PNG figures).
set -euo pipefail
cd "$(dirname "$0")/.."
TARGETS=turingvertex scripts/setup.sh build
OUT=${1:-runs/default}
./build/turingvertex run default --out "$OUT" --overwrite
echo "figure: $OUT/frames/ (last frame is the final pattern); data: $OUT/series.csv, $OUT/cells_*.csv"

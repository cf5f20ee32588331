#!/usr/bin/env bash
# Regenerates Fig 5 (runs/fig8 grid jobs chi0.01_gamma100 = thin, chi0.1_gamma1 = thick), then the
# thick/thin diameter ratio. usage: figures/fig5/make.sh
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
"$here/../tools/grown_figure.sh" "$here" activator chi0.01_gamma100 chi0.1_gamma1
/usr/bin/python3 "$here/measure.py" "$here/../../build/turingvertex" "$here/../../runs/fig8/grow" "$here/diameters.json"

#!/usr/bin/env bash
# Regenerates Fig 5 (runs/fig8 grid jobs: chi0.01_gamma100 chi0.1_gamma1). usage: figures/fig5/make.sh
exec "$(dirname "$0")/../tools/grown_figure.sh" "$(dirname "$0")" activator chi0.01_gamma100 chi0.1_gamma1

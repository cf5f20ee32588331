#!/usr/bin/env bash
# Regenerates Fig 7 (runs/fig8 grid jobs: chi0.1_gamma100). usage: figures/fig7/make.sh
exec "$(dirname "$0")/../tools/grown_figure.sh" "$(dirname "$0")" activator chi0.1_gamma100

#!/usr/bin/env bash
# Regenerates Fig 6 (runs/fig8 grid jobs: chi0.01_gamma0.01). usage: figures/fig6/make.sh
exec "$(dirname "$0")/../tools/grown_figure.sh" "$(dirname "$0")" curvature chi0.01_gamma0.01

#!/bin/sh
# Fig 9 of Okuda et al. 2018: the 1D continuum Gierer-Meinhardt model (D_A/gamma = 0.01,
# D_I/gamma = 0.1, rho = 1 at both ends). Run from the repository root:  sh figures/fig9/make.sh
set -e
BIN=${BIN:-./build/turingvertex}
OUT=${OUT:-figures/fig9}
$BIN dispersion --dA 0.01 --dI 0.1 --kmax 10 --points 401 > $OUT/dispersion.csv
: > $OUT/results.txt
for seed in 1 2 3 4; do
  echo "random seed $seed: $($BIN continuum1d --seed $seed --t-end 300 -o $OUT/random_$seed.csv)" >> $OUT/results.txt
done
echo "sin 4x: $($BIN continuum1d --init sin --k0 4 --t-end 300 -o $OUT/sin4.csv)" >> $OUT/results.txt
echo "sin 4x, L 2pi -> 4pi over t = 2000: $($BIN continuum1d --init sin --k0 4 --grow-to 12.566370614359172 --grow-time 2000 --t-end 2200 -o $OUT/sin4_grown.csv)" >> $OUT/results.txt
cat $OUT/results.txt
/usr/bin/python3 $OUT/plot_fig9.py $OUT

#!/usr/bin/env bash
# Regenerates Fig 9 (Appendix B): dispersion relation, 1D runs from 20 random starts, from
# 1 + sin 4x, and from 1 + sin 4x with slow domain growth 2 pi -> 4 pi. Writes results.md.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd); root=$(cd "$here/../.." && pwd)
tv="$root/build/turingvertex"
"$tv" dispersion --dA 0.01 --dI 0.1 --kmax 12 --points 241 > "$here/dispersion.csv" 2> "$here/dispersion_band.txt"
: > "$here/random_k.csv"; echo "seed,k" > "$here/random_k.csv"
for s in $(seq 1 20); do echo "$s,$("$tv" continuum1d --quiet --seed "$s" -o "$here/profile_random_$s.csv")" >> "$here/random_k.csv"; done
k_sin=$("$tv" continuum1d --quiet --init sin --k0 4 -o "$here/profile_sin4.csv")
L4=$(python3 -c 'import math; print(4*math.pi)')
k_grow=$("$tv" continuum1d --quiet --init sin --k0 4 --grow-to "$L4" --grow-time 2000 --t-end 2300 -o "$here/profile_grow.csv")
printf "run,k\nsin4,%s\ngrow,%s\n" "$k_sin" "$k_grow" > "$here/sin_k.csv"
/usr/bin/python3 "$here/plot.py" "$here"
find "$here" -name "profile_random_*.csv" ! -name profile_random_1.csv -delete  # seed 1 is drawn (b)

#!/bin/bash
# A sweep's job list as a SLURM array: array task i runs job i (counting from 0) of
#   scripts/sweep.py SWEEP.toml --list
# Submit from anywhere inside or outside the repository; this script submits itself:
#   scripts/sweep_slurm.sh figures/fig8/sweep_grow.toml                 # the whole grid
#   scripts/sweep_slurm.sh figures/fig8/sweep_grow.toml --array=0-8%4   # at most 4 at once
#   scripts/sweep_slurm.sh figures/fig8/sweep_grow.toml --array=3,7 --mem=4G --time=24:00:00
# (any sbatch options after the sweep file are passed on). It prints the job id. SLURM's own
# output goes to OUT/slurm/%A_%a.out (OUT is the sweep's results folder, under runs/, never the
# checkout). Each task writes OUT/NAME/ and OUT/NAME.log as scripts/sweep.py does, ends the log
# with exit code, wall and CPU time and peak memory (from the run's summary.json), and rewrites
# OUT/sweep.csv (the same table sweep.py writes) from every job's summary.json. Afterwards:
#   scripts/sweep.py SWEEP.toml --status      (table + OUT/sweep.csv; no accounting needed)
# A job whose OUT/NAME/summary.json says "status": "ok" is skipped (exit 0); FORCE=1 reruns it
# (FORCE=1 scripts/sweep_slurm.sh SWEEP ...). PYTHON=... picks the interpreter (Python >= 3.11,
# default /usr/bin/python3 or python3); TV_BINARY=... another turingvertex binary (default
# build/turingvertex). Relative paths (SWEEP, TV_BINARY) are taken from the folder you submit in.
# The defaults below (1 CPU, 12 h, the partition's default memory) can be overridden as above.
# Tested for real by scripts/slurm_local_test.sh (a one-node slurmctld + slurmd with munge).
#SBATCH --job-name=tv-sweep
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --time=12:00:00
set -euo pipefail

py=${PYTHON:-}
if [ -z "$py" ]; then
  if [ -x /usr/bin/python3 ]; then py=/usr/bin/python3; else py=python3; fi
fi
abspath() { case "$1" in /*) printf '%s\n' "$1" ;; *) printf '%s\n' "$PWD/$1" ;; esac; }

if [ -z "${SLURM_ARRAY_TASK_ID:-}" ]; then
  # --- submit: one array task per job of the sweep -------------------------------------------
  [ $# -ge 1 ] || { echo "usage: scripts/sweep_slurm.sh SWEEP.toml [sbatch options...]" >&2; exit 2; }
  here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
  sweep=$(abspath "$1")
  shift
  [ -f "$sweep" ] || { echo "error: $sweep: no such sweep file" >&2; exit 2; }
  bin=${TV_BINARY:+$(abspath "$TV_BINARY")}
  list=$("$py" "$here/scripts/sweep.py" "$sweep" --list ${bin:+--binary "$bin"}) || exit 2
  n=$(printf '%s\n' "$list" | grep -c .)
  out=$("$py" -c 'import sys; sys.path.insert(0, sys.argv[1]); import sweep; print(sweep.load_sweep(sys.argv[2]).out)' \
        "$here/scripts" "$sweep")
  mkdir -p "$out/slurm"
  array="--array=0-$((n - 1))"
  for a in "$@"; do case "$a" in --array=*|-a) array="" ;; esac; done
  command -v sbatch >/dev/null || { echo "error: sbatch not found (is SLURM installed here?)" >&2; exit 2; }
  echo "submitting $n job(s) of $sweep; SLURM output in $out/slurm/" >&2
  exec sbatch --parsable ${array:+"$array"} --output="$out/slurm/%A_%a.out" \
    --export=ALL,TV_ROOT="$here",TV_SWEEP="$sweep",TV_BINARY="${bin}",FORCE="${FORCE:-0}",PYTHON="$py" \
    "$@" "$here/scripts/sweep_slurm.sh" "$sweep"
fi

# --- one array task ----------------------------------------------------------------------------
i=$SLURM_ARRAY_TASK_ID
# sbatch runs a copy of this script from a spool folder: the repository comes from TV_ROOT
# (set by the submit branch above) or the submit folder; the sweep and binary are absolute.
root=${TV_ROOT:-${SLURM_SUBMIT_DIR:-$PWD}}
if [ ! -f "$root/scripts/sweep.py" ]; then
  echo "error: $root/scripts/sweep.py not found: submit with scripts/sweep_slurm.sh SWEEP, or set TV_ROOT" >&2
  exit 2
fi
sweep=${TV_SWEEP:-${1:?usage: scripts/sweep_slurm.sh SWEEP.toml}}
case "$sweep" in /*) ;; *) sweep="${SLURM_SUBMIT_DIR:-$PWD}/$sweep" ;; esac
bin=${TV_BINARY:-}
if [ -n "$bin" ]; then case "$bin" in /*) ;; *) bin="${SLURM_SUBMIT_DIR:-$PWD}/$bin" ;; esac; fi
cd "$root"

list=$("$py" scripts/sweep.py "$sweep" --list ${bin:+--binary "$bin"})
n=$(printf '%s\n' "$list" | grep -c .)
if [ "$i" -ge "$n" ]; then
  echo "error: array task $i, but $sweep has $n jobs (0..$((n - 1)))" >&2
  exit 2
fi
line=$(printf '%s\n' "$list" | sed -n "$((i + 1))p")
name=${line%%$'\t'*}
cmd=${line#*$'\t'}
args=()
eval "args=($cmd)"  # sweep.py quotes the command for a POSIX shell (shlex.join)

out=""
for ((k = 0; k < ${#args[@]} - 1; k++)); do
  [ "${args[k]}" = "--out" ] && out=${args[k + 1]}
done
[ -n "$out" ] || { echo "error: no --out in the command of job $name" >&2; exit 2; }
log="$out.log"

if [ "${FORCE:-0}" != "1" ] && [ -f "$out/summary.json" ] &&
   grep -Eq '"status"[[:space:]]*:[[:space:]]*"ok"' "$out/summary.json"; then
  echo "job $i $name: done ($out/summary.json says ok), skipped; FORCE=1 reruns it"
  exit 0
fi
mkdir -p "$(dirname "$out")"
rm -f "$out/summary.json"  # a stale "ok" must not survive a rerun that dies
echo "job $i $name on $(hostname): $cmd"
echo "\$ $cmd" > "$log"
export OMP_NUM_THREADS=1
start=$(date +%s)
rc=0
"${args[@]}" >> "$log" 2>&1 || rc=$?
wall=$(($(date +%s) - start))
# CPU time and peak memory as the run measured them (summary.json), so no SLURM accounting
# (sacct) is needed; "-" when the run died before writing it
usage=$("$py" - "$out/summary.json" <<'EOF'
import json, sys
try:
    s = json.load(open(sys.argv[1]))
except (OSError, ValueError):
    print("status -, CPU - s, peak RSS - MB"); sys.exit()
f = lambda k, p: format(s[k], p) if isinstance(s.get(k), (int, float)) else "-"
print(f"status {s.get('status', '-')}, CPU {f('cpu_s', '.2f')} s, peak RSS {f('peak_rss_mb', '.1f')} MB")
EOF
)
echo "# exit $rc, wall $wall s, $usage" >> "$log"
echo "job $i $name: exit $rc after $wall s ($usage); log $log"
"$py" scripts/sweep.py "$sweep" --status ${bin:+--binary "$bin"} > /dev/null || true  # rewrites OUT/sweep.csv
exit "$rc"

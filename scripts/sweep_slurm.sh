#!/bin/bash
# A SLURM array job over a sweep's job list: array task i runs job i (counting from 0) of
#   scripts/sweep.py SWEEP.toml --list
# Submit from the repository root (the compute nodes must see the same file system):
#   n=$(scripts/sweep.py figures/fig8/sweep.toml --list | wc -l)      # 9 for a 3x3 grid
#   sbatch --array=0-$((n - 1)) scripts/sweep_slurm.sh figures/fig8/sweep.toml
#   sbatch --array=0-8 scripts/sweep_slurm.sh figures/fig8/sweep.toml   # the same, written out
#   sbatch --array=0-8%4 ...          # at most 4 at once;  --array=3,7 reruns two jobs
# Afterwards: scripts/sweep.py figures/fig8/sweep.toml --status   (table from each summary.json)
#             sacct -j JOBID --format=JobID,State,ExitCode,Elapsed,TotalCPU,MaxRSS
# A job whose OUT/NAME/summary.json says "status": "ok" is skipped (exit 0); FORCE=1 reruns it
# (sbatch --export=ALL,FORCE=1 ...). Output: OUT/NAME/ and OUT/NAME.log as with sweep.py; SLURM's
# own slurm-%A_%a.out holds only this script's lines. Needs Python >= 3.11 (tomllib) on the nodes:
# PYTHON=... picks the interpreter (default python3); TV_BINARY=... another turingvertex binary
# (default build/turingvertex); TV_ROOT=... the repository, if not submitted from its root.
# The defaults below (1 CPU, 4 GB, 12 h) can be overridden on the sbatch command line.
#SBATCH --job-name=tv-sweep
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --mem=4G
#SBATCH --time=12:00:00
#SBATCH --output=slurm-%A_%a.out
set -euo pipefail

sweep=${1:?usage: sbatch --array=0-N scripts/sweep_slurm.sh SWEEP.toml}
i=${SLURM_ARRAY_TASK_ID:?not a SLURM array task: submit with sbatch --array=0-N}
# sbatch runs a copy of this script from a spool folder, so find the repository from the submit dir
root=${TV_ROOT:-${SLURM_SUBMIT_DIR:-$PWD}}
if [ ! -f "$root/scripts/sweep.py" ]; then
  echo "error: $root/scripts/sweep.py not found: submit from the repository root or set TV_ROOT" >&2
  exit 2
fi
cd "$root"
py=${PYTHON:-python3}

list=$("$py" scripts/sweep.py "$sweep" --list ${TV_BINARY:+--binary "$TV_BINARY"})
n=$(printf '%s\n' "$list" | wc -l)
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
export OMP_NUM_THREADS=1 TV_THREADS=1
start=$(date +%s)
rc=0
"${args[@]}" >> "$log" 2>&1 || rc=$?
echo "# exit $rc, wall $(($(date +%s) - start)) s" >> "$log"
echo "job $i $name: exit $rc after $(($(date +%s) - start)) s; log $log"
exit "$rc"

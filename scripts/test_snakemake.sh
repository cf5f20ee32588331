#!/bin/bash
# Runs a 2-point sweep through scripts/Snakefile with `-j 2` and the real binary, and checks that
# Snakemake ran the same jobs as scripts/sweep.py --list (same commands), both ok, concurrently,
# and that a second invocation has nothing to do. Needs Debian's snakemake; exit 77 = skipped.
#   usage: scripts/test_snakemake.sh [BINARY]      (default build/turingvertex; ~15 s)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bin=$(cd "$root" && realpath "${1:-build/turingvertex}")
command -v snakemake >/dev/null || { echo "SKIP: snakemake not installed (apt-get install snakemake)" >&2; exit 77; }
[ -x "$bin" ] || { echo "error: $bin is not built" >&2; exit 2; }
tmp=$(mktemp -d /tmp/tv_snakemake.XXXXXX)
trap 'rm -rf "$tmp"' EXIT
cp "$root/tests/scenes/tiny_sheet.toml" "$tmp/tiny.toml"
cat > "$tmp/sweep.toml" <<EOF
base = "tiny.toml"
out = "$tmp/out"
[grid]
"run.seed" = [1, 2]
EOF
# Snakemake resolves relative config paths against --directory: give absolute ones
snakemake -s "$root/scripts/Snakefile" --directory "$tmp" -j 2 -p \
  --config sweep="$tmp/sweep.toml" binary="$bin" > "$tmp/snakemake.txt" 2>&1 ||
  { cat "$tmp/snakemake.txt"; echo "FAIL: snakemake exited non-zero"; exit 1; }

fail=0
check() { if eval "$1"; then echo "ok: $2"; else echo "FAIL: $2"; fail=1; fi; }
for n in seed1 seed2; do
  check "grep -Eq '\"status\"[[:space:]]*:[[:space:]]*\"ok\"' '$tmp/out/$n/summary.json'" "$n ok"
done
# the commands Snakemake ran are sweep.py's job list
/usr/bin/python3 "$root/scripts/sweep.py" "$tmp/sweep.toml" --list --binary "$bin" | cut -f2 | sort > "$tmp/list.txt"
grep -o "$bin run .*--set run.seed=[0-9]*" "$tmp/snakemake.txt" | sort -u > "$tmp/ran.txt" || true
check "cmp -s '$tmp/list.txt' '$tmp/ran.txt'" "Snakemake ran exactly sweep.py's commands"
# -j 2: both jobs were started before the first finished (Snakemake's own log order)
check "awk '/^rule run:/ {s++} /^Finished job/ {if (!f) f = s} END {exit !(f >= 2)}' '$tmp/snakemake.txt'" "two jobs at once"
snakemake -s "$root/scripts/Snakefile" --directory "$tmp" -j 2 -p \
  --config sweep="$tmp/sweep.toml" binary="$bin" > "$tmp/again.txt" 2>&1
check "grep -q 'Nothing to be done' '$tmp/again.txt'" "a second run has nothing to do"
if [ "$fail" != 0 ]; then
  cat "$tmp/snakemake.txt"
  exit 1
fi
echo "Snakemake sweep test passed"

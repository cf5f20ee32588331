#!/bin/bash
# Integration test of scripts/sweep_slurm.sh under a real SLURM: starts munge (if not running),
# a one-node slurmctld + slurmd from a private slurm.conf in a temporary folder (this machine is
# the only node, all its cores), submits a 2-point sweep of a 40-cell sheet with the real
# turingvertex binary (base scene tests/scenes/tiny_sheet.toml), waits for the array, and checks what a user gets:
#   - both jobs "ok" in OUT/sweep.csv (written by the tasks, no accounting), CPU/peak memory in logs;
#   - SLURM's own output under OUT/slurm/, nothing new in the checkout;
#   - a relative sweep path and binary given from another folder still resolve (TV_ROOT case);
#   - a second submission skips the done jobs.
# Then stops its daemons. Needs root (slurmd), Debian's slurm-wlm and munge; exit 77 = skipped.
#   usage: scripts/slurm_local_test.sh [BINARY]      (default build/turingvertex; ~15 s)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bin=$(cd "$root" && realpath "${1:-build/turingvertex}")
skip() { echo "SKIP: $*" >&2; exit 77; }
[ "$(id -u)" = 0 ] || skip "needs root to start slurmd"
for p in slurmctld slurmd sbatch squeue munged; do
  command -v "$p" >/dev/null || [ -x "/usr/sbin/$p" ] || skip "$p not installed (apt-get install slurm-wlm munge)"
done
[ -x "$bin" ] || { echo "error: $bin is not built" >&2; exit 2; }

tmp=$(mktemp -d /tmp/tv_slurm.XXXXXX)
export SLURM_CONF=$tmp/slurm.conf
started_munge=0
cleanup() {
  scancel --quiet -u root 2>/dev/null || true
  for d in slurmd slurmctld; do
    [ -f "$tmp/$d.pid" ] && kill "$(cat "$tmp/$d.pid")" 2>/dev/null || true
  done
  sleep 1
  [ "$started_munge" = 1 ] && [ -f "$tmp/munged.pid" ] && kill "$(cat "$tmp/munged.pid")" 2>/dev/null || true
  rm -rf "$tmp"
}
trap cleanup EXIT

# munge: the Debian package made /etc/munge/munge.key; start a daemon if none answers
if ! munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then
  mkdir -p /run/munge && chown munge:munge /run/munge
  [ -f /etc/munge/munge.key ] || { echo "error: /etc/munge/munge.key missing" >&2; exit 2; }
  su -s /bin/sh munge -c "/usr/sbin/munged --pid-file=$tmp/munged.pid" && started_munge=1
  chmod 755 "$tmp"
  sleep 1
  munge -n | unmunge >/dev/null || { echo "error: munged does not answer" >&2; exit 2; }
fi

# free ports for this private cluster
port=$(/usr/bin/python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])')
port2=$(/usr/bin/python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])')
host=$(hostname -s)
mem=$(awk '/MemTotal/ {print int($2 / 1024 / 2)}' /proc/meminfo)
mkdir -p "$tmp/state" "$tmp/spool"
cat > "$SLURM_CONF" <<EOF
ClusterName=tvlocal
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool
SlurmctldPidFile=$tmp/slurmctld.pid
SlurmdPidFile=$tmp/slurmd.pid
SlurmctldLogFile=$tmp/slurmctld.log
SlurmdLogFile=$tmp/slurmd.log
SlurmctldPort=$port
SlurmdPort=$port2
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MpiDefault=none
ReturnToService=2
NodeName=$host CPUs=$(nproc) RealMemory=$mem State=UNKNOWN
PartitionName=local Nodes=ALL Default=YES MaxTime=INFINITE State=UP
EOF
/usr/sbin/slurmctld -f "$SLURM_CONF"
/usr/sbin/slurmd -f "$SLURM_CONF"
for _ in $(seq 1 30); do
  sinfo -h -o %t 2>/dev/null | grep -q idle && break
  sleep 1
done
sinfo -h -o %t | grep -q idle || { echo "error: the local node did not come up"; cat "$tmp"/*.log; exit 1; }

# a 2-point sweep, submitted from another folder with relative paths
mkdir -p "$tmp/work"
cp "$root/tests/scenes/tiny_sheet.toml" "$tmp/work/tiny.toml"
cat > "$tmp/work/sweep.toml" <<EOF
base = "tiny.toml"
out = "$tmp/out"
[grid]
"run.seed" = [1, 2]
EOF
printf '#!/bin/sh\ntouch "%s/work/wrapper-used"\nexec "%s" "$@"\n' "$tmp" "$bin" > "$tmp/work/tv"
chmod +x "$tmp/work/tv"  # a wrapper, so the test sees that TV_BINARY=tv (relative) was the one run
before=$(cd "$root" && git status --porcelain --untracked-files=all | sort)
wait_array() {
  for _ in $(seq 1 120); do
    [ -z "$(squeue -h -j "$1" 2>/dev/null)" ] && return 0
    sleep 1
  done
  echo "error: array $1 still queued/running after 120 s"; squeue; return 1
}
jid=$(cd "$tmp/work" && TV_BINARY=tv "$root/scripts/sweep_slurm.sh" sweep.toml)
echo "submitted array $jid"
wait_array "$jid"

fail=0
check() { if eval "$1"; then echo "ok: $2"; else echo "FAIL: $2"; fail=1; fi; }
check "[ \$(grep -c ',ok,' '$tmp/out/sweep.csv' 2>/dev/null) = 2 ]" "sweep.csv lists both jobs ok"
check "grep -q '^# exit 0, wall .* CPU [0-9.]* s, peak RSS [0-9.]* MB' '$tmp/out/seed1.log'" "the log ends with exit, CPU and peak memory"
check "[ \$(ls '$tmp/out/slurm' | grep -c '^${jid}_[01].out\$') = 2 ]" "SLURM output in OUT/slurm/"
check "[ -f '$tmp/work/wrapper-used' ]" "the relative TV_BINARY resolved from the submit folder"
after=$(cd "$root" && git status --porcelain --untracked-files=all | sort)
check "[ \"\$before\" = \"\$after\" ]" "nothing new in the checkout"
jid2=$(cd "$tmp/work" && TV_BINARY=tv "$root/scripts/sweep_slurm.sh" sweep.toml)
wait_array "$jid2"
check "grep -q 'skipped' '$tmp/out/slurm/${jid2}_0.out'" "a resubmission skips done jobs"
if [ "$fail" != 0 ]; then
  echo "--- logs"; tail -n 5 "$tmp"/out/*.log "$tmp"/out/slurm/* "$tmp"/slurmd.log 2>/dev/null
  exit 1
fi
echo "SLURM sweep test passed"

#!/usr/bin/python3
"""Tests for scripts/sweep.py with a fake turingvertex (a shell script; no build needed).

run: /usr/bin/python3 scripts/test_sweep.py -v      (about 5 s; standard library only)
"""

import csv
import os
import shlex
import signal
import subprocess
import sys
import tempfile
import textwrap
import time
import unittest
from pathlib import Path

HERE = Path(__file__).resolve().parent
SWEEP = HERE / "sweep.py"
sys.path.insert(0, str(HERE))
import sweep  # noqa: E402

# The fake binary: `run BASE --out DIR ... --set k=v ...`. Writes DIR/summary.json and DIR/args.txt,
# appends "start/end NAME TIME" to $FAKE_TRACE, sleeps $FAKE_SLEEP s, fails (exit 1, status
# "failed") when given both a.x=2.0 and b.y=foo, and runs `sleep 60` when given a.x=9.
FAKE = r"""#!/bin/sh
out=""; prev=""; fx=0; fy=0; slow=0
for a in "$@"; do
  [ "$prev" = "--out" ] && out=$a
  case "$a" in a.x=2.0) fx=1;; b.y=foo) fy=1;; a.x=9) slow=1;; esac
  prev=$a
done
name=$(basename "$out")
mkdir -p "$out"
printf '%s\n' "$@" > "$out/args.txt"
echo "threads $OMP_NUM_THREADS" >> "$out/args.txt"
echo "fake stdout for $name"
echo "fake stderr for $name" >&2
[ -n "$FAKE_TRACE" ] && echo "start $name $(date +%s.%N)" >> "$FAKE_TRACE"
if [ $slow = 1 ]; then
  echo $$ > "$out/pid"
  sleep 60 &
  echo $! > "$out/sleep.pid"
  wait
fi
sleep "${FAKE_SLEEP:-0}"
[ -n "$FAKE_TRACE" ] && echo "end $name $(date +%s.%N)" >> "$FAKE_TRACE"
if [ $fx = 1 ] && [ $fy = 1 ]; then
  echo "error: fake failure for $name" >&2
  printf '{"status": "failed", "error": "fake failure"}\n' > "$out/summary.json"
  exit 1
fi
printf '{"status": "ok", "error": "", "wall_s": 0.5, "cpu_s": 0.25}\n' > "$out/summary.json"
exit 0
"""

NAMES = ["x0.5_y1", "x0.5_yfoo", "x2_y1", "x2_yfoo"]


def alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    # a zombie still answers kill(0); check its state
    try:
        return Path(f"/proc/{pid}/stat").read_text().split(")")[-1].split()[0] != "Z"
    except OSError:
        return False


class SweepTest(unittest.TestCase):
    def setUp(self):
        self.tmp = Path(tempfile.mkdtemp(prefix="tv_sweep_test_"))
        self.fake = self.tmp / "fake_tv"
        self.fake.write_text(FAKE)
        self.fake.chmod(0o755)
        (self.tmp / "base.toml").write_text("[run]\nt_end = 1.0\n")
        self.out = self.tmp / "out"
        self.sweep = self.write_sweep("sweep.toml", f"""
            base = "base.toml"
            out = "{self.out}"
            [grid]
            "a.x" = [0.5, 2.0]
            "b.y" = [1, "foo"]
            [set]
            "output.every" = 10.0
            """)
        self.trace = self.tmp / "trace.txt"

    def tearDown(self):
        subprocess.run(["rm", "-rf", str(self.tmp)])

    def write_sweep(self, name, text):
        p = self.tmp / name
        p.write_text(textwrap.dedent(text))
        return p

    def run_sweep(self, *args, sleep="0"):
        env = dict(os.environ, FAKE_TRACE=str(self.trace), FAKE_SLEEP=sleep)
        return subprocess.run([sys.executable, str(SWEEP), str(self.sweep), "--binary", str(self.fake), *args],
                              capture_output=True, text=True, env=env, timeout=60)

    def rows(self):
        with open(self.out / "sweep.csv", newline="") as f:
            return list(csv.DictReader(f))

    def starts(self):
        if not self.trace.exists():
            return []
        return [ln.split()[1] for ln in self.trace.read_text().splitlines() if ln.startswith("start")]

    def test_job_list_names_and_sets(self):
        r = self.run_sweep("--list")
        self.assertEqual(r.returncode, 0, r.stderr)
        lines = r.stdout.splitlines()
        self.assertEqual([ln.split("\t")[0] for ln in lines], NAMES)
        for ln in lines:
            self.assertEqual(ln.count("\t"), 1)
        cmd = shlex.split(lines[1].split("\t")[1])  # x0.5_yfoo
        self.assertEqual(cmd[:3], [str(self.fake), "run", str(self.tmp / "base.toml")])
        self.assertEqual(cmd[cmd.index("--out") + 1], str(self.out / "x0.5_yfoo"))
        self.assertIn("--overwrite", cmd)
        self.assertIn("--quiet", cmd)
        sets = [cmd[i + 1] for i, a in enumerate(cmd) if a == "--set"]
        # one thread per job unless the sweep says otherwise (next test)
        self.assertEqual(sets, ["run.threads=1", "output.every=10.0", "a.x=0.5", "b.y=foo"])
        # stable: the same list again, and the module gives the same names
        self.assertEqual(self.run_sweep("--list").stdout, r.stdout)
        self.assertEqual([j.name for j in sweep.load_sweep(self.sweep).jobs], NAMES)

    def test_sweep_that_sets_threads_keeps_them(self):
        self.sweep = self.write_sweep("threads.toml", f"""
            base = "base.toml"
            out = "{self.out}"
            [grid]
            "a.x" = [0.5]
            [set]
            "run.threads" = 2
            """)
        r = self.run_sweep("--list")
        self.assertEqual(r.returncode, 0, r.stderr)
        cmd = shlex.split(r.stdout.splitlines()[0].split("\t")[1])
        sets = [cmd[i + 1] for i, a in enumerate(cmd) if a == "--set"]
        self.assertEqual(sets, ["run.threads=2", "a.x=0.5"])

    def test_dry_run_runs_nothing(self):
        r = self.run_sweep("--dry-run")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(len(r.stdout.splitlines()), 4)
        self.assertFalse(self.out.exists())
        self.assertEqual(self.starts(), [])

    def test_parallel_run_failure_and_resume(self):
        r = self.run_sweep("--jobs", "2", sleep="0.4")
        self.assertEqual(r.returncode, 1, r.stdout + r.stderr)
        self.assertIn("x2_yfoo", r.stderr)
        self.assertIn("fake failure", r.stderr)
        rows = self.rows()
        self.assertEqual([x["name"] for x in rows], NAMES)
        self.assertEqual({x["name"]: x["status"] for x in rows},
                         {"x0.5_y1": "ok", "x0.5_yfoo": "ok", "x2_y1": "ok", "x2_yfoo": "failed"})
        self.assertEqual({x["name"]: x["exit_code"] for x in rows}["x2_yfoo"], "1")
        for x in rows:
            self.assertGreater(float(x["wall_s"]), 0.3)
            self.assertGreaterEqual(float(x["cpu_s"]), 0.0)
            self.assertGreater(float(x["peak_rss_mb"]), 0.0)
        # two at a time, never more
        events = []
        for ln in self.trace.read_text().splitlines():
            kind, _, t = ln.split()
            events.append((float(t), 1 if kind == "start" else -1))
        level = peak = 0
        for _, d in sorted(events):
            level += d
            peak = max(peak, level)
        self.assertEqual(peak, 2)
        # logs hold the command and both streams; one thread per job (run.threads, OMP env)
        log = (self.out / "x0.5_y1.log").read_text()
        self.assertIn("fake stdout for x0.5_y1", log)
        self.assertIn("fake stderr for x0.5_y1", log)
        self.assertTrue(log.startswith("$ " + str(self.fake)))
        args = (self.out / "x0.5_y1" / "args.txt").read_text().splitlines()
        self.assertIn("threads 1", args)
        self.assertIn("run.threads=1", args)
        for name in ["x0.5_y1", "x0.5_yfoo", "x2_y1", "x2_yfoo"]:
            self.assertIn(name, r.stdout)  # the table

        # rerun: the three done jobs are skipped, only the failed one runs again
        self.trace.unlink()
        r = self.run_sweep("--jobs", "2")
        self.assertEqual(r.returncode, 1)
        self.assertEqual(self.starts(), ["x2_yfoo"])
        st = {x["name"]: x["status"] for x in self.rows()}
        self.assertEqual(st["x0.5_y1"], "skipped")
        self.assertEqual(st["x2_yfoo"], "failed")

        # --only one done job: nothing runs, exit 0, sweep.csv still lists all four
        self.trace.unlink()
        r = self.run_sweep("--only", "x0.5_y1")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(self.starts(), [])
        self.assertEqual(len(self.rows()), 4)

        # --force with a glob reruns done jobs
        r = self.run_sweep("--force", "--only", "x0.5_*")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(sorted(self.starts()), ["x0.5_y1", "x0.5_yfoo"])

        # --status reads summary.json only
        self.trace.unlink()
        r = self.run_sweep("--status")
        self.assertEqual(r.returncode, 1)
        self.assertEqual(self.starts(), [])
        self.assertIn("failed", r.stdout)
        # ... and rewrites OUT/sweep.csv from them (what a SLURM array's tasks rely on)
        (self.out / "sweep.csv").unlink()
        r = self.run_sweep("--status", "--only", "x2_y1")
        st = {x["name"]: (x["status"], x["cpu_s"]) for x in self.rows()}
        self.assertEqual(st, {"x0.5_y1": ("ok", "0.25"), "x0.5_yfoo": ("ok", "0.25"),
                              "x2_y1": ("ok", "0.25"), "x2_yfoo": ("failed", "")})

    def test_stale_summary_is_removed_before_a_rerun(self):
        self.assertEqual(self.run_sweep("--only", "x0.5_y1").returncode, 0)
        # now the fake dies without writing a summary: the old "ok" must not survive
        summary = self.out / "x0.5_y1" / "summary.json"
        self.assertTrue(summary.exists())
        self.fake.write_text("#!/bin/sh\nexit 3\n")
        r = self.run_sweep("--force", "--only", "x0.5_y1")
        self.assertEqual(r.returncode, 1)
        self.assertFalse(summary.exists())
        self.assertFalse(sweep.is_done(sweep.load_sweep(self.sweep).jobs[0]))

    def test_interrupt_kills_children_and_keeps_results(self):
        self.sweep = self.write_sweep("slow.toml", f"""
            base = "base.toml"
            out = "{self.out}"
            [grid]
            "a.x" = [1, 9]
            """)
        env = dict(os.environ, FAKE_TRACE=str(self.trace))
        p = subprocess.Popen([sys.executable, str(SWEEP), str(self.sweep), "--binary", str(self.fake), "-j", "2"],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
        pid_file, sleep_file = self.out / "x9" / "pid", self.out / "x9" / "sleep.pid"
        deadline = time.monotonic() + 20
        while not ((self.out / "x1" / "summary.json").exists() and sleep_file.exists()
                   and sleep_file.read_text().strip()):
            self.assertLess(time.monotonic(), deadline, "the fake jobs did not start")
            time.sleep(0.05)
        time.sleep(0.2)
        p.send_signal(signal.SIGINT)
        out, err = p.communicate(timeout=30)
        self.assertEqual(p.returncode, 130, out + err)
        self.assertIn("interrupted", err)
        shell_pid, sleep_pid = int(pid_file.read_text()), int(sleep_file.read_text())
        deadline = time.monotonic() + 5
        while (alive(shell_pid) or alive(sleep_pid)) and time.monotonic() < deadline:
            time.sleep(0.05)
        self.assertFalse(alive(shell_pid), "the job's process was left running")
        self.assertFalse(alive(sleep_pid), "the job's child process was left running")
        st = {x["name"]: x["status"] for x in self.rows()}
        self.assertEqual(st, {"x1": "ok", "x9": "interrupted"})
        self.assertTrue(sweep.is_done(sweep.load_sweep(self.sweep).jobs[0]))
        self.assertFalse((self.out / "x9" / "summary.json").exists())

    def test_bad_sweep_files(self):
        cases = {
            "typo key": 'base = "base.toml"\nout = "o"\ngrids = {}\n[grid]\n"a.x" = [1]\n',
            "missing base": 'base = "nope.toml"\nout = "o"\n[grid]\n"a.x" = [1]\n',
            "no grid": 'base = "base.toml"\nout = "o"\n',
            "scalar grid": 'base = "base.toml"\nout = "o"\n[grid]\n"a.x" = 1\n',
            "undotted key": 'base = "base.toml"\nout = "o"\n[grid]\nchi = [1]\n',
            "repeated value": 'base = "base.toml"\nout = "o"\n[grid]\n"a.x" = [1.0, 1]\n',
            "grid and set": 'base = "base.toml"\nout = "o"\n[grid]\n"a.x" = [1]\n[set]\n"a.x" = 2\n',
        }
        for what, text in cases.items():
            with self.subTest(what):
                self.sweep = self.tmp / "bad.toml"
                self.sweep.write_text(text)
                r = self.run_sweep("--list")
                self.assertEqual(r.returncode, 2, what + ": " + r.stdout)
                self.assertIn("error", r.stderr)

    def test_names_and_literals(self):
        self.assertEqual(sweep.name_part(100.0), "100")
        self.assertEqual(sweep.name_part(0.01), "0.01")
        self.assertEqual(sweep.name_part(1e-5), "1e-05")
        self.assertEqual(sweep.name_part("a b/c"), "a_b_c")
        self.assertEqual(sweep.toml_literal(100.0, "k"), "100.0")
        self.assertEqual(sweep.toml_literal(True, "k"), "true")
        self.assertEqual(sweep.toml_literal("imex", "k"), "imex")
        # colliding last components fall back to the whole key
        self.sweep = self.write_sweep("dt.toml", """
            base = "base.toml"
            out = "o"
            [grid]
            "turing.dt" = [0.01]
            "mechanics.dt" = [0.001]
            """)
        self.assertEqual([j.name for j in sweep.load_sweep(self.sweep).jobs], ["turing-dt0.01_mechanics-dt0.001"])


if __name__ == "__main__":
    unittest.main()

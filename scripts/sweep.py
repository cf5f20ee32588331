#!/usr/bin/python3
"""Parameter sweeps: run a scene over a grid of --set overrides, as independent runs.

usage: scripts/sweep.py SWEEP.toml [--jobs N] [--dry-run] [--list] [--status] [--only NAME...]
                        [--force] [--binary PATH]

A sweep file names a base scene and a grid (docs/sweeps.md):

    base = "fig8.toml"      # scene, relative to the sweep file
    out = "runs/fig8"       # results, relative to the repository root (absolute paths allowed)
    [grid]                  # the job list is the Cartesian product, last key fastest
    "turing.chi" = [0.001, 0.01, 0.1]
    "turing.gamma" = [0.01, 1.0, 100.0]
    [set]                   # optional: the same overrides for every job
    "output.every" = 10.0

Each job is named from its grid values (chi0.01_gamma100) and runs
    build/turingvertex run BASE --out OUT/NAME --overwrite --quiet --set run.threads=1 --set k=v ...
(run.threads=1 unless the sweep sets run.threads itself: the jobs, not the threads, fill the
cores) with OMP_NUM_THREADS=1, output to OUT/NAME.log. A job whose
OUT/NAME/summary.json says "status": "ok" is skipped unless --force, so rerunning the same
command resumes an interrupted sweep. At the end a table (name, status, exit, wall s, CPU s,
peak RSS MB) is printed and written to OUT/sweep.csv. Exit 0 when every job is ok or skipped,
1 when a job failed, 2 for a bad sweep file or command line, 128 + signal when interrupted
(130 for Ctrl-C: the running children are killed, finished runs are kept).

--list prints NAME<TAB>command, one line per job: the job list scripts/sweep_slurm.sh and
scripts/Snakefile consume. Standard library only (Python >= 3.11 for tomllib).
"""

import argparse
import csv
import fnmatch
import itertools
import json
import math
import os
import re
import shlex
import signal
import subprocess
import sys
import time
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
DEFAULT_BINARY = ROOT / "build" / "turingvertex"
THREAD_ENV = {"OMP_NUM_THREADS": "1"}
CSV_COLUMNS = ["name", "status", "exit_code", "wall_s", "cpu_s", "peak_rss_mb"]


class SweepError(Exception):
    """A bad sweep file or command line (exit 2)."""


# ---------------------------------------------------------------------------------------------
# the sweep file and its job list


def toml_literal(v, key):
    """The value as the binary's --set expects it: a TOML literal, or a bare word for a string."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)  # shortest round-trip form, e.g. 0.01, 100.0, 1e-05
    if isinstance(v, str):
        if "\n" in v:
            raise SweepError(f"{key}: a value with a newline cannot be passed with --set")
        return v  # the binary reads a bare word as a string; a string key never parses it as TOML
    raise SweepError(f"{key}: values must be numbers, booleans or strings (got {type(v).__name__} {v!r})")


def name_part(v):
    """A compact, file-name-safe spelling of a grid value: 100.0 -> 100, 0.01 -> 0.01, 'a b' -> a_b."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float) and math.isfinite(v) and v == int(v) and abs(v) < 1e15:
        return str(int(v))
    s = toml_literal(v, "")
    return re.sub(r"[^A-Za-z0-9.+-]", "_", s) or "_"


@dataclass
class Job:
    index: int
    name: str
    sets: list  # [(key, literal)]
    cmd: list
    outdir: Path

    @property
    def log(self):
        return self.outdir.parent / (self.name + ".log")

    @property
    def summary(self):
        return self.outdir / "summary.json"


@dataclass
class Sweep:
    path: Path
    base: Path
    out: Path
    grid: dict
    fixed: dict
    jobs: list = field(default_factory=list)


def load_sweep(path, binary=None):
    """Reads a sweep file and builds its job list (in grid order, last key varying fastest)."""
    path = Path(path).resolve()
    try:
        with open(path, "rb") as f:
            d = tomllib.load(f)
    except OSError as e:
        raise SweepError(f"{path}: cannot read ({e.strerror})")
    except tomllib.TOMLDecodeError as e:
        raise SweepError(f"{path}: {e}")
    unknown = sorted(set(d) - {"base", "out", "grid", "set"})
    if unknown:
        raise SweepError(f"{path}: unknown key(s) {', '.join(unknown)} (expected base, out, [grid], [set])")
    for k in ("base", "out"):
        if not isinstance(d.get(k), str) or not d[k]:
            raise SweepError(f"{path}: '{k}' must be a path string")
    base = (path.parent / d["base"]).resolve()
    if not base.is_file():
        raise SweepError(f"{path}: base scene {base} does not exist")
    out = (ROOT / d["out"]).resolve()
    grid = d.get("grid")
    if not isinstance(grid, dict) or not grid:
        raise SweepError(f"{path}: [grid] must give at least one \"section.key\" = [values]")
    fixed = d.get("set", {})
    if not isinstance(fixed, dict):
        raise SweepError(f"{path}: [set] must be a table of \"section.key\" = value")
    for table, name in ((grid, "grid"), (fixed, "set")):
        for k in table:
            if not re.fullmatch(r"[A-Za-z0-9_]+(\.[A-Za-z0-9_]+)+", k):
                raise SweepError(f"{path}: [{name}] key '{k}' must be \"section.key\" (quoted, e.g. \"turing.chi\")")
    for k, vals in grid.items():
        if not isinstance(vals, list) or not vals:
            raise SweepError(f"{path}: [grid] \"{k}\" must be a non-empty list of values")
    both = sorted(set(grid) & set(fixed))
    if both:
        raise SweepError(f"{path}: {', '.join(both)} in both [grid] and [set]")

    # labels in job names: the last key component, or the whole key where those collide
    short = [k.rsplit(".", 1)[1] for k in grid]
    labels = [s if short.count(s) == 1 else k.replace(".", "-") for s, k in zip(short, grid)]
    fixed_sets = [(k, toml_literal(v, k)) for k, v in fixed.items()]
    binary = str(Path(binary).resolve()) if binary else str(DEFAULT_BINARY)
    sw = Sweep(path, base, out, grid, fixed)
    seen = {}
    for i, combo in enumerate(itertools.product(*grid.values())):
        name = "_".join(lab + name_part(v) for lab, v in zip(labels, combo))
        if name in seen:
            raise SweepError(f"{path}: jobs {seen[name]} and {i} would both be named {name} (repeated grid value?)")
        seen[name] = i
        # "{name}" and "{root}" in a [set] string become the job's name and the repository root,
        # e.g. "tissue.path" = "{root}/runs/fig8/pattern/{name}/checkpoint_0010.tvc"
        # and "{LABEL}" (a grid key's label, e.g. "{chi}") that key's value as written in the name
        subst = {"{name}": name, "{root}": str(ROOT)}
        subst.update({"{" + lab + "}": name_part(v) for lab, v in zip(labels, combo)})

        def fill(text):
            for key, val in subst.items():
                text = text.replace(key, val)
            return text

        job_fixed = [(k, toml_literal(fill(v), k)) if isinstance(v, str) else (k, lit)
                     for (k, lit), v in zip(fixed_sets, fixed.values())]
        sets = job_fixed + [(k, toml_literal(v, k)) for k, v in zip(grid, combo)]
        outdir = out / name
        cmd = [binary, "run", str(base), "--out", str(outdir), "--overwrite", "--quiet"]
        if not any(k == "run.threads" for k, _ in sets):
            cmd += ["--set", "run.threads=1"]  # one thread per job: a run uses all cores by default
        for k, v in sets:
            cmd += ["--set", f"{k}={v}"]
        sw.jobs.append(Job(i, name, sets, cmd, outdir))
    return sw


def select(jobs, patterns):
    """Jobs whose names match any of the patterns (exact names or shell globs)."""
    if not patterns:
        return jobs
    names = [j.name for j in jobs]
    for p in patterns:
        if not fnmatch.filter(names, p):
            raise SweepError(f"--only {p}: no such job; jobs are: {' '.join(names)}")
    return [j for j in jobs if any(fnmatch.fnmatchcase(j.name, p) for p in patterns)]


def read_summary(job):
    try:
        with open(job.summary) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def is_done(job):
    s = read_summary(job)
    return isinstance(s, dict) and s.get("status") == "ok"


# ---------------------------------------------------------------------------------------------
# running


@dataclass
class Result:
    name: str
    status: str  # ok | failed | skipped | interrupted | not run
    exit_code: str = ""
    wall_s: str = ""
    cpu_s: str = ""
    peak_rss_mb: str = ""
    note: str = ""  # for the failure list: the error from summary.json, or how it died

    def row(self):
        return {c: getattr(self, c) for c in CSV_COLUMNS}


class Interrupted(Exception):
    pass


_signal_state = {"stop": None, "waiting": False}


def _on_signal(sig, frame):
    # Set a flag; raise only inside the blocking wait, so a child is never started and then lost.
    _signal_state["stop"] = sig
    if _signal_state["waiting"]:
        raise Interrupted()


def _kill_group(pid, sig):
    try:
        os.killpg(pid, sig)  # each child leads its own session/process group
    except (ProcessLookupError, PermissionError):
        pass


def _finish(job, rc, wall, ru):
    """Result of a reaped child; ok needs exit 0 and summary.json saying ok."""
    res = Result(job.name, "failed", wall_s=f"{wall:.2f}", cpu_s=f"{ru.ru_utime + ru.ru_stime:.2f}",
                 peak_rss_mb=f"{ru.ru_maxrss / 1024:.1f}")
    res.exit_code = str(rc)
    s = read_summary(job)
    if rc == 0 and isinstance(s, dict) and s.get("status") == "ok":
        res.status = "ok"
    elif rc < 0:
        res.note = f"killed by {signal.Signals(-rc).name}"
    elif isinstance(s, dict) and s.get("error"):
        res.note = str(s["error"])
    elif rc == 0:
        res.note = "exit 0 but no summary.json with status ok"
    else:
        res.note = f"exit {rc}" + (f": {last_error(job.log)}" if last_error(job.log) else "")
    return res


def last_error(log):
    """The last 'error: ...' line of a log, without the prefix (or '')."""
    try:
        with open(log, "rb") as f:
            f.seek(max(0, os.path.getsize(log) - 8192))
            lines = f.read().decode(errors="replace").splitlines()
    except OSError:
        return ""
    errs = [ln.strip() for ln in lines if ln.strip().lower().startswith("error")]
    return errs[-1].split(":", 1)[-1].strip() if errs else ""


def run_jobs(jobs, njobs, env, announce):
    """Runs the jobs, njobs at a time. Returns (results by name, signal number or None)."""
    results = {}
    pending = list(jobs)
    running = {}  # pid -> (job, Popen, t0, log file)
    total = len(jobs)
    done = 0
    old = {s: signal.signal(s, _on_signal) for s in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)}
    _signal_state.update(stop=None, waiting=False)
    try:
        while pending or running:
            while pending and len(running) < njobs and not _signal_state["stop"]:
                job = pending.pop(0)
                job.outdir.parent.mkdir(parents=True, exist_ok=True)
                try:
                    job.summary.unlink()  # a stale "ok" must not survive a rerun that dies
                except FileNotFoundError:
                    pass
                log = open(job.log, "w")
                log.write("$ " + shlex.join(job.cmd) + "\n")
                log.flush()
                t0 = time.monotonic()
                try:
                    p = subprocess.Popen(job.cmd, stdin=subprocess.DEVNULL, stdout=log, stderr=subprocess.STDOUT,
                                         env=env, cwd=ROOT, start_new_session=True)
                except OSError as e:
                    log.write(f"cannot start: {e}\n")
                    log.close()
                    results[job.name] = Result(job.name, "failed", exit_code="127", note=f"cannot start: {e}")
                    done += 1
                    announce(done, total, results[job.name])
                    continue
                running[p.pid] = (job, p, t0, log)
            if not running or _signal_state["stop"]:
                if _signal_state["stop"]:
                    break
                continue
            _signal_state["waiting"] = True
            try:
                if _signal_state["stop"]:
                    raise Interrupted()
                pid, status, ru = os.wait4(-1, 0)
            except Interrupted:
                break
            except ChildProcessError:
                break  # nothing left to reap (should not happen: running is non-empty)
            finally:
                _signal_state["waiting"] = False
            if pid not in running:
                continue
            job, p, t0, log = running.pop(pid)
            wall = time.monotonic() - t0
            rc = os.waitstatus_to_exitcode(status)
            p.returncode = rc  # reaped here; keep Popen from waiting again
            res = _finish(job, rc, wall, ru)
            log.write(f"# exit {rc}, wall {res.wall_s} s, CPU {res.cpu_s} s, peak RSS {res.peak_rss_mb} MB\n")
            log.close()
            results[job.name] = res
            done += 1
            announce(done, total, res)
    finally:
        stop = _signal_state["stop"]
        if running:  # interrupted: stop the children, then reap them
            for pid in running:
                _kill_group(pid, signal.SIGTERM)
            deadline = time.monotonic() + 10
            while running:
                for pid in list(running):
                    try:
                        got, status, ru = os.wait4(pid, os.WNOHANG)
                    except ChildProcessError:
                        got, status, ru = pid, None, None
                    if got == 0:
                        continue
                    job, p, t0, log = running.pop(pid)
                    if status is not None:
                        p.returncode = os.waitstatus_to_exitcode(status)
                    wall = time.monotonic() - t0
                    res = Result(job.name, "interrupted", note="stopped by the sweep being interrupted",
                                 exit_code="" if status is None else str(os.waitstatus_to_exitcode(status)),
                                 wall_s=f"{wall:.2f}")
                    if ru is not None:
                        res.cpu_s = f"{ru.ru_utime + ru.ru_stime:.2f}"
                        res.peak_rss_mb = f"{ru.ru_maxrss / 1024:.1f}"
                    log.write("# interrupted: killed by the sweep\n")
                    log.close()
                    results[job.name] = res
                if running:
                    if time.monotonic() > deadline:
                        for pid in running:
                            _kill_group(pid, signal.SIGKILL)
                            try:
                                os.kill(pid, signal.SIGKILL)
                            except ProcessLookupError:
                                pass
                    time.sleep(0.05)
        for s, h in old.items():
            signal.signal(s, h)
    for job in pending:
        results[job.name] = Result(job.name, "not run")
    return results, stop


# ---------------------------------------------------------------------------------------------
# tables


def read_csv(path):
    try:
        with open(path, newline="") as f:
            return {r["name"]: r for r in csv.DictReader(f) if r.get("name")}
    except (OSError, csv.Error, KeyError):
        return {}


def write_csv(path, rows):
    tmp = path.with_name(f"{path.name}.{os.getpid()}.tmp")
    with open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=CSV_COLUMNS, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow(r)
    os.replace(tmp, path)


def skipped_result(job, previous):
    """A job already done: its numbers from the previous sweep.csv, else from summary.json."""
    res = Result(job.name, "skipped", exit_code="0")
    old = previous.get(job.name)
    if old and old.get("status") in ("ok", "skipped"):
        for c in ("wall_s", "cpu_s", "peak_rss_mb"):
            setattr(res, c, old.get(c) or "")
    else:
        s = read_summary(job) or {}
        for c in ("wall_s", "cpu_s"):
            if isinstance(s.get(c), (int, float)):
                setattr(res, c, f"{s[c]:.2f}")
    return res


def print_table(rows, file=sys.stdout):
    heads = ["name", "status", "exit", "wall s", "CPU s", "peak RSS MB"]
    cells = [[r["name"], r["status"], r["exit_code"], r["wall_s"], r["cpu_s"], r["peak_rss_mb"]] for r in rows]
    widths = [max([len(h)] + [len(c[i]) for c in cells]) for i, h in enumerate(heads)]
    right = [False, False, True, True, True, True]

    def line(vals):
        return "  ".join(v.rjust(w) if r else v.ljust(w) for v, w, r in zip(vals, widths, right)).rstrip()

    print(line(heads), file=file)
    print("  ".join("-" * w for w in widths), file=file)
    for c in cells:
        print(line(c), file=file)


# ---------------------------------------------------------------------------------------------


def main(argv=None):
    ap = argparse.ArgumentParser(
        prog="scripts/sweep.py", description=__doc__.split("\n\n")[0],
        epilog="Details: docs/sweeps.md", formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("sweep", metavar="SWEEP.toml", help="sweep file (base scene, out folder, [grid], [set])")
    try:
        default_jobs = len(os.sched_getaffinity(0))
    except AttributeError:
        default_jobs = os.cpu_count() or 1
    ap.add_argument("--jobs", "-j", type=int, default=default_jobs,
                    help=f"runs at once (default: the usable cores, {default_jobs} here)")
    ap.add_argument("--dry-run", action="store_true", help="print the commands that would run, run nothing")
    ap.add_argument("--list", action="store_true", help="print NAME<TAB>command for every job (for cluster engines)")
    ap.add_argument("--status", action="store_true", help="table of the jobs' summary.json (e.g. after a SLURM array), run nothing")
    ap.add_argument("--only", nargs="+", metavar="NAME", help="only these jobs (names or shell globs, e.g. 'chi0.1_*')")
    ap.add_argument("--force", action="store_true", help="rerun jobs that are already done")
    ap.add_argument("--binary", metavar="PATH", help=f"turingvertex binary (default {DEFAULT_BINARY.relative_to(ROOT)})")
    a = ap.parse_args(argv)
    try:
        if a.jobs < 1:
            raise SweepError("--jobs must be >= 1")
        sw = load_sweep(a.sweep, a.binary)
        jobs = select(sw.jobs, a.only)
    except SweepError as e:
        print(f"sweep: error: {e}", file=sys.stderr)
        return 2

    if a.list:
        for j in jobs:
            print(f"{j.name}\t{shlex.join(j.cmd)}")
        return 0
    if a.status:
        def status_row(j):
            s = read_summary(j)
            r = Result(j.name, s.get("status", "?") if isinstance(s, dict) else "not run")
            if isinstance(s, dict):
                for c, f in (("wall_s", ".2f"), ("cpu_s", ".2f"), ("peak_rss_mb", ".1f")):
                    if isinstance(s.get(c), (int, float)):
                        setattr(r, c, format(s[c], f))
                r.note = str(s.get("error") or "")
            return r.row()
        rows = [status_row(j) for j in jobs]
        print_table(rows)
        if sw.out.is_dir():
            # the same OUT/sweep.csv that a local sweep writes, here from every job's summary.json
            # (a cluster array's tasks each rewrite it when they finish; os.replace keeps it whole)
            write_csv(sw.out / "sweep.csv", [status_row(j) for j in sw.jobs])
            print(f"\ntable: {sw.out / 'sweep.csv'}")
        return 0 if all(r["status"] == "ok" for r in rows) else 1

    todo = [j for j in jobs if a.force or not is_done(j)]
    skipped = [j for j in jobs if j not in todo]
    if a.dry_run:
        for j in skipped:
            print(f"# {j.name}: done ({j.summary} says ok), skipped; --force reruns it", file=sys.stderr)
        for j in todo:
            print(shlex.join(j.cmd))
        return 0
    binary = Path(jobs[0].cmd[0]) if jobs else DEFAULT_BINARY
    if todo and not (binary.is_file() and os.access(binary, os.X_OK)):
        print(f"sweep: error: {binary} is not an executable (build it: scripts/setup.sh build, or pass --binary)",
              file=sys.stderr)
        return 2

    njobs = min(a.jobs, max(1, len(todo)))
    sw.out.mkdir(parents=True, exist_ok=True)
    csv_path = sw.out / "sweep.csv"
    previous = read_csv(csv_path)
    print(f"sweep {sw.path.name}: {len(jobs)} job(s), {len(skipped)} already done, running {len(todo)} "
          f"with {njobs} at once -> {sw.out}", flush=True)

    def announce(done, total, res):
        extra = f"  ({res.note})" if res.status != "ok" and res.note else ""
        print(f"[{done}/{total}] {res.name}: {res.status}, {res.wall_s or '-'} s wall{extra}", flush=True)

    env = dict(os.environ, **THREAD_ENV)
    results, stop = run_jobs(todo, njobs, env, announce)
    for j in skipped:
        results[j.name] = skipped_result(j, previous)

    # sweep.csv keeps every grid job: this invocation's result, else the previous row
    rows = []
    for j in sw.jobs:
        if j.name in results and results[j.name].status != "not run":
            rows.append(results[j.name].row())
        elif j.name in previous:
            rows.append({c: previous[j.name].get(c, "") for c in CSV_COLUMNS})
        elif j.name in results:
            rows.append(results[j.name].row())
    write_csv(csv_path, rows)
    print()
    print_table([results[j.name].row() for j in jobs])
    print(f"\ntable: {csv_path}")

    failed = [results[j.name] for j in jobs if results[j.name].status == "failed"]
    for r in failed:
        print(f"failed: {r.name} ({r.note}); log: {sw.out / (r.name + '.log')}", file=sys.stderr)
    if stop:
        n_int = sum(r.status == "interrupted" for r in results.values())
        n_not = sum(r.status == "not run" for r in results.values())
        print(f"sweep: interrupted by {signal.Signals(stop).name}: {n_int} run(s) stopped, {n_not} not started; "
              "finished runs are kept, the same command resumes", file=sys.stderr)
        return 128 + stop
    if failed:
        print(f"sweep: {len(failed)} of {len(jobs)} job(s) failed: {' '.join(r.name for r in failed)}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/python3
"""The Fig 8 grid at the paper's stage (issue 13): per chi and seed the steady pattern
(pattern.toml, chemistry only; gamma only rescales time without growth, so one pattern serves every
gamma), then per gamma activator-dependent growth (grow.toml) from it until the tissue first has
--stop-cells cells (run.stop_cells: the run ends there, status ok, its last checkpoint that state),
or --t-max. `turingvertex analyze` at that snapshot gives the class (figures/README.md, "Class") and
the measures it came from; the run's outputs give the activator domains' speed over the tissue
(figures/tools/track_spots.py, Fig 7's mechanism) and the heads that split (figures/tools/tips.py,
Fig 6's). One row per growth run in figures/fig8/replicates.csv (rows of other grid points or seeds
are kept), one row per output in tips_over_time.csv (protrusions, tips, heads that split) and per
pair of outputs in spots_over_time.csv (spots matched, their speed) beside it, then the tables:
  figures/fig8/results.md  (between its "grid" markers): the diagram, per grid point the class of
                           each seed, their agreement and the paper's class; the measures;
  figures/fig8/grid_classes.png: the same diagram beside the paper's;
  figures/fig5/results.md  (between its "ratio" markers): the thick/thin diameter ratio with its
                           95 % interval over seeds (paper ~1.8);
  figures/fig6/results.md, figures/fig7/results.md (their "mechanism" markers): heads that split per
                           gamma at chi = 0.01; domain speed at chi = 0.1, gamma = 100 against 1.
Resumable: a run whose summary.json says "ok" is not run again; a run killed before it finished
(no summary.json, or "interrupted") goes on from its last checkpoint (figures/tools/runs.py;
bit-identical to an unbroken run; replicates.csv's resumed_at gives the restart time, and its cpu_s
is then the last process's, plus an interrupted run's CPU before the restart where its summary
recorded it); a failed run is run again (not with --measure-only: every folder
measured as it is, nothing run). Extended: an ok run that ended at an
earlier --t-max short of --stop-cells goes on from its last checkpoint to the new --t-max (extended_at
gives where; cpu_s is then the whole run's; version is the binary of the last part). Continued
(--continue-failed): a failed run goes on from its last checkpoint instead of starting again, for
a binary that has fixed what stopped it (continued_at gives where; cpu_s is then the whole run's,
the stretch from that checkpoint to the failure counted twice; version is the binary that
continued it). One thread per run (--threads), --jobs at once.

usage: /usr/bin/python3 figures/fig8/grid.py [--chi 0.001 0.01 0.1] [--gamma 0.01 1 100] [--seeds 3]
           [--cells0 2000] [--stop-cells 4000] [--t-max 1000] [--jobs 2] [--bin build/turingvertex]
           [--out runs/fig8_grid]
       /usr/bin/python3 figures/fig8/grid.py --tables   (no runs: every table from replicates.csv)
  --csv PATH and --md-root DIR write the CSV and the tables elsewhere (the smoke test,
  scripts/test_figures.py); --pattern-t-end shortens the pattern phase (default pattern.toml's).

Sensitivity variants (issue 13, "Sensitivity"): the same runs with scene keys changed,
       /usr/bin/python3 figures/fig8/grid.py --variant NAME --set KEY=VALUE [--set KEY=VALUE ...]
           --chi 0.01 --gamma 0.01 --seeds 3   (and the other options as above)
  e.g. --variant hill8 --set growth.hill=8, --variant phi9 --set turing.phi=9. Every --set goes to
  the growth runs (grow.toml); one whose section the pattern scene has (pattern.toml: run, tissue,
  turing, output; e.g. turing.phi) also goes to the pattern phase, which the variant then runs
  itself, in OUT/variants/NAME/pattern/...; with growth keys only (growth.hill, growth.rho_sw,
  mechanics.*, ...) the growth runs start from the baseline's pattern checkpoints (OUT/pattern/...,
  run first when missing). Growth runs: OUT/variants/NAME/grow/... (run.name gets _NAME). The keys
  grid.py sets itself (chi, gamma, seed, sizes, times, names) are refused, as is a NAME already
  used with other --set values (OUT/variants/NAME/variant.json, sensitivity.csv). Each --set is
  checked by the binary (`run SCENE --keys`) before any run. One row per variant run in
  figures/fig8/sensitivity.csv (--sensitivity-csv; default beside --csv): the replicates.csv columns
  plus `variant` and `overrides`; rows of other variants, grid points or seeds are kept. No
  tips/spots series, and replicates.csv and the other tables are not touched. The table
  (figures/fig8/results.md, between its "sensitivity" markers; every call and --tables rewrite it):
  per variant and grid point, per seed the variant's row beside the baseline's from replicates.csv
  (same chi, gamma, seed, start and stop size): class, the rule that decided it and the measures it
  came from, cells and t at the stop, CPU s; and "class changed in k of n seeds" (n: the seeds where
  both runs ended ok at the stop size).
  --list (or --dry-run): prints the runs the command would do (kind, run.name, scene, to run or
  done, folder, the variant's overrides) and runs nothing.
"""
import argparse
import concurrent.futures
import csv
import fcntl
import json
import os
import re
import statistics
import subprocess
import sys
import tomllib

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, os.path.join(ROOT, "figures", "tools"))
from stats import fmt, interval  # noqa: E402
from tables import write_between_markers  # noqa: E402
import runs  # noqa: E402
import tips  # noqa: E402
import track_spots  # noqa: E402
sys.path.insert(0, HERE)  # figures/fig8/claims.py, also when another script imports this one
import claims  # noqa: E402

CHIS = ["0.001", "0.01", "0.1"]
GAMMAS = ["0.01", "1", "100"]
CLASSES = ["protrusion", "thin_tube", "thick_tube", "undulation", "none"]
# The paper's Fig 8b, from its text (Okuda et al. 2018, on Fig 8b; docs/model.md §8): chi = 0.1:
# thick tubes at gamma = 0.01 and 1, undulation at 100; chi = 0.01: spherical protrusions at
# gamma = 0.01, thin tubes at 1 and 100. The text names no class for chi = 0.001.
PAPER = {("0.1", "0.01"): "thick_tube", ("0.1", "1"): "thick_tube", ("0.1", "100"): "undulation",
         ("0.01", "0.01"): "protrusion", ("0.01", "1"): "thin_tube", ("0.01", "100"): "thin_tube"}
COLUMNS = ["chi", "gamma", "seed", "status", "reached", "cells", "t_stop", "class", "class_reason", "spots",
           "mean_spot_size", "protrusions", "tubes", "branched", "max_length", "median_diameter",
           "mean_tube_diameter", "undulation", "negative_curvature_fraction", "base_radius",
           "spot_speed_tissue", "spot_speed_raw", "spots_matched", "tips_max", "head_splits", "separations",
           "cells0", "stop_cells", "cpu_s_pattern", "cpu_s", "wall_s", "peak_rss_mb", "chemistry_steps", "resumed_at",
           "extended_at", "continued_at", "integrator", "version", "analysis_version"]
# Per output of each growth run (Fig 6: tips per protrusion over time; Fig 7: spots matched between outputs),
# next to replicates.csv.
TIPS_COLUMNS = ["chi", "gamma", "seed", "t", "cells", "protrusions", "tips_mean", "tips_max", "branched", "head_splits",
                "separations", "sprouted"]
SPOT_COLUMNS = ["chi", "gamma", "seed", "t_from", "t_to", "spots_from", "spots_to", "matched", "speed_tissue_median",
                "speed_raw_median"]
# One row per variant run in sensitivity.csv: which variant, its --set values, then the replicates.csv row.
SENS_COLUMNS = ["variant", "overrides"] + COLUMNS
# Keys grid.py sets itself on either phase (runs.run adds run.threads): a variant may not override them.
OWN_KEYS = {"tissue.cells": "--cells0", "tissue.path": "the pattern phase", "turing.chi": "--chi",
            "turing.gamma": "--gamma", "run.seed": "--seeds", "run.name": "--variant", "run.t_end": "--t-max",
            "run.stop_cells": "--stop-cells", "output.every": "--pattern-t-end", "run.threads": "grid.py"}


MEASURE_ONLY = False  # --measure-only: no run starts; each folder's summary.json as it is


def run(binary, scene, folder, sets):
    """Runs one scene of this folder unless folder already holds an ok run; returns its summary.
    With --measure-only: the folder's summary as it is (ok, failed or interrupted), none: an error."""
    if MEASURE_ONLY:
        s = runs.summary_of(folder)
        if s is None:
            raise RuntimeError(f"{folder}: no summary.json (--measure-only runs nothing)")
        return s
    return runs.run(binary, os.path.join(HERE, scene), folder, sets)


def own_pattern(a):
    """Whether the runs have their own pattern phase: the baseline, or a variant that changes a pattern key."""
    return not a.variant or bool(a.pattern_overrides)


def pattern_dir(a, chi, seed):
    base = os.path.join(a.out, "variants", a.variant) if a.variant and a.pattern_overrides else a.out
    return os.path.join(base, "pattern", f"chi{chi}_cells{a.cells0}_seed{seed}")


def grow_dir(a, chi, gamma, seed):
    base = os.path.join(a.out, "variants", a.variant) if a.variant else a.out
    return os.path.join(base, "grow", f"chi{chi}_gamma{gamma}_cells{a.cells0}_stop{a.stop_cells}_seed{seed}")


def tag(a, own=True):
    """The suffix of a run's run.name: _NAME for a variant's own runs, none for the baseline's."""
    return f"_{a.variant}" if a.variant and own else ""


def pattern_name(a, chi, seed):
    return f"fig8_pattern_chi{chi}_seed{seed}{tag(a, bool(a.pattern_overrides))}"


def grow_name(a, chi, gamma, seed):
    return f"fig8_grow_chi{chi}_gamma{gamma}_seed{seed}{tag(a)}"


def pattern_sets(a, chi, seed):
    sets = [f"tissue.cells={a.cells0}", f"turing.chi={chi}", "turing.gamma=1", f"run.seed={seed}",
            f"run.name={pattern_name(a, chi, seed)}"]
    if a.pattern_t_end:
        sets += [f"run.t_end={a.pattern_t_end}", f"output.every={a.pattern_t_end}"]
    return sets + a.pattern_overrides


def grow_sets(a, chi, gamma, seed, checkpoint):
    return [f"tissue.path={checkpoint}", f"turing.chi={chi}", f"turing.gamma={gamma}", f"run.seed={seed}",
            f"run.stop_cells={a.stop_cells}", f"run.t_end={a.t_max}",
            f"run.name={grow_name(a, chi, gamma, seed)}"] + a.grow_overrides


def pattern(a, chi, seed):
    d = pattern_dir(a, chi, seed)
    os.makedirs(os.path.dirname(d), exist_ok=True)
    try:
        # one call at a time runs a pattern; a parallel call that needs it waits, then finds it done
        with open(d + ".lock", "w") as lock:
            fcntl.flock(lock, fcntl.LOCK_EX)
            return run(a.bin, "pattern.toml", d, pattern_sets(a, chi, seed))
    except RuntimeError as e:  # no summary.json (the binary refused to start): the other runs go on
        print(e, file=sys.stderr)
        return {"status": "failed", "cpu_s": 0.0}


def binary_version(binary):
    """`binary --version` without the program's name (as summary.json's "version"), "" on failure."""
    v = subprocess.run([binary, "--version"], capture_output=True, text=True)
    return v.stdout.strip().removeprefix("turingvertex ") if v.returncode == 0 else ""


def analyze(binary, checkpoint):
    out = subprocess.run([binary, "analyze", "--json", checkpoint], check=True, capture_output=True, text=True)
    return json.loads(out.stdout)[0]


def grow(a, chi, gamma, seed, ps):
    """One growth run from its pattern, measured at its last checkpoint (the stop size). None with
    --measure-only when the run's folder holds no summary.json (no row: the CSV keeps its old one)."""
    if MEASURE_ONLY and runs.summary_of(grow_dir(a, chi, gamma, seed)) is None:
        print(f"chi {chi} gamma {gamma} seed {seed}: no run in {grow_dir(a, chi, gamma, seed)}; row kept",
              file=sys.stderr)
        return None
    row = {"chi": chi, "gamma": gamma, "seed": seed, "cells0": a.cells0, "stop_cells": a.stop_cells,
           "cpu_s_pattern": round(ps["cpu_s"], 1)}
    if a.variant:
        row.update({"variant": a.variant, "overrides": " ".join(a.overrides)})
    if ps["status"] != "ok":
        row["status"] = "pattern " + ps["status"]
        return row
    pdir = pattern_dir(a, chi, seed)
    d = grow_dir(a, chi, gamma, seed)
    try:
        return grow_and_measure(a, chi, gamma, seed, ps, pdir, d, row)
    except (RuntimeError, subprocess.CalledProcessError) as e:  # recorded; the other runs go on
        print(f"{a.variant + ': ' if a.variant else ''}chi {chi} gamma {gamma} seed {seed}: {e}", file=sys.stderr)
        row["status"] = row.get("status") or "failed"
        return row


def grow_and_measure(a, chi, gamma, seed, ps, pdir, d, row):
    s = run(a.bin, "grow.toml", d, grow_sets(a, chi, gamma, seed, os.path.join(pdir, ps["last_checkpoint"])))
    # an extended run (runs.py) records the CPU of its parts before the last one
    cpu = s["cpu_s"] + sum(r.get("cpu_s_before") or 0 for r in s.get("resumed", []))
    row.update({"status": s["status"], "cpu_s": round(cpu, 1), "wall_s": round(s["wall_s"], 1),
                "peak_rss_mb": round(s["peak_rss_mb"], 1), "chemistry_steps": s["chemistry_steps"],
                "reached": int(s.get("stop") is not None), "t_stop": round(s["t"], 6),
                # a killed run continued from its checkpoint (runs.py): cpu_s, wall_s and chemistry_steps
                # are then the last process's only (cpu_s: plus an interrupted run's CPU before, when known)
                "resumed_at": " ".join(f"{r['t']:g}" for r in s.get("resumed", [])
                                       if "extended_from" not in r and "after_failure" not in r),
                # an ok run extended from an earlier --t-max (runs.py): cpu_s is the whole run's
                "extended_at": " ".join(f"{r['t']:g}" for r in s.get("resumed", []) if "extended_from" in r),
                # a failed run continued from its last checkpoint (--continue-failed): cpu_s is the whole
                # run's, version the binary that continued it
                "continued_at": " ".join(f"{r['t']:g}" for r in s.get("resumed", []) if "after_failure" in r)})
    # the binary of the run's last process: summary.json's version (binaries since this key came), else --bin
    row.update(chemistry_of(d), version=s.get("version") or a.version, analysis_version=a.analysis_version)
    if not s.get("last_checkpoint"):
        return row
    m = analyze(a.abin, os.path.join(d, s["last_checkpoint"]))
    ps_ = m["protrusions"]
    row.update({"cells": m["cells"], "class": m["class"], "class_reason": m["class_reason"], "spots": m["spots"],
                "mean_spot_size": round(statistics.fmean(m["spot_sizes"]), 2) if m["spot_sizes"] else 0,
                "protrusions": len(ps_), "tubes": sum(p["aspect"] >= 1 for p in ps_), "branched": m["branched"],
                "max_length": round(m["max_length"], 3),
                "median_diameter": round(statistics.median(p["diameter"] for p in ps_), 3) if ps_ else "",
                "mean_tube_diameter": round(m["mean_tube_diameter"], 3), "undulation": round(m["undulation"], 4),
                "negative_curvature_fraction": round(m["negative_curvature_fraction"], 4),
                "base_radius": round(m["base_radius"], 3)})
    tr = track_spots.track(d)
    row.update({"spot_speed_tissue": _r(tr["speed_tissue_median"]), "spot_speed_raw": _r(tr["speed_raw_median"]),
                "spots_matched": round(tr["matched_fraction"], 3) if tr["pairs"] else ""})
    tp = tips.track(tips.analyze_run(a.abin, d))
    row.update({"tips_max": tp["tips_max"], "head_splits": tp["head_splits"], "separations": tp["separations"]})
    key = {"chi": chi, "gamma": gamma, "seed": seed}
    row["_tips"] = [{**key, "t": round(x["t"], 6), "cells": x["cells"], "protrusions": x["protrusions"],
                     "tips_mean": round(x["tips_mean"], 3), "tips_max": x["tips_max"], "branched": x["branched"]}
                    for x in tp["states"]]
    for k, st in enumerate(tp["steps"]):  # step k leads to state k + 1
        row["_tips"][k + 1].update({c: st[c] for c in ("head_splits", "separations", "sprouted")})
    times = track_spots.read_times(d)
    row["_spots"] = [{**key, "t_from": round(times[x["from"]], 6), "t_to": round(times[x["to"]], 6),
                      "spots_from": x["spots_from"], "spots_to": x["spots_to"], "matched": x["matched"],
                      "speed_tissue_median": _r(x["speed_tissue_median"]), "speed_raw_median": _r(x["speed_raw_median"])}
                     for x in tr["steps"]]
    print(f"{a.variant + ': ' if a.variant else ''}chi {chi} gamma {gamma} seed {seed}: {s['status']}, "
          f"{row['cells']} cells at t = {s['t']:.4g}, "
          f"{row['class']}, {row['cpu_s']} s CPU", file=sys.stderr)
    return row


def chemistry_of(folder):
    """The chemistry integrator and its step tolerance that a run folder's scene.toml records."""
    try:
        with open(os.path.join(folder, "scene.toml"), "rb") as f:
            t = tomllib.load(f).get("turing", {})
    except (OSError, tomllib.TOMLDecodeError):
        return {"integrator": ""}
    tol = t.get("step_tolerance")
    return {"integrator": f"{t.get('integrator', '?')} {tol:g}" if tol is not None else t.get("integrator", "")}


def write_series(path, rows, columns):
    rows.sort(key=lambda r: (float(r["chi"]), float(r["gamma"]), int(r["seed"]), float(r.get("t", r.get("t_to", 0)))))
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=columns, extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)


def _r(x, n=4):
    return "" if x is None else round(x, n)


def read_rows(path):
    if not os.path.exists(path):
        return []
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def write_rows(path, rows):
    rows.sort(key=lambda r: (float(r["chi"]), float(r["gamma"]), int(r["seed"])))
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS, extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)


def natural(name):
    """Sort key of a variant name: hill8 before hill12."""
    return [int(x) if x.isdigit() else x for x in re.split(r"(\d+)", name)]


def write_sensitivity_rows(path, rows):
    rows.sort(key=lambda r: (natural(r["variant"]), float(r["chi"]), float(r["gamma"]), int(r["seed"])))
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=SENS_COLUMNS, extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)


def parse_args():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--chi", nargs="+", default=CHIS)
    ap.add_argument("--gamma", nargs="+", default=GAMMAS)
    ap.add_argument("--seeds", type=int, default=3, help="seeds 1..SEEDS")
    ap.add_argument("--seed-list", type=int, nargs="+", metavar="SEED",
                    help="these seeds instead of 1..SEEDS (e.g. the ones a grid point still lacks)")
    ap.add_argument("--cells0", type=int, default=2000, help="cells of the vesicle the pattern forms on")
    ap.add_argument("--stop-cells", type=int, default=4000, help="run.stop_cells of the growth runs")
    ap.add_argument("--t-max", type=float, default=1000.0, help="run.t_end of the growth runs (a bound)")
    ap.add_argument("--pattern-t-end", type=float, default=None)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--threads", type=int, default=1,
                    help="run.threads of each run (default 1; the results do not depend on it)")
    ap.add_argument("--bin", default=os.path.join(ROOT, "build", "turingvertex"))
    ap.add_argument("--out", default=os.path.join(ROOT, "runs", "fig8_grid"))
    ap.add_argument("--csv", default=os.path.join(HERE, "replicates.csv"))
    ap.add_argument("--md-root", default=None,
                    help="where figures/fig5..8/results.md are (the tables; default the repository; "
                         "required with a --csv other than figures/fig8/replicates.csv)")
    ap.add_argument("--tables", action="store_true", help="no runs: tables from the CSV")
    ap.add_argument("--measure-only", action="store_true",
                    help="no runs: the rows of the given grid points measured from their folders as they are "
                         "(a failed run is not run again; a folder without summary.json is an error)")
    ap.add_argument("--analyze-bin",
                    help="the binary that measures the snapshots (`analyze`; default --bin): a newer one for "
                         "runs that --bin made; the rows' analysis_version records it")
    ap.add_argument("--continue-failed", action="store_true",
                    help="a failed run with a checkpoint goes on from it (with this --bin) instead of "
                         "starting again; continued_at records where")
    ap.add_argument("--variant", help="a sensitivity variant: its name (the runs go to OUT/variants/NAME)")
    ap.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                    help="a scene key the variant changes (repeatable; needs --variant)")
    ap.add_argument("--sensitivity-csv", help="the variants' rows (default: sensitivity.csv beside --csv)")
    ap.add_argument("--list", "--dry-run", dest="list", action="store_true",
                    help="print the runs the command would do; run nothing")
    a = ap.parse_args()
    if a.md_root is None:
        if os.path.abspath(a.csv) != os.path.abspath(os.path.join(HERE, "replicates.csv")) and not a.list:
            # the tables of the repository would be written from this CSV's rows alone
            fail(f"--csv {a.csv}: the tables (figures/fig5..8/results.md) would be written from its rows "
                 "alone; give --md-root DIR (a copy of the repository's figures/ there), then "
                 "`grid.py --tables` writes the repository's tables from replicates.csv", 2)
        a.md_root = ROOT
    if a.sensitivity_csv is None:
        a.sensitivity_csv = os.path.join(os.path.dirname(os.path.abspath(a.csv)), "sensitivity.csv")
    if a.seed_list and any(x < 1 for x in a.seed_list):
        fail(f"--seed-list {' '.join(map(str, a.seed_list))}: seeds are 1, 2, ...")
    a.seed_range = sorted(set(a.seed_list)) if a.seed_list else list(range(1, a.seeds + 1))
    split_overrides(a)
    return a


def fail(msg, code=1):
    print(f"error: {msg}", file=sys.stderr)
    sys.exit(code)


def split_overrides(a):
    """Checks --variant / --set and sorts the overrides: all go to the growth runs, those whose section
    pattern.toml has to the pattern phase too."""
    a.pattern_overrides, a.grow_overrides = [], list(a.overrides)
    if a.variant is None:
        if a.overrides:
            fail("--set needs --variant NAME (the baseline runs the scenes as they are)")
        return
    if a.tables:
        fail("--tables takes no --variant: it rewrites every table, the sensitivity table too")
    if not re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9._-]*", a.variant) or a.variant == "baseline":
        fail(f"--variant {a.variant!r}: a name of letters, digits, '.', '_', '-' (not 'baseline')")
    if not a.overrides:
        fail(f"--variant {a.variant}: give the keys it changes, --set KEY=VALUE")
    with open(os.path.join(HERE, "pattern.toml"), "rb") as f:
        pattern_sections = set(tomllib.load(f))
    keys = set()
    for kv in a.overrides:
        key, eq, _ = kv.partition("=")
        key = key.strip()
        if not eq or not re.fullmatch(r"[A-Za-z_]\w*\.[A-Za-z_]\w*", key):
            fail(f"--set {kv!r}: not section.key=value")
        if key in OWN_KEYS:
            fail(f"--set {kv}: grid.py sets {key} itself (use {OWN_KEYS[key]})")
        if key in keys:
            fail(f"--set {kv}: {key} given twice")
        keys.add(key)
        if key.split(".")[0] in pattern_sections:
            a.pattern_overrides.append(kv)


def check_overrides(a):
    """The binary checks each --set on the scenes it goes to (`run SCENE --keys`: unknown key, bad value)."""
    for scene, sets in (("grow.toml", a.grow_overrides), ("pattern.toml", a.pattern_overrides)):
        if not sets:
            continue
        cmd = [a.bin, "run", os.path.join(HERE, scene), "--keys"] + [x for kv in sets for x in ("--set", kv)]
        r = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        if r.returncode != 0:
            fail(f"variant {a.variant}, figures/fig8/{scene}: {r.stderr.strip().removeprefix('error: ')}")


def check_variant_record(a):
    """A variant name stands for one set of overrides: refuses a name run before with others, then
    records them (OUT/variants/NAME/variant.json)."""
    mine = " ".join(a.overrides)
    for r in read_rows(a.sensitivity_csv):
        if r["variant"] == a.variant and r["overrides"] != mine:
            fail(f"{a.sensitivity_csv}: variant {a.variant} holds rows with --set {r['overrides']}, not {mine} "
                 "(choose another name, or remove those rows)")
    path = os.path.join(a.out, "variants", a.variant, "variant.json")
    if os.path.exists(path):
        with open(path) as f:
            old = json.load(f)["overrides"]
        if old != a.overrides:
            fail(f"{path}: variant {a.variant} was run with --set {' '.join(old)}, not {mine} "
                 "(choose another name, or remove that folder)")
        return
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w") as f:
        json.dump({"variant": a.variant, "overrides": a.overrides}, f, indent=1)
        f.write("\n")


def is_done(folder):
    """(done, last checkpoint) of a run folder, as runs.run judges it (summary.json status ok)."""
    s = runs.summary_of(folder)
    if s is None:
        return False, None
    return s.get("status") == "ok", s.get("last_checkpoint")


def list_runs(a):
    """--list: the runs this command would do, in order, and whether each is done already (tab-separated)."""
    seeds = a.seed_range
    todo = {"pattern": 0, "grow": 0}
    print("kind\trun.name\tscene\tstate\tfolder\toverrides\tstart")
    for chi in a.chi:
        for seed in seeds:
            d = pattern_dir(a, chi, seed)
            ok = is_done(d)[0]
            todo["pattern"] += not ok
            state = ("done" if ok else "to run") + ("" if own_pattern(a) else " (the baseline's, shared)")
            ov = " ".join(a.pattern_overrides) or "-"
            print(f"pattern\t{pattern_name(a, chi, seed)}\tpattern.toml\t{state}\t{d}\t{ov}\t{a.cells0}-cell vesicle")
    for seed in seeds:
        for chi in a.chi:
            pdir = pattern_dir(a, chi, seed)
            ckpt = os.path.join(pdir, is_done(pdir)[1] or "<its last checkpoint>")
            for g in a.gamma:
                d = grow_dir(a, chi, g, seed)
                ok = is_done(d)[0]
                todo["grow"] += not ok
                ov = " ".join(a.grow_overrides) or "-"
                print(f"grow\t{grow_name(a, chi, g, seed)}\tgrow.toml\t{'done' if ok else 'to run'}\t{d}\t{ov}\t{ckpt}")
    print(f"to run: {todo['pattern']} pattern, {todo['grow']} growth run(s)", file=sys.stderr)


def run_grid(a):
    """Every pattern, then every growth run (both resumable); returns the growth rows."""
    seeds = a.seed_range
    with concurrent.futures.ThreadPoolExecutor(max_workers=a.jobs) as pool:
        pats = dict(zip([(c, s) for c in a.chi for s in seeds],
                        pool.map(lambda j: pattern(a, *j), [(c, s) for c in a.chi for s in seeds])))
        jobs = [(c, g, s) for s in seeds for c in a.chi for g in a.gamma]
        return [r for r in pool.map(lambda j: grow(a, *j, pats[(j[0], j[2])]), jobs) if r is not None]


def main():
    a = parse_args()
    runs.THREADS = a.threads
    runs.CONTINUE_FAILED = a.continue_failed
    global MEASURE_ONLY
    MEASURE_ONLY = a.measure_only
    if a.tables:
        write_tables(read_rows(a.csv), a.md_root, read_rows(a.sensitivity_csv))
        return
    a.bin = os.path.abspath(a.bin)
    # the rows record the binary that ran (or finished) them
    a.version = binary_version(a.bin) if os.access(a.bin, os.X_OK) else ""
    a.abin, a.analysis_version = a.bin, ""
    if a.analyze_bin:
        a.abin = os.path.abspath(a.analyze_bin)
        a.analysis_version = binary_version(a.abin)
        if not a.analysis_version:
            fail(f"{a.abin}: not a turingvertex binary (--analyze-bin)", 2)
    if not os.access(a.bin, os.X_OK):
        if a.list:  # the plan needs no binary; the overrides are then not checked
            print(f"note: {a.bin}: no binary, the --set values are not checked", file=sys.stderr)
            return list_runs(a)
        fail(f"{a.bin}: no turingvertex binary there (build it: bash scripts/setup.sh build)", 2)
    if a.variant:
        check_overrides(a)
    if a.list:
        return list_runs(a)
    os.makedirs(a.out, exist_ok=True)
    if a.variant:
        check_variant_record(a)
        new = run_grid(a)
        keys = {(a.variant, r["chi"], r["gamma"], int(r["seed"])) for r in new}
        # variants run by parallel calls: one at a time reads, merges and writes the CSV and the table
        with open(os.path.join(a.md_root, "figures", "fig8", "results.md"), "a") as lock:
            fcntl.flock(lock, fcntl.LOCK_EX)
            rows = [r for r in read_rows(a.sensitivity_csv)
                    if (r["variant"], r["chi"], r["gamma"], int(r["seed"])) not in keys] + new
            write_sensitivity_rows(a.sensitivity_csv, rows)
            write_sensitivity_table(read_rows(a.csv), read_rows(a.sensitivity_csv), a.md_root)
        return
    new = run_grid(a)
    keys = {(r["chi"], r["gamma"], int(r["seed"])) for r in new}
    # grid points run by parallel calls: one at a time reads, merges and writes the CSVs and the tables
    with open(os.path.join(a.md_root, "figures", "fig8", "results.md"), "a") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        rows = [r for r in read_rows(a.csv) if (r["chi"], r["gamma"], int(r["seed"])) not in keys] + new
        write_rows(a.csv, rows)
        here = os.path.dirname(os.path.abspath(a.csv))
        for name, part, cols in (("tips_over_time.csv", "_tips", TIPS_COLUMNS),
                                 ("spots_over_time.csv", "_spots", SPOT_COLUMNS)):
            path = os.path.join(here, name)
            old = [r for r in read_rows(path) if (r["chi"], r["gamma"], int(r["seed"])) not in keys]
            write_series(path, old + [x for r in new for x in r.get(part, [])], cols)
        write_tables(read_rows(a.csv), a.md_root, read_rows(a.sensitivity_csv))


# ---- tables ----

def at(rows, chi, gamma):
    return [r for r in rows if r["chi"] == chi and r["gamma"] == gamma]


def done(rows, chi, gamma):
    """The runs of a grid point that ended ok at the stop size (the paper's stage)."""
    return [r for r in at(rows, chi, gamma) if r["status"] == "ok" and int(r.get("reached") or 0)]


def classes_of(rows):
    """Per seed: its class; "failed" for a run that did not end ok; a * when it ended at --t-max
    short of the stop size (its class is then of a smaller tissue)."""
    out = []
    for r in sorted(rows, key=lambda x: int(x["seed"])):
        if r.get("status") != "ok" or not r.get("class"):
            out.append("failed")
        else:
            out.append(r["class"] + ("" if int(r.get("reached") or 0) else "*"))
    return out


def agreement(cls):
    """(modal class, seeds with it) over the classes given (failed runs left out, * ignored)."""
    known = [c.rstrip("*") for c in cls if c != "failed"]
    if not known:
        return "–", 0
    mode = max(CLASSES, key=known.count)
    return mode, known.count(mode)


def diagram(rows):
    lines = ["| χ \\ γ | " + " | ".join(GAMMAS) + " |", "|---|" + "---|" * len(GAMMAS)]
    for chi in CHIS:
        cells = []
        for g in GAMMAS:
            r = at(rows, chi, g)
            if not r:
                cells.append("not run")
                continue
            cls = classes_of(r)
            mode, n = agreement(cls)
            paper = PAPER.get((chi, g))
            hit = sum(c.rstrip("*") == paper for c in cls) if paper else None
            cells.append(f"{', '.join(cls)} (agree {n}/{len(cls)}: {mode}); paper: "
                         + (f"{paper} ({hit}/{len(cls)})" if paper else "not stated"))
        lines.append(f"| {chi} | " + " | ".join(cells) + " |")
    lines += ["", "(*: the run reached `--t-max` before the stop size, so its class is of a smaller tissue; "
              "failed: the run did not end ok. Agreement: seeds with the most common class, failed runs left out.)"]
    want = range(1, max([3] + [int(r["seed"]) for r in rows]) + 1)
    missing = [f"χ {chi}, γ {g}: seed{'s' if len(m) > 1 else ''} {', '.join(map(str, m))}" for chi in CHIS for g in GAMMAS
               if (m := [k for k in want if k not in {int(r["seed"]) for r in at(rows, chi, g)}])]
    lines += ["", "Not run yet: " + ("; ".join(missing) if missing else "none") + "."]
    return "\n".join(lines) + "\n"


def measures(rows):
    keys = [("cells", "cells"), ("t_stop", "t at stop"), ("protrusions", "protrusions"), ("tubes", "tubes"),
            ("branched", "branched"), ("max_length", "longest"), ("median_diameter", "median diameter"),
            ("undulation", "undulation"), ("spots", "spots"), ("cpu_s", "CPU s")]
    lines = ["| χ | γ | seeds (ok / reached) | " + " | ".join(k[1] for k in keys) + " |",
             "|---|---|---|" + "---|" * len(keys)]
    for chi in CHIS:
        for g in GAMMAS:
            r = at(rows, chi, g)
            if not r:
                continue
            ok = [x for x in r if x["status"] == "ok"]
            reached = sum(int(x.get("reached") or 0) for x in ok)
            r = ok
            lines.append(f"| {chi} | {g} | {len(at(rows, chi, g))} ({len(ok)} / {reached}) | "
                         + " | ".join((num if k in ("cells", "t_stop", "cpu_s") else fmt)([x.get(k) for x in r])
                                      for k, _ in keys) + " |")
    return "\n".join(lines) + "\n"


def paired_ratios(rows, key):
    """Per seed with both runs at the stop size: (thin value, thick value, thick / thin) of a column."""
    def by_seed(chi, gamma):
        return {int(r["seed"]): float(r[key]) for r in done(rows, chi, gamma) if r.get(key) not in (None, "")}
    thick, thin = by_seed("0.1", "1"), by_seed("0.01", "100")
    return [(thin[s], thick[s], thick[s] / thin[s]) for s in sorted(set(thick) & set(thin)) if thin[s] > 0]


def ratio_table(rows):
    """Fig 5: thick (chi 0.1, gamma 1) over thin (chi 0.01, gamma 100) diameters, paired by seed. The
    verdict is on the median protrusion diameter (every protrusion: at the stop size not all are
    tubes yet); the mean diameter of the tubes (aspect >= 1) beside it, where both runs have tubes."""
    lines = ["| measure (at the stop size), mean ± 95 % half-width over paired seeds | seeds | thin: χ = 0.01, γ = 100 "
             "| thick: χ = 0.1, γ = 1 | ratio thick / thin (each seed) | paper |", "|---|---|---|---|---|---|"]
    for key, what in (("median_diameter", "median protrusion diameter"),
                      ("mean_tube_diameter", "mean tube diameter (aspect ≥ 1)")):
        p = [x for x in paired_ratios(rows, key) if x[0] > 0 and x[1] > 0]
        each = ", ".join(f"{x[2]:.2f}" for x in p)
        lines.append(f"| {what} | {len(p)} | {fmt([x[0] for x in p])} | {fmt([x[1] for x in p])} | "
                     f"{fmt([x[2] for x in p])}{' (' + each + ')' if p else ''} | ≈ 1.8 |")
    ratios = [x[2] for x in paired_ratios(rows, "median_diameter")]
    lines += ["", f"Verdict (on the median-diameter ratio, the rule of `claims.py`): {claims.ratio_verdict(ratios)}."]
    return "\n".join(lines) + "\n"


def mechanism_tables(rows):
    """Fig 6 (heads that split, chi = 0.01 per gamma) and Fig 7 (domain speed, chi = 0.1 per gamma)."""
    f6 = ["| χ = 0.01, γ | seeds | heads that split (a protrusion gaining a tip) | separations (one protrusion "
          "becoming two) | most tips on one protrusion | branched at the stop |", "|---|---|---|---|---|---|"]
    f7 = ["| χ = 0.1, γ | seeds | domain speed over the tissue (L/T, median over matched pairs) | raw centroid "
          "speed (L/T) | spots matched between outputs | spots at the stop |", "|---|---|---|---|---|---|"]
    for g in GAMMAS:
        r = done(rows, "0.01", g)
        if r:
            f6.append(f"| {g} | {len(r)} | {fmt([x.get('head_splits') for x in r])} | "
                      f"{fmt([x.get('separations') for x in r])} | {fmt([x.get('tips_max') for x in r])} | "
                      f"{fmt([x.get('branched') for x in r])} |")
        r = done(rows, "0.1", g)
        if r:
            f7.append(f"| {g} | {len(r)} | {fmt([x.get('spot_speed_tissue') for x in r])} | "
                      f"{fmt([x.get('spot_speed_raw') for x in r])} | {fmt([x.get('spots_matched') for x in r])} | "
                      f"{fmt([x.get('spots') for x in r])} |")
    s1, s100 = ([float(x["spot_speed_tissue"]) for x in done(rows, "0.1", g) if x.get("spot_speed_tissue")]
                for g in ("1", "100"))
    v = "not yet judged (fewer than 2 seeds at γ = 1 and 100)"
    if len(s1) >= 2 and len(s100) >= 2:
        (m1, h1), (m2, h2) = interval(s1), interval(s100)
        v = ("reproduced: γ = 100's domains move faster, intervals apart" if m2 - h2 > m1 + h1 else
             "partly: faster on average, intervals overlap" if m2 > m1 else "not: not faster at γ = 100")
    f7 += ["", f"Paper (Fig 7): at γ = 100 the activator domains move quickly over the tissue. Verdict: {v}."]
    return "\n".join(f6) + "\n", "\n".join(f7) + "\n"


def num(values):
    """fmt() for counts and times that reach the thousands (4012 ± 35, not 4.01e+03 ± 35)."""
    v = [float(x) for x in values if x not in (None, "")]
    if not v:
        return "–"
    m, h = interval(v)
    ms = f"{m:.0f}" if abs(m) >= 1000 else f"{m:.3g}"
    hs = "nan" if h != h else f"{h:.0f}" if h >= 100 else f"{h:.2g}"
    return f"{ms} ± {hs}"


def header(rows):
    if not rows:
        return ("Written by `figures/fig8/grid.py --tables` from `figures/fig8/replicates.csv`, which holds no "
                "growth run yet (the grid is run by `figures/fig8/grid.py`; commands in `figures/README.md`).\n\n")
    seeds = len({int(r["seed"]) for r in rows})
    stop = sorted({r["stop_cells"] for r in rows})
    cells0 = sorted({r["cells0"] for r in rows})
    return (f"Written by `figures/fig8/grid.py --tables` from `figures/fig8/replicates.csv` ({len(rows)} growth runs, "
            f"{seeds} seed(s); start {'/'.join(cells0) or '–'} cells, stop at {'/'.join(stop) or '–'} cells); "
            "mean ± 95 % t-interval half-width over seeds (over the runs that ended ok, and in the Fig 5–7 tables "
            "that reached the stop size).\n\n")


SENS_BEGIN, SENS_END = "<!-- sensitivity: written by figures/fig8/grid.py -->", "<!-- end of sensitivity -->"
SENS_KEYS = [("class_reason", "decided by"), ("protrusions", "protrusions"), ("tubes", "tubes"),
             ("branched", "branched"), ("max_length", "longest"), ("mean_tube_diameter", "mean tube diameter"),
             ("undulation", "undulation"), ("cells", "cells"), ("t_stop", "t at stop"), ("cpu_s", "CPU s"),
             ("cpu_s_pattern", "CPU s pattern")]


def compared(r):
    """A run whose class counts in "class changed": ended ok, classified, at the stop size."""
    return r is not None and r.get("status") == "ok" and r.get("class") and int(r.get("reached") or 0)


def sensitivity_point(base, var):
    """One variant at one grid point: "class changed" line and the per-seed rows, baseline beside variant.
    base: the replicates.csv rows of that grid point."""
    v0 = var[0]
    by_seed = {int(r["seed"]): r for r in base if r["cells0"] == v0["cells0"] and r["stop_cells"] == v0["stop_cells"]}
    lines, changed, n, skipped = [], [], 0, []
    for r in sorted(var, key=lambda x: int(x["seed"])):
        s = int(r["seed"])
        b = by_seed.get(s)
        for who, x in (("baseline", b), (v0["variant"], r)):
            if x is None:
                lines.append(f"| {who} | {s} | not run |" + " |" * len(SENS_KEYS))
                continue
            cls = classes_of([x])[0]
            lines.append(f"| {who} | {s} | {cls} | " + " | ".join(str(x.get(k) or "–") for k, _ in SENS_KEYS) + " |")
        if compared(b) and compared(r):
            n += 1
            if b["class"] != r["class"]:
                changed.append(f"seed {s}: {b['class']} → {r['class']}")
        else:
            skipped.append(f"seed {s} ({'no baseline row' if b is None else 'not both ok at the stop size'})")
    head = (f"**{v0['variant']}** (`{v0['overrides']}`), χ = {v0['chi']}, γ = {v0['gamma']}, {v0['cells0']} → "
            f"{v0['stop_cells']} cells: class changed in {len(changed)} of {n} seeds"
            + (f" ({'; '.join(changed)})" if changed else "")
            + (f"; not compared: {', '.join(skipped)}" if skipped else "") + ".")
    return head, lines


def sensitivity_table(rows, sens):
    if not sens:
        return ("Written by `figures/fig8/grid.py --variant` (and `--tables`) from `figures/fig8/sensitivity.csv`, "
                "which holds no variant run yet (commands in `figures/fig8/README.md`).\n")
    out = ["Written by `figures/fig8/grid.py --variant` (and `--tables`) from `figures/fig8/sensitivity.csv`, "
           "each variant's runs beside the baseline's of `figures/fig8/replicates.csv` (same χ, γ, seed, start "
           "and stop size). \"decided by\": the class rule (`figures/README.md`, \"Class\"); \"class changed\" "
           "counts the seeds where both runs ended ok at the stop size. CPU s: the growth run; CPU s pattern: "
           "its pattern phase (the baseline's for a variant of growth keys only).", ""]
    hdr = ["| run | seed | class | " + " | ".join(k[1] for k in SENS_KEYS) + " |",
           "|---|---|---|" + "---|" * len(SENS_KEYS)]
    heads, tables = [], []
    names = sorted({r["variant"] for r in sens}, key=natural)
    for name in names:
        mine = [r for r in sens if r["variant"] == name]
        for chi, g in sorted({(r["chi"], r["gamma"]) for r in mine}, key=lambda p: (float(p[0]), float(p[1]))):
            head, lines = sensitivity_point(at(rows, chi, g), at(mine, chi, g))
            heads.append("- " + head)
            tables += [f"{name} (`{mine[0]['overrides']}`) at χ = {chi}, γ = {g}:", ""] + hdr + lines + [""]
    return "\n".join(out + heads + [""] + tables)


def write_sensitivity_table(rows, sens, md_root):
    text = sensitivity_table(rows, sens)
    rel = "figures/fig8/results.md"
    write_between_markers(os.path.join(md_root, rel), SENS_BEGIN, SENS_END, text)
    print(f"{rel}:\n{text}")


OTHER_SIZES = [("matched", "χ = 0.01 stopped at the size where the χ = 0.001 runs end at `--t-max` (the equal-size "
                            "comparison of the claims table)"),
               ("beyond", "grown past the paper's stage: does the class hold later?")]


def write_other_sizes(md_root, rows):
    """fig8/results.md between its "other sizes" markers: one row per run of the grid's runs to other stop sizes
    (figures/fig8/<name>/replicates.csv, each written by a grid.py call with --stop-cells N --csv there), per
    grid point their classes beside those of rows (the grid's, at its stop size)."""
    path = os.path.join(md_root, "figures", "fig8", "results.md")
    begin, end = "<!-- other sizes: written by figures/fig8/grid.py -->", "<!-- end of other sizes -->"
    with open(path) as f:
        if begin not in f.read():  # (a partial copy of figures/, the smoke test's)
            return
    cols = [("cells", "cells"), ("t_stop", "t at stop"), ("class", "class"), ("protrusions", "protrusions"),
            ("tubes", "tubes"), ("max_length", "longest"), ("median_diameter", "median diameter"),
            ("undulation", "undulation"), ("cpu_s", "CPU s")]
    lines = []
    for name, what in OTHER_SIZES:
        rel = f"figures/fig8/{name}/replicates.csv"
        rs = read_rows(os.path.join(md_root, rel))
        if not rs:
            continue
        lines += [f"`{rel}`: {what}", "",
                  "| χ | γ | seed | stop size | status | " + " | ".join(c[1] for c in cols) + " |",
                  "|---|---|---|---|---|" + "---|" * len(cols)]
        lines += [f"| {r['chi']} | {r['gamma']} | {r['seed']} | {r['stop_cells']} | {r['status']} | "
                  + " | ".join(str(r.get(k, "")) for k, _ in cols) + " |" for r in rs]
        lines.append("")
        for chi in CHIS:  # per grid point: the classes per seed there, beside the paper's and the stop-size ones
            for g in GAMMAS:
                here = at(rs, chi, g)
                if not here:
                    continue
                cls = classes_of(here)
                mode, n = agreement(cls)
                base = ", ".join(classes_of(at(rows, chi, g))) or "not run"
                lines.append(f"- χ = {chi}, γ = {g}, stop {'/'.join(sorted({r['stop_cells'] for r in here}))}: "
                             f"{', '.join(cls)} (agree {n}/{len(cls)}: {mode}); at the grid's stop size: {base}; "
                             f"paper: {PAPER.get((chi, g), 'not stated')}")
        lines.append("")
    write_between_markers(path, begin, end, "\n".join(lines) or "(none yet)\n")


def write_tables(rows, md_root, sens):
    head = header(rows)
    f6, f7 = mechanism_tables(rows)
    parts = {
        "figures/fig8/results.md": ("grid", head + "Classes per seed (seed 1, 2, …) at the stop size:\n\n"
                                    + diagram(rows) + "\nMeasures at the stop size:\n\n" + measures(rows)),
        "figures/fig5/results.md": ("ratio", head + ratio_table(rows)),
        "figures/fig6/results.md": ("mechanism", head + f6),
        "figures/fig7/results.md": ("mechanism", head + f7),
    }
    why = ("Judged by `figures/fig8/claims.py` from `figures/fig8/replicates.csv` (runs that ended ok at the stop "
           "size): the rule is applied to each seed (a comparison: to the two runs of the same seed); reproduced = "
           "in every seed (≥ 2 seeds), partly = in some, not = in none, contradicts = in none and the opposite in "
           "every seed.\n\n")
    # the chi = 0.01 runs stopped at the size where the chi = 0.001 runs ended at --t-max (equal-size comparison)
    matched = read_rows(os.path.join(md_root, "figures", "fig8", "matched", "replicates.csv"))
    why8 = why
    if matched:
        why8 += ("Where every χ = 0.001 run of a γ ended at `--t-max` short of the stop size, "
                 "\"the structures grow with χ\" compares it with the χ = 0.01 run of the same seed stopped at about "
                 "its size (`grid.py --chi 0.01 --stop-cells N --csv figures/fig8/matched/replicates.csv`); where "
                 "some reached it and others did not, each seed is compared at its own size.\n\n")
    later = read_rows(os.path.join(md_root, "figures", "fig8", "beyond", "replicates.csv"))  # grown past the stage
    for rel, text in (("figures/fig5/results.md", claims.fig5(rows, later)), ("figures/fig6/results.md", claims.fig6(rows)),
                      ("figures/fig7/results.md", claims.fig7(rows)),
                      ("figures/fig8/results.md", claims.fig8(rows, PAPER, matched, later))):
        parts[rel + "#claims"] = ("claims", (why8 if "fig8" in rel else why) + text)
    for rel, (name, text) in parts.items():
        rel = rel.split("#")[0]
        write_between_markers(os.path.join(md_root, rel), f"<!-- {name}: written by figures/fig8/grid.py -->",
                              f"<!-- end of {name} -->", text)
        print(f"{rel}:\n{text}")
    write_sensitivity_table(rows, sens, md_root)
    write_other_sizes(md_root, rows)
    plot(rows, os.path.join(md_root, "figures", "fig8", "grid_classes.png"))
    import verdicts  # figures/tools: the per-figure verdict table follows the claims
    verdicts.write(os.path.join(md_root, "figures"))
    import costs  # figures/tools: and figures/README.md's cost table the CPU columns
    readme = os.path.join(md_root, "figures", "README.md")
    if os.path.exists(readme):  # (not in a partial copy of figures/, the smoke test's)
        write_between_markers(readme, costs.BEGIN, costs.END, costs.table(os.path.join(md_root, "figures")))


def plot(rows, path):
    """The diagram: per grid point one square per seed coloured by its class, beside the paper's."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch, Rectangle
    colour = {"protrusion": "tab:orange", "thin_tube": "tab:blue", "thick_tube": "tab:purple",
              "undulation": "tab:green", "none": "lightgrey", "failed": "white"}
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.6))
    for ax, title in zip(axes, ["measured (one square per seed; hatched: short of the stop size)",
                                "paper (Fig 8b, from its text)"]):
        ax.set_xlim(0, 3)
        ax.set_ylim(0, 3)
        ax.set_xticks([0.5, 1.5, 2.5], GAMMAS)
        ax.set_yticks([0.5, 1.5, 2.5], CHIS)
        ax.set_xlabel("γ")
        ax.set_ylabel("χ")
        ax.set_title(title)
        for i, chi in enumerate(CHIS):
            for k, g in enumerate(GAMMAS):
                if ax is axes[1]:
                    c = PAPER.get((chi, g))
                    ax.add_patch(Rectangle((k + 0.1, i + 0.1), 0.8, 0.8, fc=colour[c] if c else "white", ec="k"))
                    ax.text(k + 0.5, i + 0.5, c or "not stated", ha="center", va="center", fontsize=8)
                    continue
                cls = classes_of(at(rows, chi, g))
                n = max(len(cls), 1)
                for j, c in enumerate(cls):
                    ax.add_patch(Rectangle((k + 0.1 + 0.8 * j / n, i + 0.25), 0.8 / n, 0.5, fc=colour[c.rstrip("*")],
                                           ec="k", hatch="//" if c.endswith("*") else None))
                mode, agree = agreement(cls)
                ax.text(k + 0.5, i + 0.12, f"{agree}/{len(cls)} {mode}" if cls else "not run", ha="center",
                        fontsize=7)
    fig.legend(handles=[Patch(color=colour[c], label=c) for c in CLASSES], loc="lower center", ncol=5)
    fig.tight_layout(rect=(0, 0.08, 1, 1))
    fig.savefig(path, dpi=100)
    plt.close(fig)


if __name__ == "__main__":
    main()

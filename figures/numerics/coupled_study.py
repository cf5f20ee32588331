#!/usr/bin/python3
"""Error against run time of the coupled model (mechanics + chemistry + growth + division +
reconnection) for one run: coupled_study.toml (200-cell vesicle, activator growth, chi = 0.1,
gamma = 1, t = 0 to 50, tau_sd_frac = 0 so the run is deterministic; the scene holds the paper's
steps, SETTINGS the --set overrides of the other settings).

  /usr/bin/python3 figures/numerics/coupled_study.py [--binary build/turingvertex] [--only NAME ...]
      [--rerun] [--plot-only]

Runs every setting of SETTINGS, one at a time, into runs/coupled_study/<name>/ unless that folder
already holds a run of the same settings (finished, or stopped by the code's checks; --rerun forces),
then measures each against the reference (REFERENCE) and writes next to this script:
coupled_study.csv, coupled_study_time.csv (the differences at every output, t = 0, 5, ..., 50) and
coupled_study.png. --plot-only re-plots from the two CSVs. Re-running every setting costs ~7.5 min
CPU (the reference alone ~5 min).

Columns of coupled_study.csv (differences are to the reference; nan where a run stopped early):
  status, t_reached   "ok", or "failed" with the time the run was stopped at (summary.json)
  cpu_s, wall_s       process CPU time and wall time of the run (summary.json); the 2-core machine
                      was shared, so the plot uses CPU time
  cells, cells_err    cell count at the last output (t = 50; t = 10 for a stopped run), |difference|
  cells_err_tmax      max over the common outputs of |cell count difference|
  spots, spots_err    spot count at t = 50 (series.csv) and |difference|
  chamfer             symmetric mean nearest-neighbour distance between the two clouds of cell
                      centres at t = 50: (mean_a min_b |a-b| + mean_b min_a |a-b|) / 2
  dA_max, dA_mean, dI_max   max / mean |conc_A difference| (max |conc_I difference|) at t = 50 over
                      the n_matched cells found in both runs (same id and parent; sisters paired by
                      position, see match())
  chamfer_t10, dA_max_t10   the same at t = 10 (available for the stopped runs too)
  same_topology_until last output time up to which the run had, in every output interval, the
                      reference's cell count and numbers of I->H, H->I and divisions
  ih, hi, divisions   totals over the run (from series.csv)

The seed study (issue 13): a few settings (SEED_SETTINGS) over seeds 1..N from independent random starts:

  /usr/bin/python3 figures/numerics/coupled_study.py --seeds 5 [--jobs 2] [--only NAME ...] [--rerun]
  /usr/bin/python3 figures/numerics/coupled_study.py --tables     (rewrites the table from the CSV only)

runs each setting with run.seed = 1..N into runs/coupled_seeds/<name>/seed<S>/ (skipping finished or
stopped runs of the same settings), one thread each, a second run at once (--jobs 2) only while the
1-minute load is below 3. The seed changes the streams builder.vesicle (the 200-cell mesh), tissue.v_eq
(the cells' initial v_eq) and turing.init (the start concentrations), docs/random.md; the "+noise"
settings (growth.tau_sd_frac = 0.1, the default) also growth.noise. Measures at t = 50 by
figures/tools/spots.py (rho_sw = 0.5), written per run to coupled_seeds.csv (columns below) and as a table
between the coupled_seeds markers of README.md (mean and 95 % t-interval over seeds per setting):
  setting, seed, noise    SEED_SETTINGS name, run.seed, 1 for the growth-noise settings
  status, t_reached, error    "ok", or "failed" with the time and message of the stop (summary.json)
  cpu_s, steps, chemistry_steps   process CPU time (one thread), coupling and chemistry steps
  cells, spots, fraction_above, rhoA_max, spot_sizes   spots.py at the last output (empty if stopped)
  pair, d_cells, d_spots, chamfer_pair   against the pair setting's run of the same seed (SEED_SETTINGS): the
                      differences of the counts and the Chamfer distance of the cell centres
"""
import argparse
import csv
import json
import os
import subprocess
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tools"))
import spots as spots_tool  # noqa: E402
from stats import fmt  # noqa: E402
from tables import write_between_markers  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
SCENE = os.path.join(HERE, "coupled_study.toml")
CSV = os.path.join(HERE, "coupled_study.csv")
CSV_T = os.path.join(HERE, "coupled_study_time.csv")
PNG = os.path.join(HERE, "coupled_study.png")
FINAL_N, EARLY_N = 10, 2  # outputs every 5: t = 50 and t = 10


def ros2(tol, dt):
    return {"turing.integrator": "ros2", "turing.dt": dt, "turing.step_tolerance": tol}


def euler_mech(dt):
    return {"mechanics.integrator": "euler", "mechanics.dt": dt}


# name, family (plot series), point label, --set overrides of coupled_study.toml (= the paper's steps)
SETTINGS = [
    ("paper", "paper", "paper", {}),
    ("paper_iterative", "paper", "paper + iterative E_th 1e-5",
     {"mechanics.solver": "iterative", "mechanics.tolerance": 1e-5}),
    ("paper_half", "paper", "paper steps / 2",
     {"run.dt": 0.0025, **euler_mech(0.0025), "turing.dt": 0.00025}),
]
for _rdt in (0.01, 0.02, 0.05):
    for _tol in (1e-3, 1e-5):
        SETTINGS.append(("c%g_ros2_%g" % (_rdt, _tol), "ros2 %g" % _tol, "dt %g" % _rdt,
                         {"run.dt": _rdt, **euler_mech(0.005), **ros2(_tol, _rdt)}))
for _mtol in (1e-4, 1e-6):
    SETTINGS.append(("c0.05_rk_%g_ros2_1e-05" % _mtol, "rk", "rk %g" % _mtol,
                     {"run.dt": 0.05, "mechanics.integrator": "rk", "mechanics.tolerance": _mtol,
                      **ros2(1e-5, 0.05)}))
# A fine all-Euler-mechanics run (it is stopped at t = 12.94, see the README), a check of the
# reference and the reference (rk mechanics: explicit Euler is stopped by the same event).
SETTINGS.append(("fine_euler", "fine", "dt 0.0025 euler 0.00125 ros2 1e-7",
                 {"run.dt": 0.0025, **euler_mech(0.00125), **ros2(1e-7, 0.0025)}))
SETTINGS.append(("ref_check", "ref", "ref check (dt 0.005 rk 1e-6 ros2 1e-6)",
                 {"run.dt": 0.005, "mechanics.integrator": "rk", "mechanics.tolerance": 1e-6,
                  **ros2(1e-6, 0.005)}))
SETTINGS.append(("ref", "ref", "reference",
                 {"run.dt": 0.0025, "mechanics.integrator": "rk", "mechanics.tolerance": 1e-7,
                  **ros2(1e-7, 0.0025)}))
REFERENCE = "ref"


def run_dir(name):
    return os.path.join(ROOT, "runs", "coupled_study", name)


def done(name, sets):
    """A finished run of the same settings is already there."""
    return done_in(run_dir(name), sets)


def done_in(d, sets):
    """Folder d holds a finished run of the same settings."""
    try:
        with open(os.path.join(d, "summary.json")) as f:
            s = json.load(f)
        with open(os.path.join(d, "settings.json")) as f:
            old = json.load(f)
    except (OSError, ValueError):
        return False
    # a failed run (stopped by the code's checks) is a result too: kept unless --rerun
    return s.get("status") in ("ok", "failed") and old == {k: str(v) for k, v in sets.items()}


def run(binary, name, sets):
    d = run_dir(name)
    os.makedirs(d, exist_ok=True)
    cmd = [binary, "run", SCENE, "--out", d, "--overwrite", "--quiet"]
    for k, v in sets.items():
        cmd += ["--set", "%s=%s" % (k, v)]
    print(" ".join(cmd), flush=True)
    rc = subprocess.run(cmd).returncode
    if rc not in (0, 1):  # 1: the run stopped with an error, recorded in summary.json
        raise SystemExit("%s: exit code %d" % (name, rc))
    with open(os.path.join(d, "settings.json"), "w") as f:
        json.dump({k: str(v) for k, v in sets.items()}, f)


def read_cells(path):
    """Centres (n x 3) and {id: (parent, centre, conc_A, conc_I)}."""
    with open(path) as f:
        rows = list(csv.DictReader(f))
    xyz = np.array([[float(r["cx"]), float(r["cy"]), float(r["cz"])] for r in rows])
    cells = {int(r["id"]): (int(r["parent"]), xyz[i], float(r["conc_A"]), float(r["conc_I"]))
             for i, r in enumerate(rows)}
    return xyz, cells


def match(a, b):
    """Pairs (id in a, id in b) of the same cell: same id and parent, except that two sisters (the
    daughters of one division, ids k and k + 1 in both runs) are paired by position: which daughter
    gets the first id follows the sign of the division axis, which round-off can flip."""
    common = [i for i in a if i in b and a[i][0] == b[i][0]]
    by_parent = {}
    for i in common:
        if a[i][0] >= 0:
            by_parent.setdefault(a[i][0], []).append(i)
    swap = {}
    for p, ids in by_parent.items():
        if len(ids) == 2:
            i, j = ids
            direct = np.linalg.norm(a[i][1] - b[i][1]) + np.linalg.norm(a[j][1] - b[j][1])
            crossed = np.linalg.norm(a[i][1] - b[j][1]) + np.linalg.norm(a[j][1] - b[i][1])
            if crossed < direct:
                swap[i], swap[j] = j, i
    return [(i, swap.get(i, i)) for i in common]


def read_series(name):
    with open(os.path.join(run_dir(name), "series.csv")) as f:
        return [(float(r["t"]), int(r["cells"]), int(r["spots"]), int(r["ih"]), int(r["hi"]), int(r["divisions"]))
                for r in csv.DictReader(f)]


def chamfer(a, b):
    d = np.sqrt(((a[:, None, :] - b[None, :, :]) ** 2).sum(axis=2))
    return 0.5 * (d.min(axis=1).mean() + d.min(axis=0).mean())


def compare(name, n):
    """Chamfer distance and matched-cell concentration differences at output n against the reference."""
    xyz, cells = read_cells(os.path.join(run_dir(name), "cells_%04d.csv" % n))
    ref_xyz, ref_cells = read_cells(os.path.join(run_dir(REFERENCE), "cells_%04d.csv" % n))
    pairs = match(cells, ref_cells)
    dA = np.array([abs(cells[i][2] - ref_cells[j][2]) for i, j in pairs])
    dI = np.array([abs(cells[i][3] - ref_cells[j][3]) for i, j in pairs])
    return {"chamfer": chamfer(xyz, ref_xyz), "n_matched": len(pairs), "dA_max": dA.max(), "dA_mean": dA.mean(),
            "dI_max": dI.max()}


def describe(sets):
    mi = sets.get("mechanics.integrator", "euler")
    mech = "%s %s" % (mi, sets.get("mechanics.tolerance") if mi == "rk" else sets.get("mechanics.dt", 0.005))
    if sets.get("mechanics.solver") == "iterative":
        mech += " iterative E_th %g" % sets["mechanics.tolerance"]
    ti = sets.get("turing.integrator", "euler")
    chem = "%s %s" % (ti, sets.get("turing.step_tolerance") if ti == "ros2" else sets.get("turing.dt", 0.0005))
    return mech, chem


def measure():
    ref_series = read_series(REFERENCE)
    rows = []
    nan = float("nan")
    for name, family, label, sets in SETTINGS:
        with open(os.path.join(run_dir(name), "summary.json")) as f:
            s = json.load(f)
        series = read_series(name)
        ok = s["status"] == "ok"
        # topological history: (cells, I->H, H->I, divisions) in every output interval, as the reference's
        same_until = 0.0
        for r, q in zip(series, ref_series):
            if r[1:2] + r[3:] != q[1:2] + q[3:]:
                break
            same_until = r[0]
        final = compare(name, FINAL_N) if ok else {}
        early = compare(name, EARLY_N)
        mech, chem = describe(sets)
        rows.append({
            "name": name, "family": family, "label": label, "run_dt": sets.get("run.dt", 0.005),
            "mechanics": mech, "turing": chem, "status": s["status"], "t_reached": s["t"],
            "cpu_s": s["cpu_s"], "wall_s": s["wall_s"], "steps": s["steps"], "chemistry_steps": s["chemistry_steps"],
            "cells": series[-1][1],
            "cells_err": abs(series[-1][1] - ref_series[-1][1]) if ok else nan,
            "cells_err_tmax": max(abs(r[1] - q[1]) for r, q in zip(series, ref_series)),
            "spots": series[-1][2] if ok else nan,
            "spots_err": abs(series[-1][2] - ref_series[-1][2]) if ok else nan,
            "chamfer": final.get("chamfer", nan), "n_matched": final.get("n_matched", nan),
            "dA_max": final.get("dA_max", nan), "dA_mean": final.get("dA_mean", nan),
            "dI_max": final.get("dI_max", nan),
            "chamfer_t10": early["chamfer"], "dA_max_t10": early["dA_max"],
            "same_topology_until": same_until,
            "ih": sum(r[3] for r in series), "hi": sum(r[4] for r in series),
            "divisions": sum(r[5] for r in series),
        })
    return rows


COLS = ["name", "family", "label", "run_dt", "mechanics", "turing", "status", "t_reached", "cpu_s", "wall_s",
        "steps", "chemistry_steps", "cells", "cells_err", "cells_err_tmax", "spots", "spots_err", "chamfer",
        "n_matched", "dA_max", "dA_mean", "dI_max", "chamfer_t10", "dA_max_t10", "same_topology_until",
        "ih", "hi", "divisions"]


def write_time_csv():
    """Chamfer distance and matched-cell differences to the reference at every output (t = 0, 5, ..., 50)."""
    with open(CSV_T, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["name", "t", "cells", "chamfer", "dA_max", "dA_mean", "n_matched"])
        for name, _, _, _ in SETTINGS:
            for t, cells, *_ in read_series(name):
                n = int(round(t / 5))
                c = compare(name, n)
                w.writerow([name, "%g" % t, cells, "%.4g" % c["chamfer"], "%.4g" % c["dA_max"], "%.4g" % c["dA_mean"],
                            c["n_matched"]])
    print("wrote", CSV_T)


def write_csv(rows):
    with open(CSV, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLS)
        w.writeheader()
        for r in rows:
            w.writerow({k: ("%.4g" % r[k] if isinstance(r[k], float) else r[k]) for k in COLS})
    print("wrote", CSV)


def plot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    with open(CSV) as f:
        allrows = list(csv.DictReader(f))
    rows = [r for r in allrows if r["name"] != REFERENCE]
    ref = [r for r in allrows if r["name"] == REFERENCE][0]
    ref_cpu = float(ref["cpu_s"])
    style = {"paper": ("s", "C3", "paper's steps (Euler mech 0.005, Euler chem 5e-4) and two variants"),
             "ros2 0.001": ("o", "C0", "Euler mech 0.005, ROS2 tol 1e-3, run.dt 0.01 / 0.02 / 0.05"),
             "ros2 1e-05": ("^", "C1", "Euler mech 0.005, ROS2 tol 1e-5, run.dt 0.01 / 0.02 / 0.05"),
             "rk": ("D", "C2", "rk mech (tol 1e-4, 1e-6), ROS2 1e-5, run.dt 0.05"),
             "fine": ("v", "C4", "run.dt 0.0025, Euler mech 0.00125, ROS2 1e-7"),
             "ref": ("*", "k", "reference check: run.dt 0.005, rk mech 1e-6, ROS2 1e-6")}
    short = {"paper": "paper", "paper_iterative": "paper+iter", "paper_half": "paper/2", "ref_check": "ref check",
             "fine_euler": "fine Euler"}

    def lab(r):
        if r["name"] in short:
            return short[r["name"]]
        return r["label"].replace("dt ", "")

    def panel(ax, col, title, logy=True, ok_only=False):
        use = [r for r in rows if r[col] not in ("", "nan") and (r["status"] == "ok" or not ok_only)]
        vals = [float(r[col]) for r in use if float(r[col]) > 0]
        floor = min(vals) / 3 if vals else 0.1
        order = sorted(use, key=lambda r: (float(r[col]), float(r["cpu_s"])))
        offsets = {r["name"]: (4, [3, -9, 10, -16][k % 4]) for k, r in enumerate(order)}
        for fam, (mk, c, _) in style.items():
            pts = sorted((float(r["cpu_s"]), float(r[col]), r) for r in use if r["family"] == fam)
            ys = [y if (y > 0 or not logy) else floor for _, y, _ in pts]
            ax.plot([p[0] for p in pts], ys, mk, color=c, ms=8 if fam == "ref" else 5,
                    ls="-" if fam.startswith("ros2") else "")
            for (x, y, r), yy in zip(pts, ys):
                ax.annotate(lab(r) + (" (=0)" if (y <= 0 and logy) else "") + (" STOPPED" if r["status"] != "ok" else ""),
                            (x, yy), fontsize=6, xytext=offsets[r["name"]], textcoords="offset points")
        ax.set_xscale("log")
        if logy:
            ax.set_yscale("log")
        ax.axvline(ref_cpu, color="grey", lw=0.8, ls=":")
        ax.text(ref_cpu, 0.5, "reference\n%.0f s " % ref_cpu, transform=ax.get_xaxis_transform(), fontsize=6,
                ha="right", va="center")
        ax.set_xlim(0.7, ref_cpu * 1.5)
        ax.set_xlabel("CPU time [s] (t = 0 to 50, one core)")
        ax.set_title(title, fontsize=9)
        ax.grid(True, which="both", alpha=0.3)

    fig, axes = plt.subplots(2, 3, figsize=(15, 9.5))
    panel(axes[0, 0], "chamfer", "shape at t = 50: Chamfer distance of the cell centres\n(mean centre spacing 0.91)")
    panel(axes[0, 1], "dA_max", "max |conc_A difference| at t = 50, matched cells")
    panel(axes[0, 2], "dA_mean", "mean |conc_A difference| at t = 50, matched cells")
    panel(axes[1, 0], "cells", "final cell count (reference %s; spots = 1 in every run at every output)" % ref["cells"],
          logy=False, ok_only=True)
    axes[1, 0].axhline(float(ref["cells"]), color="k", lw=0.8, ls="--")
    axes[1, 0].set_ylim(245, 256)
    panel(axes[1, 1], "chamfer_t10", "Chamfer distance at t = 10 (the stopped runs too)")
    for ax in axes[:, 0]:
        ax.set_ylabel("against the reference (zeros drawn at the floor, '(=0)')")
    axes[1, 0].set_ylabel("cells at t = 50 (finished runs)")
    ax = axes[1, 2]
    if os.path.exists(CSV_T):
        with open(CSV_T) as f:
            tr = list(csv.DictReader(f))
        fam = {r["name"]: r["family"] for r in allrows}
        for name in [r["name"] for r in rows]:
            pts = [(float(r["t"]), float(r["chamfer"])) for r in tr if r["name"] == name and float(r["t"]) > 0]
            mk, c, _ = style[fam[name]]
            ax.semilogy([p[0] for p in pts], [p[1] for p in pts], mk + "-", color=c, ms=3, lw=0.8)
        ax.set_xlabel("t")
        ax.set_title("Chamfer distance to the reference against time", fontsize=9)
        ax.grid(True, which="both", alpha=0.3)
    handles = [plt.Line2D([], [], marker=mk, color=c, ls="", label=l) for mk, c, l in style.values()]
    fig.legend(handles=handles, loc="lower center", ncol=3, fontsize=8)
    fig.suptitle("Coupled model: 200-cell vesicle, activator growth, chi = 0.1, gamma = 1, t = 0 to 50, no growth noise; "
                 "reference: run.dt 0.0025, rk mech 1e-7, ROS2 1e-7", fontsize=10)
    fig.tight_layout(rect=(0, 0.06, 1, 0.97))
    fig.savefig(PNG, dpi=110)
    print("wrote", PNG)


# --seeds: a few settings over seeds 1..N from independent random starts (issue 13). run.seed = S
# builds the vesicle with seed S (stream builder.vesicle), draws the cells' initial v_eq (tissue.v_eq)
# and the start (turing.init) from it (docs/random.md); the "+noise" settings also the growth noise
# (growth.noise).
SEEDS_CSV = os.path.join(HERE, "coupled_seeds.csv")
README = os.path.join(HERE, "README.md")
SEEDS_BEGIN = "<!-- coupled_seeds: begin (written by figures/numerics/coupled_study.py --seeds / --tables) -->"
SEEDS_END = "<!-- coupled_seeds: end -->"
NOISE = {"growth.tau_sd_frac": 0.1}  # the default growth noise (docs/model.md), off in coupled_study.toml
SEED_COMMON = {"output.adjacency": "true", "run.threads": 1}  # adjacency for spots.py; CPU of one thread

_PRODUCTION = {"run.dt": 0.05, **euler_mech(0.005), "mechanics.energy_rise_tol": 1e-6, **ros2(1e-3, 0.05)}
_STATISTICS = {"run.dt": 0.05, "mechanics.integrator": "rk", "mechanics.tolerance": 1e-4, **ros2(1e-5, 0.05)}
_INDIVIDUAL = {"run.dt": 0.005, "mechanics.integrator": "rk", "mechanics.tolerance": 1e-6, **ros2(1e-6, 0.005)}
_CHI = {"turing.chi": 0.01}  # a scene with more spots (6 at t = 50 for seed 1 against 2 at chi = 0.1)
# name, label, --set overrides of coupled_study.toml, the setting of the same scene its per-seed
# differences are taken to (the "individual run" setting, the closest to the converged reference
# of the path study; None: no pairing, e.g. with growth noise, whose draws differ between run.dt)
SEED_SETTINGS = [
    ("paper", "paper's steps: run.dt 0.005, Euler mech 0.005, Euler chem 5e-4", {}, "individual"),
    ("production", "Fig 8 grow.toml: run.dt 0.05, Euler mech 0.005, energy_rise_tol 1e-6, ROS2 1e-3",
     _PRODUCTION, "individual"),
    ("production_check1e-9", "grow.toml's steps with the default energy check (1e-9)",
     {k: v for k, v in _PRODUCTION.items() if k != "mechanics.energy_rise_tol"}, "individual"),
    ("production_check1e-9_nocrossing", "the same without the reconnection at threshold crossings "
     "(reconnection.crossing = 0: at the passes only, as when the path study ran)",
     {**{k: v for k, v in _PRODUCTION.items() if k != "mechanics.energy_rise_tol"}, "reconnection.crossing": 0},
     "individual"),
    ("statistics", "'statistics' recommendation: run.dt 0.05, rk 1e-4, ROS2 1e-5", _STATISTICS, "individual"),
    ("individual", "'individual run' recommendation: run.dt 0.005, rk 1e-6, ROS2 1e-6", _INDIVIDUAL, None),
    ("tight", "check of the pair: run.dt 0.005, rk 1e-7, ROS2 1e-7",
     {**_INDIVIDUAL, "mechanics.tolerance": 1e-7, **ros2(1e-7, 0.005)}, "individual"),
    ("paper+noise", "paper's steps, growth noise on (tau_sd_frac 0.1)", dict(NOISE), None),
    ("production+noise", "grow.toml's setting, growth noise on (as grow.toml runs)", {**_PRODUCTION, **NOISE}, None),
    ("statistics+noise", "'statistics' setting, growth noise on", {**_STATISTICS, **NOISE}, None),
    ("paper@chi0.01", "chi = 0.01: paper's steps", dict(_CHI), "individual@chi0.01"),
    ("production@chi0.01", "chi = 0.01: grow.toml's setting", {**_PRODUCTION, **_CHI}, "individual@chi0.01"),
    ("statistics@chi0.01", "chi = 0.01: 'statistics' setting", {**_STATISTICS, **_CHI}, "individual@chi0.01"),
    ("individual@chi0.01", "chi = 0.01: 'individual run' setting", {**_INDIVIDUAL, **_CHI}, None),
    ("tight@chi0.01", "chi = 0.01: check of the pair, run.dt 0.005, rk 1e-7, ROS2 1e-7",
     {**_INDIVIDUAL, "mechanics.tolerance": 1e-7, **ros2(1e-7, 0.005), **_CHI}, "individual@chi0.01"),
]
SEED_COLS = ["setting", "seed", "noise", "status", "t_reached", "error", "cpu_s", "steps", "chemistry_steps",
             "cells", "spots", "fraction_above", "rhoA_max", "spot_sizes", "pair", "d_cells", "d_spots",
             "chamfer_pair"]


def seed_dir(runs_root, name, seed):
    return os.path.join(runs_root, name, "seed%d" % seed)


def seed_sets(sets, seed, t_end):
    out = {**sets, **SEED_COMMON, "run.seed": seed}
    if t_end is not None:
        out["run.t_end"] = t_end
    return out


def run_seed_jobs(binary, jobs, parallel):
    """Runs the (folder, sets) jobs, up to `parallel` at once while the 1-minute load stays below 3."""
    procs = []
    pending = list(jobs)
    while pending or procs:
        for p in [p for p in procs if p[0].poll() is not None]:
            procs.remove(p)
            finish_seed_job(*p)
        if pending and (not procs or (len(procs) < parallel and os.getloadavg()[0] < 3)):
            d, sets = pending.pop(0)
            os.makedirs(d, exist_ok=True)
            cmd = ["nice", "-n", "5", binary, "run", SCENE, "--out", d, "--overwrite", "--quiet"]
            for k, v in sets.items():
                cmd += ["--set", "%s=%s" % (k, v)]
            print(" ".join(cmd), flush=True)
            procs.append((subprocess.Popen(cmd), d, sets))
        else:
            time.sleep(0.2)


def finish_seed_job(proc, d, sets):
    if proc.returncode not in (0, 1):  # 1: the run stopped with an error, recorded in summary.json
        raise SystemExit("%s: exit code %d" % (d, proc.returncode))
    with open(os.path.join(d, "settings.json"), "w") as f:
        json.dump({k: str(v) for k, v in sets.items()}, f)


def measure_seed_run(d):
    """The row of one run folder: status, cost and, when it reached t_end, spots.py's measures."""
    with open(os.path.join(d, "summary.json")) as f:
        s = json.load(f)
    row = {"status": s["status"], "t_reached": s["t"], "error": " ".join(s.get("error", "").split())[:160],
           "cpu_s": s["cpu_s"], "steps": s["steps"], "chemistry_steps": s["chemistry_steps"]}
    if s["status"] == "ok":
        sp = spots_tool.spots(d)
        with open(os.path.join(d, "series.csv")) as f:
            t_last = float(list(csv.DictReader(f))[-1]["t"])
        if abs(t_last - s["t"]) > 1e-9:
            raise SystemExit("%s: last output at t = %g, not at the end %g" % (d, t_last, s["t"]))
        row.update({"cells": sp["cells"], "spots": sp["spots"], "fraction_above": sp["fraction_above"],
                    "rhoA_max": sp["conc_max"], "spot_sizes": ";".join(str(x) for x in sp["spot_sizes"]),
                    "output": sp["output"]})
    return row


def seeds_present(runs_root, name, sets, t_end):
    """The seeds with a finished (or stopped) run of this setting under runs_root."""
    try:
        entries = os.listdir(os.path.join(runs_root, name))
    except OSError:
        return []
    seeds = sorted(int(e[4:]) for e in entries if e.startswith("seed") and e[4:].isdigit())
    return [k for k in seeds if done_in(seed_dir(runs_root, name, k), seed_sets(sets, k, t_end))]


def measure_seeds(runs_root, t_end):
    """One row per finished run of every setting, seed by seed; differences to the pair's run of the same seed."""
    rows = []
    found = {name: seeds_present(runs_root, name, sets, t_end) for name, _, sets, _ in SEED_SETTINGS}
    measured = {(n, k): measure_seed_run(seed_dir(runs_root, n, k)) for n, ks in found.items() for k in ks}
    for seed in sorted({k for ks in found.values() for k in ks}):
        for name, _, sets, pair_name in SEED_SETTINGS:
            if (name, seed) not in measured:
                continue
            r = {"setting": name, "seed": seed, "noise": int(float(sets.get("growth.tau_sd_frac", 0)) > 0),
                 **measured[(name, seed)]}
            n = r.pop("output", None)
            pair = measured.get((pair_name, seed))
            if pair is not None and r["status"] == "ok" and pair["status"] == "ok":
                xyz, _ = read_cells(os.path.join(seed_dir(runs_root, name, seed), "cells_%04d.csv" % n))
                pxyz, _ = read_cells(os.path.join(seed_dir(runs_root, pair_name, seed), "cells_%04d.csv" % n))
                r.update({"pair": pair_name, "d_cells": r["cells"] - pair["cells"],
                          "d_spots": r["spots"] - pair["spots"], "chamfer_pair": chamfer(xyz, pxyz)})
            rows.append(r)
    return rows


def write_seeds_csv(rows, path):
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=SEED_COLS)
        w.writeheader()
        for r in rows:
            w.writerow({k: ("%.4g" % r[k] if isinstance(r.get(k), float) else r.get(k, "")) for k in SEED_COLS})
    print("wrote", path)


def seeds_table(rows):
    """The markdown written between SEEDS_BEGIN and SEEDS_END: per setting, mean ± 95 % half-width over
    seeds (stats.interval; over the runs that reached t_end) and the stopped runs; then per seed."""
    labels = {n: l for n, l, _, _ in SEED_SETTINGS}
    names = [n for n, _, _, _ in SEED_SETTINGS if any(r["setting"] == n for r in rows)]
    seeds = sorted({int(r["seed"]) for r in rows})
    t_end = "%g" % max(float(r["t_reached"]) for r in rows)
    out = ["Measured by the script: mean ± 95 %% half-width over the seeds that reached t = %s (their number "
           "in brackets; t-interval, figures/tools/stats.py); spots and the fraction of cells above ρ_sw = 0.5 "
           "by figures/tools/spots.py. Δ = this run minus the 'individual run' setting's run of the same seed "
           "and scene (paired; not for the growth-noise runs); Chamfer = symmetric mean nearest-neighbour "
           "distance of the cell centres to that run's (centre spacing ~0.9)." % t_end, "",
           "| setting | stopped | cells | spots | fraction > ρ_sw | max ρ_A | Δcells | Δspots "
           "| Chamfer to the paired run | CPU [s] |", "|---|---|---|---|---|---|---|---|---|---|"]
    for n in names:
        rs = [r for r in rows if r["setting"] == n]
        ok = [r for r in rs if r["status"] == "ok"]
        stops = [r for r in rs if r["status"] != "ok"]
        stopped = "%d/%d" % (len(stops), len(rs))
        if stops:
            stopped += " (%s)" % "; ".join("seed %s: t = %.3g" % (r["seed"], float(r["t_reached"])) for r in stops)

        def col(k):
            v = [r[k] for r in ok if r.get(k) not in (None, "", "nan")]
            return "%s (%d)" % (fmt(v), len(v)) if v else "–"
        out.append("| `%s`: %s | %s | %s | %s | %s | %s | %s | %s | %s | %s |" % (
            n, labels[n], stopped, col("cells"), col("spots"), col("fraction_above"), col("rhoA_max"),
            col("d_cells"), col("d_spots"), col("chamfer_pair"), col("cpu_s")))
    out += ["", "Per seed, cells / spots at t = %s (or where the run was stopped):" % t_end, "",
            "| setting | " + " | ".join("seed %d" % s for s in seeds) + " |", "|---|" + "---|" * len(seeds)]
    for n in names:
        cell = {int(r["seed"]): ("%s / %s" % (r["cells"], r["spots"]) if r["status"] == "ok"
                                 else "stopped t = %.3g" % float(r["t_reached"])) for r in rows if r["setting"] == n}
        out.append("| `%s` | " % n + " | ".join(cell.get(s, "") for s in seeds) + " |")
    reasons = {}
    for r in rows:
        if r["status"] != "ok":  # the message up to its first ":" after the step, e.g. "... (step 1)"
            reasons.setdefault(r["error"].split(":")[0], []).append("`%s` seed %s" % (r["setting"], r["seed"]))
    if reasons:
        out += ["", "Stopped runs, by the run's message (`summary.json` error, up to its first colon):", ""]
        out += ["- %s: %s" % (m, ", ".join(w)) for m, w in reasons.items()]
    total = sum(float(r["cpu_s"]) for r in rows)
    out += ["", "%d runs, %.0f s CPU in all (%.1f min; one thread each)." % (len(rows), total, total / 60), ""]
    return "\n".join(out)


def write_seeds_tables(csv_path, readme):
    with open(csv_path, newline="") as f:
        rows = list(csv.DictReader(f))
    write_between_markers(readme, SEEDS_BEGIN, SEEDS_END, seeds_table(rows))
    print("wrote the table into", readme)


def seeds_main(a):
    known = [n for n, _, _, _ in SEED_SETTINGS]
    if a.only and set(a.only) - set(known):
        raise SystemExit("--only: unknown setting(s) %s; --seeds knows %s"
                         % (", ".join(sorted(set(a.only) - set(known))), ", ".join(known)))
    jobs = []
    for seed in range(1, a.seeds + 1):
        for name, _, sets, _ in SEED_SETTINGS:
            if not a.only or name in a.only:
                d, full = seed_dir(a.runs_dir, name, seed), seed_sets(sets, seed, a.t_end)
                if a.rerun or not done_in(d, full):
                    jobs.append((d, full))
    run_seed_jobs(a.binary, jobs, a.jobs)
    # every finished run under runs_dir, also of settings or seeds not asked for this time
    write_seeds_csv(measure_seeds(a.runs_dir, a.t_end), a.csv)
    write_seeds_tables(a.csv, a.readme)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--binary", default=os.path.join(ROOT, "build", "turingvertex"))
    ap.add_argument("--plot-only", action="store_true")
    ap.add_argument("--rerun", action="store_true", help="run every setting even if its run folder is done")
    ap.add_argument("--only", nargs="*", help="run only these settings (names)")
    ap.add_argument("--seeds", type=int, help="the seed study: SEED_SETTINGS over seeds 1..N")
    ap.add_argument("--tables", action="store_true", help="rewrite the seed table from --csv, run nothing")
    ap.add_argument("--jobs", type=int, default=1, help="--seeds: runs at once (a second only while load < 3)")
    ap.add_argument("--t-end", type=float, help="--seeds: override run.t_end (smoke tests)")
    ap.add_argument("--runs-dir", default=os.path.join(ROOT, "runs", "coupled_seeds"))
    ap.add_argument("--csv", default=SEEDS_CSV, help="--seeds / --tables: the per-run CSV")
    ap.add_argument("--readme", default=README, help="--seeds / --tables: the markdown with the markers")
    a = ap.parse_args()
    if a.tables:
        write_seeds_tables(a.csv, a.readme)
        return
    if a.seeds is not None:
        if a.seeds < 1:
            raise SystemExit("--seeds: need N >= 1")
        seeds_main(a)
        return
    if not a.plot_only:
        for name, _, _, sets in SETTINGS:
            if a.only and name not in a.only:
                continue
            if a.rerun or not done(name, sets):
                run(a.binary, name, sets)
        if all(done(n, s) for n, _, _, s in SETTINGS):
            write_csv(measure())
            write_time_csv()
        else:
            print("not every setting has run; no CSV written")
    if os.path.exists(CSV):
        plot()


if __name__ == "__main__":
    main()

#!/usr/bin/python3
"""Cost of the figure runs (issue 13: figures/README.md's cost table, regenerated).

    /usr/bin/python3 figures/tools/costs.py            # the table in figures/README.md from the committed CSVs
    /usr/bin/python3 figures/tools/costs.py --print    # the same table on stdout only
    /usr/bin/python3 figures/tools/costs.py RUN_ROOT…  # one row per run folder below the roots (summary.json)

The default reads the per-run measures the figure scripts commit (one row per run, each with its
CPU seconds: `cpu_s` of the run's summary.json, one thread) and writes, per study, the runs (ok of
all), the CPU of all its runs, per run the median and range, and the tissue size; for the Fig 8
grid per grid point too. The wall times it states are derived, not measured: a set of runs on k
free cores takes at least max(CPU / k, the longest run). Stdlib only."""
import csv
import glob
import json
import os
import statistics
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
FIGURES = os.path.normpath(os.path.join(HERE, ".."))
sys.path.insert(0, HERE)
from tables import write_between_markers  # noqa: E402

BEGIN = "<!-- costs: begin (written by figures/tools/costs.py) -->"
END = "<!-- costs: end -->"

# (study, CSV below figures/, its CPU columns, its status column per CPU column, tissue size, what ran)
STUDIES = [
    ("Fig 3 (5 seeds × 3 scenes)", "fig3/seeds.csv", ["cpu_s"], ["status"], "cells", "chemistry only, t = 200"),
    ("Fig 4a growth (5 seeds × 3 γ)", "fig4/seeds.csv", ["cpu_s_a"], ["status_a"], "cells_4.6",
     "200 cells grown to ~5000"),
    ("Fig 4b, 4c (arrested, re-randomised)", "fig4/seeds.csv", ["cpu_s_b", "cpu_s_c"], ["status_b", "status_c"],
     "cells_4.6", "chemistry only on the grown tissue"),
    ("Fig 8a (5 seeds × 3 χ, φ 10 and 9)", "fig8/fig8a_replicates.csv", ["cpu_s"], ["status"], "cells",
     "chemistry only, γ = 100"),
    ("Fig 8 grid, patterns", "fig8/replicates.csv", ["cpu_s_pattern"], ["status"], "cells0",
     "chemistry only, t = 5000 (one per χ and seed, shared by the γ)"),
    ("Fig 8 grid, growth to ~4000 cells", "fig8/replicates.csv", ["cpu_s"], ["status"], "cells", "2000 cells grown"),
    ("Fig 8 grid, χ = 0.01 to the χ = 0.001 runs' end size", "fig8/matched/replicates.csv", ["cpu_s"], ["status"],
     "cells", "2000 cells grown (pattern as the grid's)"),
    ("Fig 8 grid, past the paper's stage", "fig8/beyond/replicates.csv", ["cpu_s"], ["status"], "cells",
     "2000 cells grown to ~6000 (pattern as the grid's)"),
    ("Fig 8 sensitivity variants", "fig8/sensitivity.csv", ["cpu_s"], ["status"], "cells", "growth runs"),
    ("coupled study over seeds", "numerics/coupled_seeds.csv", ["cpu_s"], ["status"], "cells", "coupled, t = 50"),
]


def rows_of(path):
    if not os.path.exists(path):
        return []
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def num(x):
    try:
        return float(x)
    except (TypeError, ValueError):
        return None


def fmt_s(x):
    return f"{x:,.0f}".replace(",", " ") if x >= 10 else f"{x:.1f}"


def study_rows(figures):
    out = []
    for name, rel, cpu_cols, status_cols, size_col, what in STUDIES:
        rows = rows_of(os.path.join(figures, rel))
        if "pattern" in name:  # one pattern per (chi, seed): counted once
            seen, unique = set(), []
            for r in rows:
                if (r["chi"], r["seed"]) not in seen:
                    seen.add((r["chi"], r["seed"]))
                    unique.append(r)
            rows = unique
        cpus, ok, n, sizes = [], 0, 0, []
        for r in rows:
            for c, st in zip(cpu_cols, status_cols):
                n += 1
                ok += r.get(st, "ok") == "ok" or (st == "status" and "pattern" in name)
                if (x := num(r.get(c))) is not None:
                    cpus.append(x)
            if (x := num(r.get(size_col))) is not None:
                sizes.append(int(x))
        out.append({"name": name, "csv": rel, "what": what, "runs": n, "ok": ok, "cpus": cpus, "sizes": sizes})
    return out


def grid_points(figures):
    """Per (chi, gamma) of replicates.csv: the growth runs' CPU and time to the stop size."""
    pts = {}
    for r in rows_of(os.path.join(figures, "fig8", "replicates.csv")):
        if (x := num(r.get("cpu_s"))) is not None:
            p = pts.setdefault((r["chi"], r["gamma"]),
                               {"cpu": [], "t": [], "resumed": 0, "extended": [], "continued": [], "failed": [],
                                "chem": {}})
            if r.get("integrator"):  # the chemistry setting the run's scene.toml recorded
                p["chem"][r["integrator"]] = p["chem"].get(r["integrator"], 0) + 1
            if r.get("status") != "ok":
                p["failed"].append(x)
                continue
            p["cpu"].append(x)
            if (t := num(r.get("t_stop"))) is not None:
                p["t"].append(t)
            p["resumed"] += bool(r.get("resumed_at"))
            if r.get("extended_at"):  # an ok run continued from an earlier t_end: its cpu_s is the whole run's
                p["extended"].append(r["extended_at"])
            if r.get("continued_at"):  # a failed run continued from its checkpoint: cpu_s is the whole run's
                p["continued"].append(r["continued_at"])
    return pts


def table(figures):
    lines = ["| study | per-run CSV | runs (ok / all) | tissue (cells) | CPU s, all runs | CPU s per run: median (range) |",
             "|---|---|---|---|---|---|"]
    total, longest = 0.0, 0.0
    for s in study_rows(figures):
        c = s["cpus"]
        if not s["runs"]:
            lines.append(f"| {s['name']} | `{s['csv']}` | none yet | | | |")
            continue
        size = (f"{min(s['sizes'])}–{max(s['sizes'])}" if s["sizes"] and min(s["sizes"]) != max(s["sizes"])
                else (str(s["sizes"][0]) if s["sizes"] else ""))
        med = f"{fmt_s(statistics.median(c))} ({fmt_s(min(c))}–{fmt_s(max(c))})" if c else ""
        lines.append(f"| {s['name']}: {s['what']} | `{s['csv']}` | {s['ok']} / {s['runs']} | {size} | "
                     f"{fmt_s(sum(c)) if c else ''} | {med} |")
        total += sum(c)
        longest = max([longest] + c)
    lines.append("")
    lines.append(f"All runs: **{fmt_s(total)} s CPU** ({total / 3600:.1f} h); on this machine's 2 cores at least "
                 f"{max(total / 2, longest) / 3600:.1f} h wall, the longest single run {fmt_s(longest)} s.")
    pts = grid_points(figures)
    if pts:
        lines += ["", "Fig 8 grid, growth runs per grid point (2000 → ~4000 cells, `grow.toml`):", "",
                  "| χ | γ | runs | CPU s per run: mean (range) | t at the stop | notes |", "|---|---|---|---|---|---|"]
        for (chi, gamma), p in sorted(pts.items(), key=lambda kv: (float(kv[0][0]), float(kv[0][1]))):
            c = p["cpu"]
            ts = f"{min(p['t']):g}–{max(p['t']):g}" if p["t"] else ""
            failed = " ".join(fmt_s(x) for x in p["failed"])
            notes = ", ".join(x for x in (f"{len(p['failed'])} stopped by a guard (CPU {failed} s, not in the mean)"
                                          if p["failed"] else "",
                                          f"{p['resumed']} resumed (CPU of the parts before a restart counted only where recorded)"
                                          if p["resumed"] else "",
                                          f"{len(p['extended'])} extended from t = {', '.join(sorted(set(p['extended'])))}"
                                          if p["extended"] else "",
                                          f"{len(p['continued'])} continued after a failure from t = "
                                          f"{', '.join(sorted(set(p['continued'])))}" if p["continued"] else "",
                                          "chemistry " + ", ".join(f"{k} ×{n}" for k, n in sorted(p["chem"].items()))
                                          if len(p.get("chem", {})) > 1 else "") if x)
            cpu = f"{fmt_s(statistics.fmean(c))} ({fmt_s(min(c))}–{fmt_s(max(c))})" if c else ""
            lines.append(f"| {chi} | {gamma} | {len(c)} ok | {cpu} | {ts} | {notes} |")
        done = {k for k in pts}
        missing = [f"χ {c}, γ {g}" for c in ("0.001", "0.01", "0.1") for g in ("0.01", "1", "100")
                   if (c, g) not in done]
        if missing:
            lines.append("")
            lines.append("Not in replicates.csv yet: " + "; ".join(missing) + ".")
        runs = [x for p in pts.values() for x in p["cpu"]] or [0.0]
        lines.append("")
        pats = [x for r in rows_of(os.path.join(figures, "fig8", "replicates.csv"))
                if (x := num(r.get("cpu_s_pattern"))) is not None] or [0.0]
        lines.append(f"On a cluster with one run per core the grid's wall time is its longest pattern and its "
                     f"longest growth run: {fmt_s(max(pats) + max(runs))} s"
                     f"{' so far (of the runs above)' if missing else ''}; on this machine's 2 cores, at least "
                     f"{fmt_s(sum(runs) / 2)} s for the growth runs.")
    return "\n".join(lines) + "\n"


def per_run(roots):
    print("| run | cells (start → end) | model time | coupling steps | chemistry steps | CPU s | wall s | peak MB |")
    print("|---|---|---|---|---|---|---|---|")
    for root in roots:
        for s in sorted(glob.glob(os.path.join(root, "**", "summary.json"), recursive=True)):
            d = os.path.dirname(s)
            with open(s) as f:
                j = json.load(f)
            if j.get("status") != "ok":
                continue
            try:
                c0 = rows_of(os.path.join(d, "series.csv"))[0]["cells"]
            except (IndexError, KeyError):
                c0 = "?"
            peak = j.get("peak_rss_mb")
            print(f"| {os.path.relpath(d)} | {c0} → {j['cells']} | {j['t']:g} | {j['steps']} | "
                  f"{j.get('chemistry_steps', '')} | {j.get('cpu_s', float('nan')):.0f} | {j['wall_s']:.0f} | "
                  f"{'' if peak is None else f'{peak:.0f}'} |")


def main():
    args = sys.argv[1:]
    if args and args[0] not in ("--print",):
        return per_run(args)
    text = table(FIGURES)
    if args == ["--print"]:
        print(text, end="")
    else:
        write_between_markers(os.path.join(FIGURES, "README.md"), BEGIN, END, text)


if __name__ == "__main__":
    main()

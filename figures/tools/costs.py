#!/usr/bin/python3
"""Cost table of the figure runs: one markdown row per run folder below the given roots, from
its summary.json (cells, steps, chemistry steps, CPU s, wall s, peak memory) and series.csv
(cells at the start). usage: costs.py RUN_ROOT... (e.g. runs/fig4 runs/fig8)"""
import csv, glob, json, os, sys

print("| run | cells (start → end) | model time | coupling steps | chemistry steps | CPU s | wall s | peak MB |")
print("|---|---|---|---|---|---|---|---|")
for root in sys.argv[1:]:
    for s in sorted(glob.glob(os.path.join(root, "**", "summary.json"), recursive=True)):
        d = os.path.dirname(s)
        j = json.load(open(s))
        if j.get("status") != "ok":
            continue
        try:
            rows = list(csv.DictReader(open(os.path.join(d, "series.csv"))))
            c0 = rows[0]["cells"]
        except (OSError, IndexError, KeyError):
            c0 = "?"
        peak = j.get("peak_rss_mb")
        name, parent = os.path.basename(d), os.path.dirname(d)
        if peak is None:  # older runs: the driver's /usr/bin/time log or the sweep table
            for line in open(os.path.join(parent, "times.log")) if os.path.exists(os.path.join(parent, "times.log")) else []:
                if line.startswith(name + ":") and "KiB peak" in line:
                    peak = float(line.split("CPU,")[1].split("KiB")[0]) / 1024
            sw = os.path.join(parent, "sweep.csv")
            if peak is None and os.path.exists(sw):
                for r in csv.DictReader(open(sw)):
                    if r["name"] == name and r.get("peak_rss_mb"):
                        peak = float(r["peak_rss_mb"])
        print(f"| {os.path.relpath(d)} | {c0} → {j['cells']} | {j['t']:g} | {j['steps']} | {j.get('chemistry_steps', '')} | "
              f"{j.get('cpu_s', float('nan')):.0f} | {j['wall_s']:.0f} | {'' if peak is None else f'{peak:.0f}'} |")

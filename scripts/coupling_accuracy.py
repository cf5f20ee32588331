#!/usr/bin/python3
"""The accuracy of whole coupled runs against a finer coupling, from scripts/bench_integrators.py
output folders (one per tissue state; each holds its reference row "*_ref" and the other rows).

Per state and row: CPU s, chemistry steps, and the distribution over cells of
max over species |rho - rho_ref| at the end (median, 90th and 99th percentile, max), plus the
number of cells above 0.1. The max is often one pair of sister cells that swapped which of them
holds a spot (a symmetric choice decided by round-off), so the percentiles are the measure of
the discretisation. Over a window with divisions a coarser coupling divides some cells at other
steps (and so gives the daughters other ids): the cells are compared over the ids both runs
have, and the last column counts those only one of them has.

    scripts/coupling_accuracy.py DIR... > table.md
"""
import json
import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from bench_linear_tolerance import last_cells  # noqa: E402


def distribution(ref, cells):
    common = ref.keys() & cells.keys()
    d = sorted(max(abs(float(cells[i][k]) - float(ref[i][k])) for k in ("conc_A", "conc_I")) for i in common)
    n = len(d)
    return d[n // 2], d[int(0.9 * n)], d[int(0.99 * n)], d[-1], sum(x > 0.1 for x in d), len(ref.keys() ^ cells.keys())


def label(folder):
    # bench_integrators.py's folder names: integrator_tol[_linX][_key-value...]
    parts = folder.split("_")
    out = f"{parts[0]} {parts[1]}"
    for p in parts[2:]:
        if p == "ref":
            continue
        out += ", " + (p.replace("lin", "linear_tolerance ", 1) if p.startswith("lin") else p.replace("-", "=", 1))
    return out


def main():
    dirs = [pathlib.Path(a) for a in sys.argv[1:]]
    if not dirs:
        raise SystemExit(__doc__)
    lines = [f"Written by `scripts/coupling_accuracy.py {' '.join(sys.argv[1:])}`.", "",
             "|Δρ| per cell: max over species at the end against the reference row (first line of each state).", "",
             "| state | cells | run | CPU s | chemistry steps | median | p90 | p99 | max | cells > 0.1 | ids not in both |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for d in dirs:
        folders = sorted(p for p in d.iterdir() if p.is_dir())
        refs = [p for p in folders if p.name.endswith("_ref")]
        if len(refs) != 1:
            raise SystemExit(f"{d}: expected one *_ref folder, found {len(refs)}")
        ref = last_cells(refs[0])
        for p in refs + [p for p in folders if p not in refs]:
            s = json.loads((p / "summary.json").read_text())
            st = distribution(ref, last_cells(p))
            cols = [f"{x:.2g}" for x in st[:4]] + [str(st[4]), str(st[5])]
            lines.append(f"| {d.name} | {s['cells']} | {label(p.name)}{' (reference)' if p in refs else ''} | "
                         f"{s['cpu_s']:.2f} | {s['chemistry_steps']} | " + " | ".join(cols) + " |")
    sys.stdout.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()

#!/usr/bin/python3
"""One table from several scripts/bench_integrators.py tables: per state (file), the BiCGSTAB
iterations and the error of the chosen rows, and each row's ratios to the first chosen row.

    scripts/integrators_summary.py --rows "ros34pw2 1e-5,rodas4 1e-4,rodas4 1e-5" \
        docs/measured/integrators_*.md > docs/measured/integrators_summary.md
"""
import argparse
import pathlib
import sys


def rows_of(path):
    out = {}
    for line in pathlib.Path(path).read_text().splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) != 6 or not cells[2].isdigit():
            continue
        out[cells[0]] = (int(cells[2]), float(cells[5]) if cells[5] not in ("cells differ",) else None)
    return out


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--rows", required=True, help="row names, comma-separated; the first is the base of the ratios")
    p.add_argument("files", nargs="+")
    args = p.parse_args()
    names = args.rows.split(",")
    head = "| state | " + " | ".join(f"{n}: its, error" for n in names) + " | " + \
        " | ".join(f"{n} / {names[0]}: its, error" for n in names[1:]) + " |"
    lines = [f"Written by `scripts/integrators_summary.py {' '.join(sys.argv[1:])}`.", "", head,
             "|" + "---|" * (1 + 2 * len(names) - 1)]
    for f in args.files:
        r = rows_of(f)
        missing = [n for n in names if n not in r]
        if missing:
            raise SystemExit(f"{f}: no row {missing}")
        base_its, base_err = r[names[0]]
        cols = [f"{r[n][0]}, {r[n][1]:.2g}" if r[n][1] is not None else f"{r[n][0]}, cells differ" for n in names]
        ratios = []
        for n in names[1:]:
            its, err = r[n]
            er = f"{err / base_err:.2f}" if err is not None and base_err else "-"
            ratios.append(f"{its / base_its:.2f}, {er}")
        lines.append(f"| {pathlib.Path(f).stem} | " + " | ".join(cols) + " | " + " | ".join(ratios) + " |")
    sys.stdout.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()

#!/usr/bin/python3
"""Work-precision of the adaptive Rosenbrock integrators (turing.integrator, step_tolerance).

Continues one run folder (a Fig 8 growth run: its scene.toml and a checkpoint) for --duration
with each (integrator, step_tolerance) row and a reference row, then writes a table: chemistry
steps, BiCGSTAB iterations, factorisations, CPU s, and the largest |rho - rho_ref| over cells and
species at the end against the reference. Rows are matched by cell id; runs whose cells differ
(over a long window a division can go either way) are reported, not compared. The runs are those
of scripts/bench_linear_tolerance.py (the same continuation and the same columns).

    scripts/bench_integrators.py --bin build/turingvertex --run FOLDER --checkpoint FILE \
        --duration 0.5 --out DIR       # -> DIR/integrators.md (+ one run folder per row)

A row "integrator:step_tolerance:linear_tolerance" sets the stage solve tolerance too, and
"+key=value" suffixes any other scene keys (e.g. "rodas4:1e-4+turing.geometry=linear", or a
reference "ros34pw2:1e-8+run.dt=0.005"); --pairs 1:2 adds the largest difference between two rows
(e.g. a default against an explicit tolerance).
"""
import argparse
import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from bench_linear_tolerance import add_continuation_args, header, max_diff, run, table_rows  # noqa: E402


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_continuation_args(p, 0.5)
    p.add_argument("--rows", default="ros34pw2:5e-5,ros34pw2:1e-5,ros34pw2:1e-6,rodas4:1e-4,rodas4:3e-5,rodas4:1e-5,rodas4:1e-6",
                   help="integrator:step_tolerance[:linear_tolerance], comma-separated (no third field: "
                        "the default stage solve tolerance)")
    p.add_argument("--reference", default="ros34pw2:1e-8",
                   help="integrator:step_tolerance of the reference (its stage solves to 1e-12)")
    p.add_argument("--pairs", default="",
                   help="row numbers i:j (1-based, comma-separated): also print max |Δρ| between rows i and j")
    p.add_argument("--out", type=pathlib.Path, required=True)
    args = p.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)

    def row(spec, extra=()):
        spec, *keys = spec.split("+")
        integ, tol, *lin = spec.split(":")
        sets = [f"turing.integrator={integ}", f"turing.step_tolerance={tol}", *extra]
        name, label = f"{integ}_{tol}", f"{integ} {tol}"
        if lin:
            sets.append(f"turing.linear_tolerance={lin[0]}")
            name, label = name + f"_lin{lin[0]}", label + f", linear_tolerance {lin[0]}"
        for k in keys:
            sets.append(k)
            name, label = name + "_" + k.replace("=", "-"), label + f", {k}"
        return (label, *run(args, name + ("_ref" if extra else ""), sets))

    ref = row(args.reference, ["turing.linear_tolerance=1e-12"])
    rows = [row(spec) for spec in args.rows.split(",")]
    lines = [*header(args, "bench_integrators.py"),
             f"max |Δρ|: over cells and species at the end, against {ref[0]} (stage solves to 1e-12).", "",
             *table_rows([ref] + rows, ref[2])]
    if args.pairs:
        lines += ["", "Between rows (1 = the first row after the reference):", ""]
        for pair in args.pairs.split(","):
            i, j = (int(x) for x in pair.split(":"))
            d = max_diff(rows[i - 1][2], rows[j - 1][2])
            lines.append(f"- {rows[i - 1][0]} vs {rows[j - 1][0]}: max |Δρ| = "
                         f"{'cells differ' if d is None else f'{d:.2g}'}")
    text = "\n".join(lines) + "\n"
    (args.out / "integrators.md").write_text(text)
    sys.stdout.write(text)


if __name__ == "__main__":
    main()

#!/usr/bin/python3
"""Work-precision of the Rosenbrock stage solves' tolerance (turing.linear_tolerance).

Continues one run folder (a Fig 8 growth run: its scene.toml and a checkpoint) for --duration
with each linear tolerance eta, and once with a smaller step_tolerance (the integrator's own
error scale), then writes a table: chemistry steps, BiCGSTAB iterations, factorisations, CPU s,
and the largest |rho - rho_ref| over cells and species at the end against the tightest eta.
Rows are matched by cell id; runs whose cells differ are reported, not compared.

    scripts/bench_linear_tolerance.py --bin build/turingvertex --run FOLDER --checkpoint FILE \
        --duration 5 --out DIR        # -> DIR/linear_tolerance.md (+ one run folder per row)
"""
import argparse
import csv
import json
import pathlib
import subprocess
import sys


def last_cells(folder):
    files = sorted(folder.glob("cells_*.csv"))
    if not files:
        raise SystemExit(f"{folder}: no cells_*.csv (did the run fail? see its summary.json)")
    with open(files[-1]) as f:
        return {r["id"]: r for r in csv.DictReader(f)}


def run(args, name, sets):
    out = args.out / name
    ck = str(pathlib.Path(args.checkpoint).resolve())
    t0 = checkpoint_time(args, ck)
    cmd = [args.bin, "run", str(args.run / "scene.toml"), "--set", "tissue.kind=checkpoint",
           "--set", f"tissue.path={ck}", "--set", "tissue.restart=continue",
           "--set", f"run.t_end={t0 + args.duration!r}", "--set", "run.stop_cells=0",
           "--set", f"run.threads={args.threads}", "--out", str(out)]
    for s in sets:
        cmd += ["--set", s]
    if not (out / "summary.json").exists():
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    summary = json.loads((out / "summary.json").read_text())
    if summary.get("status") != "ok":
        raise SystemExit(f"{out}: status {summary.get('status')}: {summary.get('error')}")
    return summary, last_cells(out)


def checkpoint_time(args, path):
    # the run's last checkpoint: its summary.json gives t; any other: --t0
    if args.t0 is not None:
        return args.t0
    summary = json.loads((args.run / "summary.json").read_text())
    last = summary.get("last_checkpoint") or ""
    if pathlib.Path(last).name != pathlib.Path(path).name:
        raise SystemExit(f"{path} is not {args.run}'s last checkpoint ({last or 'none'}): give its time with --t0")
    return float(summary["t"])


def max_diff(a, b):
    if a.keys() != b.keys():
        return None
    return max(abs(float(a[i][k]) - float(b[i][k])) for i in a for k in ("conc_A", "conc_I"))


def table_rows(rows, ref_cells):
    """The table's header and one line per (name, summary, cells) row, max |Δρ| against ref_cells."""
    lines = ["| run | chemistry steps / rejected | BiCGSTAB its | factorisations | CPU s | max |Δρ| |",
             "|---|---|---|---|---|---|"]
    for name, s, cells in rows:
        d = max_diff(ref_cells, cells)
        lines.append(f"| {name} | {s['chemistry_steps']} / {s['chemistry_rejected']} | "
                     f"{s['chemistry_solver_iterations']} | {s['chemistry_factorizations']} | "
                     f"{s['cpu_s']:.2f} | {'cells differ' if d is None else f'{d:.2g}'} |")
    return lines


def add_continuation_args(p, duration):
    """The options run() reads: the binary, the run folder and its checkpoint, the window, threads."""
    p.add_argument("--bin", default="build/turingvertex")
    p.add_argument("--run", type=pathlib.Path, required=True, help="run folder (its scene.toml)")
    p.add_argument("--checkpoint", required=True)
    p.add_argument("--t0", type=float, default=None, help="the checkpoint's time (default: the run's last)")
    p.add_argument("--duration", type=float, default=duration)
    p.add_argument("--threads", type=int, default=1)


def header(args, script):
    """A table's first lines: the command that wrote it, the binary's version, the continuation."""
    version = subprocess.run([args.bin, "--version"], capture_output=True, text=True).stdout.strip()
    return [f"Written by `scripts/{script} {' '.join(sys.argv[1:])}` ({version}).", "",
            f"Continued from `{args.checkpoint}` for t = {args.duration:g} ({args.threads} thread(s));"]


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_continuation_args(p, 5.0)
    p.add_argument("--etas", default="1e-12,1e-10,1e-9,1e-8,1e-7,1e-6")
    p.add_argument("--other-step", default="", help="also a row with this step_tolerance at the tightest eta (the integrator's own error scale)")
    p.add_argument("--out", type=pathlib.Path, required=True)
    args = p.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    etas = [float(e) for e in args.etas.split(",")]
    rows = []
    for e in etas:
        rows.append((f"linear_tolerance {e:g}", *run(args, f"eta_{e:g}", [f"turing.linear_tolerance={e!r}"])))
    rows.append(("linear_tolerance 0 (default)", *run(args, "eta_default", ["turing.linear_tolerance=0"])))
    if args.other_step:
        rows.append((f"step_tolerance {args.other_step}, linear_tolerance {etas[0]:g}",
                     *run(args, f"step_{args.other_step}",
                          [f"turing.step_tolerance={args.other_step}", f"turing.linear_tolerance={etas[0]!r}"])))
    ref = rows[0][2]
    lines = [*header(args, "bench_linear_tolerance.py"),
             "max |Δρ|: over cells and species at the end, against the first row.", "",
             *table_rows(rows, ref)]
    text = "\n".join(lines) + "\n"
    (args.out / "linear_tolerance.md").write_text(text)
    sys.stdout.write(text)


if __name__ == "__main__":
    main()

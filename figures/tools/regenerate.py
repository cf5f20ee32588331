"""Every generated table of figures/ again, from the committed per-run measures only (no runs, no binary):
each figure script's table mode in turn, then the cost table and the per-figure verdicts.

    /usr/bin/python3 figures/tools/regenerate.py            # rewrites the tables in place
    /usr/bin/python3 figures/tools/regenerate.py --check    # rewrites them, then fails (exit 1) naming the
                                                            # files that git shows changed
Stdlib plus matplotlib (the scripts redraw their PNGs from the same CSVs). The test
`Figures.TablesRegenerate` runs it on a copy of figures/ and requires every .md and .csv file unchanged.
"""
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
FIG = os.path.dirname(HERE)
PY = sys.executable
# (script relative to figures/, its arguments): each rewrites its tables from the CSVs beside it.
STEPS = [("fig3/seeds.py", ["--tables"]), ("fig4/seeds.py", ["--tables"]), ("fig8/fig8a.py", ["--tables"]),
         ("fig8/grid.py", ["--tables"]), ("fig9/plot.py", ["{fig}/fig9"]),
         ("numerics/coupled_study.py", ["--tables"]), ("numerics/pattern_tolerance.py", ["--tables"]),
         ("numerics/chem_settings.py", ["--tables"]), ("numerics/plot_chemistry.py", ["{fig}/numerics", "--tables"]),
         ("tools/costs.py", []), ("tools/verdicts.py", ["{fig}"])]


def main():
    check = "--check" in sys.argv[1:]
    for script, args in STEPS:
        cmd = [PY, os.path.join(FIG, script)] + [a.format(fig=FIG) for a in args]
        r = subprocess.run(cmd, cwd=os.path.dirname(FIG), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        if r.returncode != 0:
            sys.exit(f"error: {script} {' '.join(args)} failed (exit {r.returncode}):\n{r.stderr.strip()}")
        print(f"ok  {script}", file=sys.stderr)
    if check:
        r = subprocess.run(["git", "status", "--porcelain", "--", "."], cwd=FIG, capture_output=True, text=True)
        changed = [line[3:] for line in r.stdout.splitlines() if line[3:].endswith((".md", ".csv"))]
        if changed:
            sys.exit("error: tables differ from the committed ones after regenerating: " + ", ".join(changed))


if __name__ == "__main__":
    main()

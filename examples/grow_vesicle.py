"""Grows a small vesicle (activator-dependent growth, Okuda et al. 2018 Fig 5 at small scale),
counts its activator spots over time, plots them with matplotlib and renders frames.

usage (from the repository root, after scripts/setup.sh):
    PYTHONPATH=build/python /usr/bin/python3 examples/grow_vesicle.py [OUT_DIR] [--t-end T]

Writes OUT_DIR (default runs/grow_vesicle_py): the run folder (series.csv, cells_NNNN.csv,
summary.json, ...), spots.png (spots and cells against time) and frame_t*.png. The same scene
run by `turingvertex run` gives the same numbers bit for bit. About 3 s on one core.
"""

import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import turingvertex as tv  # noqa: E402

# A 100-cell vesicle, every module on: mechanics, Gierer-Meinhardt chemistry, growth driven by the
# activator, division and reconnection (keys and defaults: docs/model.md).
SCENE = {
    "run": {"name": "grow_vesicle", "t_end": 8.0, "seed": 1, "dt": 0.05},
    "tissue": {"kind": "vesicle", "cells": 100},
    "mechanics": {},
    "turing": {"integrator": "ros2"},
    "growth": {"mode": "activator", "tau_cycle": 12.0},
    "division": {},
    "reconnection": {},
    "output": {"every": 1.0, "vtu": False},
}


def main(out, t_end=8.0):
    SCENE["run"]["t_end"] = t_end
    frames = []
    with tv.Simulation(SCENE, out=out, overwrite=True) as sim:
        for t in (0.0, t_end / 2, t_end):  # three frames
            sim.advance(t)
            # one colour range for every frame, so that the frames can be compared
            frames.append((sim.time, tv.render(sim, color="activator", range=(0, 3), size=(480, 360))))
            print(f"t = {sim.time:5.2f}: {sim.tissue().num_cells} cells")
    run = tv.load_run(out)
    s = run.series
    print(s[["t", "cells", "spots", "divisions", "conc_A_max"]].to_string(index=False))
    print(f"status: {run.summary['status']}, {run.summary['steps']} steps, cpu {run.summary['cpu_s']:.2f} s")

    fig, ax = plt.subplots(figsize=(5, 3.2))
    ax.plot(s.t, s.spots, "o-", label="activator spots")
    ax.set_xlabel("t")
    ax.set_ylabel("spots")
    ax2 = ax.twinx()
    ax2.plot(s.t, s.cells, "s--", color="grey", label="cells")
    ax2.set_ylabel("cells")
    fig.legend(loc="upper left")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "spots.png"), dpi=120)
    for t, img in frames:
        tv.write_image(os.path.join(out, f"frame_t{t:04.1f}.png"), img)
    print(f"wrote {out}/spots.png and {len(frames)} frames")


if __name__ == "__main__":
    import argparse

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("out", nargs="?", default=os.path.join("runs", "grow_vesicle_py"), help="run folder")
    ap.add_argument("--t-end", type=float, default=8.0, help="model time to grow to (default 8)")
    a = ap.parse_args()
    main(a.out, a.t_end)

#!/usr/bin/python3
"""Fig 6's mechanism: tips per protrusion over time, and the heads that split. Stdlib only.

The protrusions of each state come from `turingvertex analyze --json` (figures/README.md: a
protrusion's tips are the peaks that share its stalk; its axis is the direction from the base
sphere's centre to its highest peak): of every checkpoint of a run folder, in order, or of the
tissue files given, in the order given. Between consecutive states k -> k+1 each protrusion at
k+1 is assigned to the protrusion at k whose axis is nearest in angle, within a gate (default: the
median angle from a protrusion at k to its nearest other one, pi when there is one; --gate sets
it in radians); those assigned to P are P's children. Per step and in total:
  - head_splits: tips gained, summed over the protrusions at k: max(0, tips of P's children
    - tips of P) (a head that splits into two peaks on one stalk, or into two protrusions, gains 1);
  - separations: protrusions becoming several, summed max(0, children - 1);
  - sprouted: protrusions at k+1 with no protrusion at k within the gate.
Per state: protrusions, their tips (mean, max) and the branched ones (>= 2 tips).

usage: tips.py [--bin build/turingvertex] [--gate RAD] RUN_DIR | FILE...   prints JSON
"""
import argparse
import json
import math
import os
import statistics
import subprocess

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))


def analyze_run(binary, *inputs):
    """`analyze --json` of a run folder (every checkpoint) or of tissue files: one dict per state."""
    out = subprocess.run([binary, "analyze", "--json", *inputs], check=True, capture_output=True, text=True)
    return json.loads(out.stdout)


def angle(a, b):
    dot = sum(x * y for x, y in zip(a, b)) / (math.hypot(*a) * math.hypot(*b))
    return math.acos(max(-1.0, min(1.0, dot)))


def default_gate(axes):
    if len(axes) < 2:
        return math.pi
    return statistics.median(min(angle(p, q) for j, q in enumerate(axes) if j != i) for i, p in enumerate(axes))


def track(states, gate=None):
    per_state, steps = [], []
    totals = {"head_splits": 0, "separations": 0, "sprouted": 0}
    prev = None
    for s in states:
        ps = s.get("protrusions") or []
        tips = [p["tips"] for p in ps]
        per_state.append({"file": s["file"], "t": s["t"], "cells": s["cells"], "protrusions": len(ps),
                          "tips_mean": statistics.fmean(tips) if tips else 0.0, "tips_max": max(tips, default=0),
                          "branched": sum(t >= 2 for t in tips)})
        if prev is not None:
            axes0 = [p["axis"] for p in prev]
            g = gate if gate is not None else default_gate(axes0)
            children = [[] for _ in prev]
            sprouted = 0
            for p in ps:
                if not prev:
                    sprouted += 1
                    continue
                d, i = min((angle(p["axis"], a), i) for i, a in enumerate(axes0))
                if d <= g:
                    children[i].append(p)
                else:
                    sprouted += 1
            step = {"to": s["file"], "t": s["t"], "gate": g,
                    "head_splits": sum(max(0, sum(c["tips"] for c in ch) - p0["tips"])
                                       for p0, ch in zip(prev, children) if ch),
                    "separations": sum(max(0, len(ch) - 1) for ch in children), "sprouted": sprouted}
            for k in totals:
                totals[k] += step[k]
            steps.append(step)
        prev = ps
    return {**totals, "tips_max": max((x["tips_max"] for x in per_state), default=0), "states": per_state,
            "steps": steps}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("inputs", nargs="+")
    ap.add_argument("--bin", default=os.path.join(ROOT, "build", "turingvertex"))
    ap.add_argument("--gate", type=float, default=None)
    a = ap.parse_args()
    print(json.dumps(track(analyze_run(a.bin, *a.inputs), a.gate), indent=1))


if __name__ == "__main__":
    main()

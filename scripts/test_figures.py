#!/usr/bin/python3
"""Tests for the figure tools of issue 13:
  - figures/tools/track_spots.py (Fig 7: activator domains tracked between outputs) on synthetic
    run folders: a spot moving at a known speed over a static sheet, a spot carried by a moving
    tissue (speed over the tissue 0, through a division), and both at once;
  - figures/tools/tips.py (Fig 6: heads that split) on synthetic shapes: a builder vesicle whose
    vertices are moved by Gaussian bumps as tests/synthetic_shapes.h does (a round bump, then a
    stalk with two peaks, then two separate bumps), measured by `turingvertex analyze`;
  - figures/numerics/coupled_study.py's seed study: --tables on a hand-made CSV (means, t-intervals,
    stopped runs), and a smoke run of --seeds (two settings, one seed, t = 0.2) that a second call
    does not rerun;
  - figures/fig8/grid.py, a smoke run: a 150-cell vesicle's pattern (t = 500), growth at one chi
    and gamma to 162 cells (run.stop_cells), the row it writes, that a second call runs nothing,
    and the tables it writes between the markers of copies of the results.md files; then a
    sensitivity variant (--variant hill8 --set growth.hill=8) from the same pattern: its row in
    sensitivity.csv, replicates.csv untouched, its table; --list of a phi variant (its own pattern);
  - grid.py's sensitivity table on hand-made rows (class changed in k of n seeds, seeds not
    compared) and how --set values are routed to the two phases or refused.
The smoke runs and tips need the binary (--bin PATH or $TV_BINARY); without it they are skipped.

run: /usr/bin/python3 scripts/test_figures.py --bin build/turingvertex -v   (~6 s CPU)
"""
import argparse
import contextlib
import csv
import json
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
import importlib.util
import io
import time
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, ".."))
sys.path.insert(0, os.path.join(ROOT, "figures", "tools"))
import costs  # noqa: E402
import runs  # noqa: E402
import tips  # noqa: E402
import track_spots  # noqa: E402

_spec = importlib.util.spec_from_file_location("grid", os.path.join(ROOT, "figures", "fig8", "grid.py"))
grid = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(grid)

BINARY = os.environ.get("TV_BINARY", "")
if "--bin" in sys.argv:  # before the classes: their skip decorators read it
    _i = sys.argv.index("--bin")
    BINARY = os.path.abspath(sys.argv[_i + 1])
    del sys.argv[_i:_i + 2]


def write_run(folder, frames):
    """A fake run folder: frames = [(t, {id: (parent, (x, y, z), conc)}, [(a, b), ...])]."""
    os.makedirs(folder, exist_ok=True)
    with open(os.path.join(folder, "series.csv"), "w") as f:
        f.write("t,cells\n")
        for t, cells, _ in frames:
            f.write(f"{t},{len(cells)}\n")
    for n, (_, cells, adj) in enumerate(frames):
        with open(os.path.join(folder, f"cells_{n:04d}.csv"), "w") as f:
            f.write("id,parent,cx,cy,cz,conc_A\n")
            for i, (parent, (x, y, z), c) in cells.items():
                f.write(f"{i},{parent},{x!r},{y!r},{z!r},{c!r}\n")
        with open(os.path.join(folder, f"adjacency_{n:04d}.csv"), "w") as f:
            f.write("cell_a,cell_b,shared_area\n")
            for a, b in adj:
                f.write(f"{a},{b},1\n")


W = 30  # a W x W square sheet of cells at integer points (one cell length apart), 4-neighbours


def grid_adjacency():
    adj = []
    for i in range(W):
        for j in range(W):
            if i + 1 < W:
                adj.append((i * W + j, (i + 1) * W + j))
            if j + 1 < W:
                adj.append((i * W + j, i * W + j + 1))
    return adj


def disc(x, y, centres, r=3.0):
    return 2.0 if any(math.hypot(x - cx, y - cy) <= r for cx, cy in centres) else 0.1


class TrackSpots(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="tv_test_track_")

    def tearDown(self):
        shutil.rmtree(self.tmp)

    def pair_near(self, step, x, y):
        """The matched pair of a step whose start lies nearest to (x, y)."""
        return min(step["pairs"], key=lambda p: math.hypot(p["from"][0] - x, p["from"][1] - y))

    def test_spot_moving_over_a_static_sheet(self):
        # one spot moving +x at v = 0.5 L/T (one lattice unit per output, dt = 2: its lattice disc is
        # the same set of cells shifted, so the centroid moves exactly 1), one spot at rest
        v, dt = 0.5, 2.0
        frames = []
        for n in range(8):
            cells = {i * W + j: (-1, (float(i), float(j), 0.0), disc(i, j, [(5 + v * dt * n, 8), (20, 20)]))
                     for i in range(W) for j in range(W)}
            frames.append((dt * n, cells, grid_adjacency()))
        write_run(self.tmp, frames)
        r = track_spots.track(self.tmp)
        self.assertEqual(r["outputs"], 8)
        self.assertEqual(r["matched_fraction"], 1.0)
        for n, step in enumerate(r["steps"]):
            self.assertEqual(step["matched"], 2)
            moving = self.pair_near(step, 5 + v * dt * n, 8)
            self.assertAlmostEqual(moving["speed_raw"], v, places=12)
            self.assertAlmostEqual(moving["speed_tissue"], v, places=12)  # the cells stand still
            rest = self.pair_near(step, 20, 20)
            self.assertAlmostEqual(rest["speed_tissue"], 0.0, places=12)

    def test_off_lattice_speed_within_the_discretisation(self):
        # v = 0.37 L/T, dt = 5: the lattice disc's centroid lies within 0.27 of its centre (radius 3,
        # ~29 cells; 0.263 the largest over 1000 offsets scanned), so each pair's speed is within
        # 2 x 0.27 / dt = 0.108 of v, and their mean (the displacements all point +x and add up)
        # within 2 x 0.27 / (9 dt) = 0.012
        v, dt = 0.37, 5.0
        frames = [(dt * n, {i * W + j: (-1, (float(i), float(j), 0.0), disc(i, j, [(4 + v * dt * n, 15)]))
                            for i in range(W) for j in range(W)}, grid_adjacency()) for n in range(10)]
        write_run(self.tmp, frames)
        r = track_spots.track(self.tmp, gate=4.0)
        self.assertEqual(r["pairs"], 9)
        for step in r["steps"]:
            self.assertLess(abs(step["pairs"][0]["speed_tissue"] - v), 0.108)
        self.assertLess(abs(r["speed_tissue_mean"] - v), 0.012)

    def test_spot_carried_by_the_tissue_and_through_a_division(self):
        # the tissue moves +x at u = 0.3 L/T with the spot on the same cells: raw speed u, speed over
        # the tissue 0; at output 2 a spot cell divides (two new ids, parent the old one; the mother's id is gone)
        u, dt = 0.3, 1.0
        on = {i * W + j for i in range(W) for j in range(W) if math.hypot(i - 10, j - 10) <= 3}
        mother = 10 * W + 10
        frames = []
        for n in range(5):
            cells = {}
            for i in range(W):
                for j in range(W):
                    k = i * W + j
                    pos = (i + u * dt * n, float(j), 0.0)
                    c = 2.0 if k in on else 0.1
                    if k == mother and n >= 2:  # daughters at the mother's place, +-0.25 in y
                        cells[5000] = (k, (pos[0], j - 0.25, 0.0), c)
                        cells[5001] = (k, (pos[0], j + 0.25, 0.0), c)
                    else:
                        cells[k] = (-1, pos, c)
            adj = [(a, b) for a, b in grid_adjacency() if n < 2 or mother not in (a, b)]
            if n >= 2:
                adj += [(5000, 5001), (5000, mother - 1), (5001, mother + 1), (5000, mother - W), (5001, mother + W)]
            frames.append((dt * n, cells, adj))
        write_run(self.tmp, frames)
        r = track_spots.track(self.tmp)
        self.assertEqual(r["pairs"], 4)
        for step in r["steps"]:
            p = step["pairs"][0]
            self.assertAlmostEqual(p["speed_raw"], u, places=9)
            self.assertAlmostEqual(p["speed_tissue"], 0.0, places=9)

    def test_moving_spot_on_a_moving_tissue(self):
        # the tissue moves +y at u = 0.25, the spot moves +x over it by one cell per output (dt = 2:
        # v = 0.5): speed over the tissue v, raw speed |(v, u)|
        u, v, dt = 0.25, 0.5, 2.0
        frames = [(dt * n, {i * W + j: (-1, (float(i), j + u * dt * n, 0.0), disc(i, j, [(5 + v * dt * n, 12)]))
                            for i in range(W) for j in range(W)}, grid_adjacency()) for n in range(6)]
        write_run(self.tmp, frames)
        r = track_spots.track(self.tmp)
        self.assertAlmostEqual(r["speed_tissue_median"], v, places=9)
        self.assertAlmostEqual(r["speed_raw_median"], math.hypot(u, v), places=9)

    def test_gate_leaves_a_jump_unmatched(self):
        # a spot that jumps 10 L between outputs (beyond the gate of 4) is one vanished + one appeared
        frames = [(float(n), {i * W + j: (-1, (float(i), float(j), 0.0), disc(i, j, [(5 + 10 * n, 8)]))
                              for i in range(W) for j in range(W)}, grid_adjacency()) for n in range(2)]
        write_run(self.tmp, frames)
        r = track_spots.track(self.tmp, gate=4.0)
        self.assertEqual((r["steps"][0]["matched"], r["steps"][0]["vanished"], r["steps"][0]["appeared"]), (0, 1, 1))
        self.assertIsNone(r["speed_tissue_median"])
        self.assertEqual(r["matched_fraction"], 0.0)


def bump_obj(base_lines, centre, bumps, path):
    """The builder vesicle's OBJ with each vertex moved radially by sum h exp(-theta^2 / (2 w^2))
    (tests/synthetic_shapes.h's bumped_vesicle)."""
    def unit(a):
        n = math.sqrt(sum(x * x for x in a))
        return [x / n for x in a]
    out = []
    for line in base_lines:
        if line.startswith("v "):
            p = [float(x) for x in line.split()[1:4]]
            d = [p[i] - centre[i] for i in range(3)]
            u = unit(d)
            dr = 0.0
            for direction, h, w in bumps:
                b = unit(direction)
                th = math.acos(max(-1.0, min(1.0, sum(u[i] * b[i] for i in range(3)))))
                dr += h * math.exp(-th * th / (2 * w * w))
            line = "v %.17g %.17g %.17g" % tuple(centre[i] + d[i] + dr * u[i] for i in range(3))
        out.append(line)
    with open(path, "w") as f:
        f.write("\n".join(out))


@unittest.skipUnless(BINARY, "needs the turingvertex binary (--bin or TV_BINARY)")
class Tips(unittest.TestCase):
    def test_a_head_that_splits_then_separates(self):
        # a round bump at +x beside one at -x; then +x becomes a stalk with two peaks (one protrusion,
        # two tips: a head split); then the two peaks stand alone (two protrusions: a separation,
        # no new tip); -x stays as it is. Shapes as tests/test_classify.cpp's (1000 cells, radius ~9).
        tmp = tempfile.mkdtemp(prefix="tv_test_tips_")
        try:
            base = os.path.join(tmp, "v.obj")
            subprocess.run([BINARY, "generate", "vesicle", "--cells", "1000", "--seed", "3", "-o", base],
                           check=True, capture_output=True)
            with open(base) as f:
                lines = f.read().split("\n")
            vs = [[float(x) for x in l.split()[1:4]] for l in lines if l.startswith("v ")]
            centre = [sum(v[d] for v in vs) / len(vs) for d in range(3)]
            X, mX, up, down = (1, 0, 0), (-1, 0, 0), (1, 0.45, 0), (1, -0.45, 0)
            shapes = [[(X, 3.5, 0.2), (mX, 3.5, 0.2)],
                      [(X, 3, 0.4), (up, 3.5, 0.15), (down, 3.5, 0.15), (mX, 3.5, 0.2)],
                      [(up, 3.5, 0.15), (down, 3.5, 0.15), (mX, 3.5, 0.2)]]
            files = []
            for n, b in enumerate(shapes):
                files.append(os.path.join(tmp, f"s{n}.obj"))
                bump_obj(lines, centre, b, files[-1])
            r = tips.track(tips.analyze_run(BINARY, *files))
            self.assertEqual([s["protrusions"] for s in r["states"]], [2, 2, 3], json.dumps(r["states"]))
            self.assertEqual([s["tips_max"] for s in r["states"]], [1, 2, 1])
            self.assertEqual([(s["head_splits"], s["separations"], s["sprouted"]) for s in r["steps"]],
                             [(1, 0, 0), (0, 1, 0)], json.dumps(r["steps"]))
            self.assertEqual((r["head_splits"], r["separations"], r["tips_max"]), (1, 1, 2))
        finally:
            shutil.rmtree(tmp)


COUPLED = os.path.join(ROOT, "figures", "numerics", "coupled_study.py")
MARKERS = ("<!-- coupled_seeds: begin (written by figures/numerics/coupled_study.py --seeds / --tables) -->\n"
           "old\n<!-- coupled_seeds: end -->\n")


class CoupledSeeds(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="tv_test_coupled_")
        self.md, self.csv = os.path.join(self.tmp, "R.md"), os.path.join(self.tmp, "c.csv")
        with open(self.md, "w") as f:
            f.write("before\n" + MARKERS + "after\n")

    def tearDown(self):
        shutil.rmtree(self.tmp)

    def test_tables_from_the_csv(self):
        head = "setting,seed,noise,status,t_reached,error,cpu_s,steps,chemistry_steps,cells,spots,fraction_above," \
               "rhoA_max,spot_sizes,pair,d_cells,d_spots,chamfer_pair\n"
        with open(self.csv, "w") as f:
            f.write(head + "production,1,0,ok,50,,2,1000,10,250,2,0.2,3,20;30,individual,-1,0,0.1\n"
                    "production,2,0,ok,50,,4,1000,10,252,4,0.4,3,40,individual,1,2,0.3\n"
                    "production,3,0,failed,12.9,energy rose,1,200,5,,,,,,,,,\n"
                    "individual,1,0,ok,50,,40,1000,10,251,2,0.2,3,20;30,,,,\n")
        subprocess.run([sys.executable, COUPLED, "--tables", "--csv", self.csv, "--readme", self.md], check=True,
                       capture_output=True)
        with open(self.md) as f:
            doc = f.read()
        self.assertTrue(doc.startswith("before\n<!-- coupled_seeds: begin") and doc.endswith("end -->\nafter\n"))
        self.assertNotIn("old", doc)
        # two finished seeds: t(1 dof) = 12.71, s.d. sqrt(2) (cells 250, 252) -> 12.71 * sqrt(2) / sqrt(2)
        row = [l for l in doc.split("\n") if l.startswith("| `production`:")][0].split(" | ")
        self.assertEqual(row[1:5], ["1/3 (seed 3: t = 12.9)", "251 ± 13 (2)", "3 ± 13 (2)", "0.3 ± 1.3 (2)"])
        self.assertEqual(row[6:8], ["0 ± 13 (2)", "1 ± 13 (2)"])
        self.assertEqual(row[9], "3 ± 13 (2) |")  # CPU of the finished runs (2, 4)
        self.assertIn("| `production` | 250 / 2 | 252 / 4 | stopped t = 12.9 |", doc)
        self.assertIn("- energy rose: `production` seed 3", doc)
        self.assertIn("4 runs, 47 s CPU in all", doc)

    @unittest.skipUnless(BINARY and os.environ.get("TV_FIG_SMOKE", "1") != "0",
                         "needs the turingvertex binary (--bin or TV_BINARY); TV_FIG_SMOKE=0 skips it")
    def test_seeds_smoke_run_resumes(self):
        cmd = [sys.executable, COUPLED, "--binary", BINARY, "--seeds", "1", "--only", "production", "individual",
               "--t-end", "0.2", "--runs-dir", os.path.join(self.tmp, "runs"), "--csv", self.csv, "--readme", self.md]
        subprocess.run(cmd, check=True, capture_output=True)
        with open(self.csv, newline="") as f:
            rows = {r["setting"]: r for r in csv.DictReader(f)}
        self.assertEqual(set(rows), {"production", "individual"})
        p, i = rows["production"], rows["individual"]
        self.assertEqual((p["status"], p["t_reached"], i["status"]), ("ok", "0.2", "ok"))
        self.assertEqual(int(p["d_cells"]), int(p["cells"]) - int(i["cells"]))
        self.assertEqual(int(p["d_spots"]), int(p["spots"]) - int(i["spots"]))
        self.assertLess(float(p["chamfer_pair"]), 0.05)  # same start, t = 0.2: the settings barely differ
        self.assertGreaterEqual(int(i["cells"]), 200)
        summary = os.path.join(self.tmp, "runs", "production", "seed1", "summary.json")
        before = os.path.getmtime(summary)
        time.sleep(0.01)
        subprocess.run(cmd, check=True, capture_output=True)  # both done: nothing runs again
        self.assertEqual(os.path.getmtime(summary), before)
        with open(self.md) as f:
            self.assertIn("reached t = 0.2", f.read())


def grid_row(seed, cls, variant=None, reached=1, status="ok", cells0="2000"):
    r = {c: "" for c in grid.SENS_COLUMNS}
    r.update({"chi": "0.01", "gamma": "0.01", "seed": str(seed), "status": status, "reached": str(reached),
              "class": cls, "class_reason": f"rule for {cls}", "cells": "4000", "t_stop": "50", "cpu_s": "900",
              "cells0": cells0, "stop_cells": "4000", "protrusions": "3", "tubes": "1"})
    if variant:
        r.update({"variant": variant, "overrides": "growth.hill=8"})
    return r


class Sensitivity(unittest.TestCase):
    def test_class_changed_counts_the_seeds_both_ran_to_the_stop(self):
        base = [grid_row(1, "protrusion"), grid_row(2, "protrusion"), grid_row(3, "thin_tube"),
                grid_row(5, "protrusion", cells0="150")]  # seed 5: another start size, no baseline for it
        var = [grid_row(1, "protrusion", "hill8"), grid_row(2, "thin_tube", "hill8"),
               grid_row(3, "none", "hill8", reached=0), grid_row(4, "protrusion", "hill8"),
               grid_row(5, "protrusion", "hill8")]
        text = grid.sensitivity_table(base, var)
        self.assertIn("- **hill8** (`growth.hill=8`), χ = 0.01, γ = 0.01, 2000 → 4000 cells: class changed in 1 "
                      "of 2 seeds (seed 2: protrusion → thin_tube); not compared: seed 3 (not both ok at the stop "
                      "size), seed 4 (no baseline row), seed 5 (no baseline row).", text)
        self.assertIn("| baseline | 2 | protrusion | rule for protrusion | 3 | 1 |", text)
        self.assertIn("| hill8 | 2 | thin_tube | rule for thin_tube | 3 | 1 |", text)
        self.assertIn("| hill8 | 3 | none* |", text)  # short of the stop size: marked
        self.assertIn("| baseline | 4 | not run |", text)
        self.assertLess(text.index("| baseline | 2 |"), text.index("| hill8 | 2 |"))
        self.assertIn("holds no variant run yet", grid.sensitivity_table(base, []))

    def test_set_values_are_routed_or_refused(self):
        def split(*argv):
            a = argparse.Namespace(variant=argv[0], overrides=list(argv[1:]), tables=False)
            grid.split_overrides(a)
            return a.pattern_overrides, a.grow_overrides
        self.assertEqual(split("phi9", "turing.phi=9", "growth.hill=8"),
                         (["turing.phi=9"], ["turing.phi=9", "growth.hill=8"]))
        self.assertEqual(split("rho", "growth.rho_sw=0.4"), ([], ["growth.rho_sw=0.4"]))
        for bad, says in ((("x", "turing.chi=0.1"), "use --chi"), (("x", "growth.hill"), "not section.key=value"),
                          (("x",), "--set KEY=VALUE"), (("baseline", "growth.hill=8"), "not 'baseline'"),
                          (("x", "growth.hill=8", "growth.hill=9"), "given twice"),
                          ((None, "growth.hill=8"), "--variant")):
            err = io.StringIO()
            with self.assertRaises(SystemExit, msg=bad), contextlib.redirect_stderr(err):
                split(*bad)
            self.assertIn(says, err.getvalue())


@unittest.skipUnless(BINARY and os.environ.get("TV_FIG_SMOKE", "1") != "0",
                     "needs the turingvertex binary (--bin or TV_BINARY); TV_FIG_SMOKE=0 skips it")
class GridSmoke(unittest.TestCase):
    def test_grid_runs_resumes_and_writes_tables(self):
        tmp = tempfile.mkdtemp(prefix="tv_test_grid_")
        try:
            for fig in ("fig5", "fig6", "fig7", "fig8"):  # the tables go into copies
                os.makedirs(os.path.join(tmp, "figures", fig))
                shutil.copy(os.path.join(ROOT, "figures", fig, "results.md"), os.path.join(tmp, "figures", fig))
            out, csv_path = os.path.join(tmp, "runs"), os.path.join(tmp, "replicates.csv")
            cmd = ["nice", "-n", "5", sys.executable, os.path.join(ROOT, "figures", "fig8", "grid.py"),
                   "--chi", "0.01", "--gamma", "1", "--seeds", "1", "--cells0", "150", "--stop-cells", "162",
                   "--t-max", "200", "--pattern-t-end", "500", "--jobs", "1", "--bin", BINARY, "--out", out,
                   "--csv", csv_path, "--md-root", tmp]
            subprocess.run(cmd, check=True, capture_output=True)
            with open(csv_path, newline="") as f:
                rows = list(csv.DictReader(f))
            self.assertEqual(len(rows), 1)
            r = rows[0]
            self.assertEqual((r["chi"], r["gamma"], r["seed"], r["status"], r["reached"]), ("0.01", "1", "1", "ok", "1"))
            self.assertGreaterEqual(int(r["cells"]), 162)
            self.assertLess(float(r["t_stop"]), 200)
            self.assertIn(r["class"], ("protrusion", "thin_tube", "thick_tube", "undulation", "none"))
            for k in ("cpu_s", "cpu_s_pattern", "undulation", "spots", "head_splits", "max_length"):
                self.assertNotEqual(r[k], "", k)
            with open(os.path.join(tmp, "tips_over_time.csv"), newline="") as f:
                series = list(csv.DictReader(f))
            self.assertEqual(float(series[0]["t"]), 0.0)  # every output of the run, the stop last
            self.assertAlmostEqual(float(series[-1]["t"]), float(r["t_stop"]), places=6)
            self.assertEqual(int(series[-1]["cells"]), int(r["cells"]))
            with open(os.path.join(tmp, "spots_over_time.csv"), newline="") as f:
                self.assertEqual(len(list(csv.DictReader(f))), len(series) - 1)
            summary = os.path.join(out, "grow", "chi0.01_gamma1_cells150_stop162_seed1", "summary.json")
            with open(summary) as f:
                s = json.load(f)
            self.assertEqual(s["stop"]["cells"], int(r["cells"]))
            self.assertAlmostEqual(s["stop"]["t"], float(r["t_stop"]), places=6)
            # resumable: a second call finds both runs ok and runs neither again
            before = os.path.getmtime(summary)
            time.sleep(0.01)
            subprocess.run(cmd, check=True, capture_output=True)
            self.assertEqual(os.path.getmtime(summary), before)
            with open(os.path.join(tmp, "figures", "fig8", "results.md")) as f:
                doc = f.read()
            self.assertIn(f"| 0.01 | not run | {r['class']} (agree 1/1: {r['class']}); paper: thin_tube", doc)
            with open(os.path.join(tmp, "figures", "fig5", "results.md")) as f:
                self.assertIn("not yet judged (0 seeds)", f.read())
            self.assertTrue(os.path.getsize(os.path.join(tmp, "figures", "fig8", "grid_classes.png")) > 1000)
            self.check_measure_only(cmd, csv_path, summary, r)
            self.check_variant(cmd, tmp, out, csv_path, r)
        finally:
            shutil.rmtree(tmp)

    def check_measure_only(self, cmd, csv_path, summary, base):
        """--measure-only runs nothing: a run marked failed stays failed (measured as it is, not run again),
        a grid point without a folder keeps its row; the run marked ok again gives the same row back."""
        with open(summary) as f:
            ok = f.read()
        with open(summary, "w") as f:
            f.write(ok.replace('"status": "ok"', '"status": "failed"', 1))
        before = os.path.getmtime(summary)
        r = subprocess.run(cmd + ["--measure-only", "--seed-list", "1", "2"], capture_output=True, text=True)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("seed 2: no run in", r.stderr)
        self.assertEqual(os.path.getmtime(summary), before)  # not run again
        with open(csv_path, newline="") as f:
            rows = list(csv.DictReader(f))
        self.assertEqual([(x["seed"], x["status"], x["cells"]) for x in rows], [("1", "failed", base["cells"])])
        with open(summary, "w") as f:
            f.write(ok)
        subprocess.run(cmd + ["--measure-only"], check=True, capture_output=True)
        with open(csv_path, newline="") as f:
            again = list(csv.DictReader(f))
        self.assertEqual(again, [base])

    def check_variant(self, cmd, tmp, out, csv_path, base):
        """A growth-key variant of the same grid point: from the baseline's pattern, its own growth run."""
        with open(csv_path, "rb") as f:
            replicates = f.read()
        listed = subprocess.run(cmd + ["--variant", "phi9", "--set", "turing.phi=9", "--list"], check=True,
                                capture_output=True, text=True).stdout
        self.assertIn(f"pattern.toml\tto run\t{os.path.join(out, 'variants', 'phi9', 'pattern')}", listed)
        subprocess.run(cmd + ["--variant", "hill8", "--set", "growth.hill=8"], check=True, capture_output=True)
        self.assertFalse(os.path.exists(os.path.join(out, "variants", "hill8", "pattern")))  # the baseline's reused
        folder = os.path.join(out, "variants", "hill8", "grow", "chi0.01_gamma1_cells150_stop162_seed1")
        with open(os.path.join(folder, "scene.toml")) as f:
            self.assertIn("hill = 8.0", f.read().splitlines())
        with open(csv_path, "rb") as f:
            self.assertEqual(f.read(), replicates)
        with open(os.path.join(tmp, "sensitivity.csv"), newline="") as f:
            rows = list(csv.DictReader(f))
        self.assertEqual(len(rows), 1)
        v = rows[0]
        self.assertEqual((v["variant"], v["overrides"], v["chi"], v["gamma"], v["seed"], v["status"], v["reached"]),
                         ("hill8", "growth.hill=8", "0.01", "1", "1", "ok", "1"))
        self.assertGreaterEqual(int(v["cells"]), 162)
        self.assertEqual(v["cpu_s_pattern"], base["cpu_s_pattern"])
        with open(os.path.join(tmp, "figures", "fig8", "results.md")) as f:
            doc = f.read()
        changed = int(v["class"] != base["class"])
        self.assertIn(f"class changed in {changed} of 1 seeds", doc)
        with open(csv_path, newline="") as f:  # what --tables writes from the two CSVs
            self.assertIn(grid.sensitivity_table(list(csv.DictReader(f)), rows), doc)
        # the name stands for its first --set values: refused with others (its folder's record, then the CSV's)
        for sens in (os.path.join(tmp, "sensitivity.csv"), os.path.join(tmp, "none.csv")):
            a = argparse.Namespace(variant="hill8", overrides=["growth.hill=12"], out=out, sensitivity_csv=sens)
            err = io.StringIO()
            with self.assertRaises(SystemExit), contextlib.redirect_stderr(err):
                grid.check_variant_record(a)
            self.assertIn("variant hill8", err.getvalue())


def edit_summary(folder, **changes):
    """Rewrites folder's summary.json with changes (a run's end made by hand); returns it."""
    path = os.path.join(folder, "summary.json")
    with open(path) as f:
        s = json.load(f)
    s.update(changes)
    with open(path, "w") as f:
        json.dump(s, f)
    return s


@unittest.skipUnless(BINARY and os.environ.get("TV_FIG_SMOKE", "1") != "0",
                     "needs the turingvertex binary (--bin or TV_BINARY); TV_FIG_SMOKE=0 skips it")
class Resume(unittest.TestCase):
    """runs.run continues a killed run from its last checkpoint: the merged folder equals the
    uninterrupted run's file for file (checkpoints up to their resolved-scene text, which names the
    scene file and the thread count; series.csv but its wall_s)."""

    def test_killed_run_continues_to_the_uninterrupted_files(self):
        tmp = tempfile.mkdtemp(prefix="tv_test_resume_")
        try:
            whole, cut = os.path.join(tmp, "whole"), os.path.join(tmp, "cut")
            sets = ["run.t_end=40"]
            self.assertEqual(runs.run(BINARY, "default", whole, sets)["status"], "ok")
            shutil.copytree(whole, cut)
            # killed after output 2 was written and before checkpoint 3 was: no summary.json, outputs 3-4
            # gone but a cells file of output 3 and a series row of it left behind
            os.remove(os.path.join(cut, "summary.json"))
            for name in os.listdir(cut):
                if any(f"_{k:04d}." in name for k in (3, 4)) and not name.startswith("cells_0003"):
                    os.remove(os.path.join(cut, name))
            for name in os.listdir(os.path.join(cut, "frames")):
                if any(f"_{k:04d}." in name for k in (3, 4)):
                    os.remove(os.path.join(cut, "frames", name))
            with open(os.path.join(cut, "series.csv")) as f:
                lines = f.read().splitlines()
            with open(os.path.join(cut, "series.csv"), "w") as f:
                f.write("\n".join(lines[:5]) + "\n")  # header, outputs 0-3
            self.assertEqual(runs.last_checkpoint(cut), "checkpoint_0002.tvc")
            s = runs.run(BINARY, "default", cut, sets)
            self.assertEqual(s["status"], "ok")
            self.assertEqual([(r["from"], r["t"]) for r in s["resumed"]], [("checkpoint_0002.tvc", 20.0)])
            self.assertFalse(os.path.exists(cut + ".resume"))
            self.assertSameFiles(cut, whole)
            before = os.path.getmtime(os.path.join(cut, "summary.json"))
            time.sleep(0.01)
            runs.run(BINARY, "default", cut, sets)  # done now: not run again
            self.assertEqual(os.path.getmtime(os.path.join(cut, "summary.json")), before)
        finally:
            shutil.rmtree(tmp)

    def test_topology_log_is_joined_at_the_checkpoint_time(self):
        """topology_ops.csv (reconnection.log) of a continued run: the folder's rows up to the
        checkpoint's time, then the continuation's (its rows after t0 replace the killed run's)."""
        tmp = tempfile.mkdtemp(prefix="tv_test_join_")
        try:
            mine, later = os.path.join(tmp, "a.csv"), os.path.join(tmp, "b.csv")
            head = "t,op,outcome,length,x,y,z,v0,v1,v2"
            with open(mine, "w") as f:
                f.write(head + "\n1,ih,ok,0.01,0,0,0,1,2,\n2,hi,ok,0.02,0,0,0,1,2,3\n3,ih,ok,0.03,0,0,0,4,5,\n")
            with open(later, "w") as f:
                f.write(head + "\n2.5,ih,deferred,0.04,0,0,0,6,7,\n3,sliver,ok,0.05,0,0,0,8,9,\n")
            runs.join_rows(mine, later, 2.0)
            with open(mine) as f:
                self.assertEqual([x.split(",")[0] + x.split(",")[1] for x in f.read().splitlines()],
                                 ["top", "1ih", "2hi", "2.5ih", "3sliver"])
        finally:
            shutil.rmtree(tmp)

    def assertSameFiles(self, cut, whole, skip=("summary.json",)):
        def tree(root):
            return sorted(os.path.relpath(os.path.join(d, n), root) for d, _, ns in os.walk(root) for n in ns)
        self.assertEqual(tree(cut), tree(whole))
        for rel in tree(whole):
            if rel in skip:
                continue
            with open(os.path.join(whole, rel), "rb") as f:
                a = f.read()
            with open(os.path.join(cut, rel), "rb") as f:
                b = f.read()
            if rel.endswith(".tvc"):
                a, b = (x.split(b"# resolved scene")[0] for x in (a, b))
            if rel == "series.csv":
                a, b = (b"\n".join(line.rsplit(b",", 1)[0] for line in x.splitlines()) for x in (a, b))
            self.assertEqual(a, b, rel)

    def test_run_ended_at_t_end_is_extended_to_a_later_t_end(self):
        """An ok run that ended at t_end = 20 short of its stop size, asked for t_end = 40, goes on from
        its t = 20 checkpoint: the same files as one run to 40 (the default scene has no stop size)."""
        tmp = tempfile.mkdtemp(prefix="tv_test_extend_")
        try:
            whole, short = os.path.join(tmp, "whole"), os.path.join(tmp, "short")
            self.assertEqual(runs.run(BINARY, "default", whole, ["run.t_end=40"])["status"], "ok")
            first = runs.run(BINARY, "default", short, ["run.t_end=20"])
            self.assertEqual((first["status"], first["t"]), ("ok", 20))
            self.assertEqual(runs.run(BINARY, "default", short, ["run.t_end=20"]), first)  # same t_end: done
            s = runs.run(BINARY, "default", short, ["run.t_end=40"])
            self.assertEqual((s["status"], s["t"], s["t_end"]), ("ok", 40, 40))
            self.assertEqual([(r["from"], r["t"], r["extended_from"], r["cpu_s_before"]) for r in s["resumed"]],
                             [("checkpoint_0002.tvc", 20.0, 20, first["cpu_s"])])
            with open(os.path.join(short, "scene.toml")) as f:
                self.assertIn("\nt_end = 40.0\n", f.read())
            self.assertSameFiles(short, whole, skip=("summary.json", "scene.toml"))
            self.assertEqual(runs.run(BINARY, "default", short, ["run.t_end=30"])["t"], 40)  # earlier: done
        finally:
            shutil.rmtree(tmp)


    def test_failed_run_is_continued_from_its_checkpoint_when_asked(self):
        """With runs.CONTINUE_FAILED a failed run goes on from its last checkpoint (the same files as an
        unbroken run); without it, it is run again from its start. The failure is made by hand: an ok
        run to t = 20 given the summary a guard leaves at t = 15 (last checkpoint at t = 10)."""
        tmp = tempfile.mkdtemp(prefix="tv_test_continue_")

        def break_it(folder):
            s = edit_summary(folder, status="failed", error="state check at t = 15: made up", t=15.0,
                             last_checkpoint="checkpoint_0001.tvc")
            os.remove(os.path.join(folder, "checkpoint_0002.tvc"))
            return s

        try:
            whole, broken = os.path.join(tmp, "whole"), os.path.join(tmp, "broken")
            self.assertEqual(runs.run(BINARY, "default", whole, ["run.t_end=20"])["status"], "ok")
            runs.run(BINARY, "default", broken, ["run.t_end=20"])
            failed = break_it(broken)
            runs.CONTINUE_FAILED = True
            try:
                s = runs.run(BINARY, "default", broken, ["run.t_end=20"])
            finally:
                runs.CONTINUE_FAILED = False
            self.assertEqual((s["status"], s["t"]), ("ok", 20))
            version = subprocess.run([BINARY, "--version"], capture_output=True, text=True).stdout.strip()
            self.assertEqual("turingvertex " + s["version"], version)  # the binary that continued it
            self.assertEqual([(r["from"], r["t"], r["after_failure"], r["failed_at"], r["cpu_s_before"])
                              for r in s["resumed"]],
                             [("checkpoint_0001.tvc", 10.0, "state check at t = 15: made up", 15.0, failed["cpu_s"])])
            self.assertSameFiles(broken, whole, skip=("summary.json", "scene.toml"))
            break_it(broken)
            s = runs.run(BINARY, "default", broken, ["run.t_end=20"])  # without it: from the start
            self.assertEqual((s["status"], s["t"], "resumed" in s), ("ok", 20, False))
        finally:
            shutil.rmtree(tmp)


    def test_interrupted_run_records_its_cpu_before(self):
        """An interrupted run (its summary.json says so, with its CPU so far) goes on from its last
        checkpoint and the continuation's "resumed" entry records that CPU (grid.py adds it to cpu_s)."""
        tmp = tempfile.mkdtemp(prefix="tv_test_interrupted_")
        try:
            folder = os.path.join(tmp, "run")
            runs.run(BINARY, "default", folder, ["run.t_end=20"])
            edit_summary(folder, status="interrupted", t=15.0, last_checkpoint="checkpoint_0001.tvc", cpu_s=123.5)
            os.remove(os.path.join(folder, "checkpoint_0002.tvc"))
            s = runs.run(BINARY, "default", folder, ["run.t_end=20"])
            self.assertEqual((s["status"], s["t"]), ("ok", 20))
            self.assertEqual([(r["from"], r["t"], r["cpu_s_before"]) for r in s["resumed"]],
                             [("checkpoint_0001.tvc", 10.0, 123.5)])
        finally:
            shutil.rmtree(tmp)


    def test_killed_continuation_is_salvaged_before_going_on(self):
        """A continuation killed before its summary.json (FOLDER.resume holds later checkpoints) is
        merged in first, and the next continuation starts from its last checkpoint, not from the
        folder's: the same files as an unbroken run. Made by hand: the folder interrupted at t = 15
        (checkpoint at 10), its .resume killed after output 3 (t = 30)."""
        tmp = tempfile.mkdtemp(prefix="tv_test_salvage_")
        try:
            whole, cut = os.path.join(tmp, "whole"), os.path.join(tmp, "cut")
            sets = ["run.t_end=40"]
            self.assertEqual(runs.run(BINARY, "default", whole, sets)["status"], "ok")
            part = cut + ".resume"
            shutil.copytree(whole, cut)
            os.makedirs(os.path.join(part, "frames"))
            shutil.copy(os.path.join(whole, "scene.toml"), part)
            for sub in ("", "frames"):
                for name in os.listdir(os.path.join(whole, sub)):
                    if any(f"_{k:04d}." in name for k in (2, 3, 4)):
                        os.remove(os.path.join(cut, sub, name))
                        if "_0004." not in name:
                            shutil.copy(os.path.join(whole, sub, name), os.path.join(part, sub))
            with open(os.path.join(whole, "series.csv")) as f:
                lines = f.read().splitlines()
            with open(os.path.join(cut, "series.csv"), "w") as f:
                f.write("\n".join(lines[:3]) + "\n")  # header, t = 0, 10
            with open(os.path.join(part, "series.csv"), "w") as f:
                f.write("\n".join(lines[:1] + lines[3:5]) + "\n")  # header, t = 20, 30
            with open(os.path.join(whole, "tissue.pvd")) as f:
                pvd = f.read().splitlines()
            with open(os.path.join(part, "tissue.pvd"), "w") as f:
                f.write("\n".join(x for x in pvd if not re.search(r'timestep="(0|10|40)"', x)) + "\n")
            edit_summary(cut, status="interrupted", t=15.0, last_checkpoint="checkpoint_0001.tvc", cpu_s=123.5)
            s = runs.run(BINARY, "default", cut, sets)
            self.assertEqual((s["status"], s["t"]), ("ok", 40))
            self.assertEqual([(r["from"], r["t"], r.get("killed"), r.get("cpu_s_before")) for r in s["resumed"]],
                             [("checkpoint_0001.tvc", 10.0, True, None), ("checkpoint_0003.tvc", 30.0, None, 123.5)])
            self.assertFalse(os.path.exists(part))
            self.assertSameFiles(cut, whole)
        finally:
            shutil.rmtree(tmp)


class Costs(unittest.TestCase):
    def test_table_sums_the_committed_cpu_columns(self):
        tmp = tempfile.mkdtemp(prefix="tv_test_costs_")
        try:
            os.makedirs(os.path.join(tmp, "fig8"))
            cols = ["chi", "gamma", "seed", "status", "cells", "t_stop", "cpu_s_pattern", "cpu_s", "cells0", "resumed_at",
                    "extended_at", "continued_at"]
            rows = [("0.1", "0.01", "1", "ok", "4001", "128.6", "40", "120", "2000", "", "", ""),
                    ("0.1", "1", "1", "ok", "4000", "152.9", "40", "300", "2000", "100", "", ""),  # same pattern
                    ("0.1", "0.01", "2", "failed", "2700", "90", "50", "60", "2000", "", "", ""),
                    ("0.001", "1", "1", "ok", "4000", "2100", "30", "2000", "2000", "", "1000", ""),
                    ("0.001", "100", "1", "ok", "4000", "2200", "30", "1800", "2000", "", "", "1450")]
            with open(os.path.join(tmp, "fig8", "replicates.csv"), "w") as f:
                f.write(",".join(cols) + "\n" + "".join(",".join(r) + "\n" for r in rows))
            text = costs.table(tmp)
            self.assertIn("| `fig8/replicates.csv` | 3 / 3 | 2000 | 120 | 40 (30–50) |", text)  # 3 patterns
            self.assertIn("| `fig8/replicates.csv` | 4 / 5 | 2700–4001 | 4 280 | 300 (60–2 000) |", text)
            self.assertIn("All runs: **4 400 s CPU**", text)
            self.assertIn("| 0.001 | 100 | 1 ok | 1 800 (1 800–1 800) | 2200–2200 | 1 continued after a failure from "
                          "t = 1450 |", text)
            self.assertIn("| 0.001 | 1 | 1 ok | 2 000 (2 000–2 000) | 2100–2100 | 1 extended from t = 1000 |", text)
            self.assertIn("| 0.1 | 0.01 | 1 ok | 120 (120–120) | 128.6–128.6 | 1 stopped by a guard (CPU 60 s", text)
            self.assertIn("| 0.1 | 1 | 1 ok | 300 (300–300) | 152.9–152.9 | 1 resumed", text)
            self.assertIn("Not in replicates.csv yet: χ 0.001, γ 0.01;", text)
            self.assertIn("| Fig 3 (5 seeds × 3 scenes) | `fig3/seeds.csv` | none yet |", text)
        finally:
            shutil.rmtree(tmp)


sys.path.insert(0, os.path.join(ROOT, "figures", "fig8"))
import claims  # noqa: E402
import verdicts  # noqa: E402


class Claims(unittest.TestCase):
    """The verdict rules of figures/fig8/claims.py on hand-made rows (one per growth run)."""

    @staticmethod
    def row(chi, gamma, seed, cls, **measures):
        return {"chi": chi, "gamma": gamma, "seed": str(seed), "status": "ok", "reached": "1", "class": cls,
                **{k: str(v) for k, v in measures.items()}}

    def test_verdict_over_seeds(self):
        self.assertEqual(claims.judge([True, True, True]), "reproduced (3/3)")
        self.assertEqual(claims.judge([True, False, True]), "partly (2/3)")
        self.assertEqual(claims.judge([False, False]), "not (0/2)")
        self.assertEqual(claims.judge([False, False], [True, True]), "contradicts (0/2)")
        self.assertEqual(claims.judge([False, False], [True, False]), "not (0/2)")
        self.assertEqual(claims.judge([True]), "not yet judged (1/1)")

    def test_class_and_paired_claims(self):
        rows = [self.row("0.1", "100", s, c, spot_speed_tissue=v, max_length=4) for s, c, v in
                ((1, "undulation", 0.13), (2, "undulation", 0.12), (3, "protrusion", 0.01))]
        rows += [self.row("0.1", "1", s, "protrusion", spot_speed_tissue=0.02, max_length=6) for s in (1, 2, 3)]
        rows.append({**self.row("0.1", "1", 4, "protrusion"), "status": "failed"})  # left out
        c = claims.class_claim(rows, "0.1", "100", "undulation")
        self.assertEqual((c[1], c[2], c[4]), ("undulation, undulation, protrusion", 3, "partly (2/3)"))
        c = claims.more_claim(rows, "faster", ("0.1", "100"), ("0.1", "1"), "spot_speed_tissue", "speed")
        self.assertEqual((c[2], c[4]), (3, "partly (2/3)"))  # seed 3: 0.01 < 0.02
        c = claims.more_claim(rows, "lower", ("0.1", "100"), ("0.1", "1"), "max_length", "longest", fewer=True)
        self.assertEqual(c[4], "reproduced (3/3)")
        c = claims.more_claim(rows, "taller", ("0.1", "100"), ("0.1", "1"), "max_length", "longest")
        self.assertEqual(c[4], "contradicts (0/3)")

    def test_thick_thin_ratio(self):
        rows = [self.row("0.01", "100", s, "thin_tube", median_diameter=4.0) for s in (1, 2)]
        rows += [self.row("0.1", "1", 1, "thick_tube", median_diameter=7.2),   # 1.8
                 self.row("0.1", "1", 2, "thick_tube", median_diameter=9.0)]   # 2.25 > 1.8 * 1.2
        c = claims.ratio_claim(rows)
        self.assertEqual(c[2], 2)
        self.assertIn("1.8, 2.25", c[1])
        # mean 2.025, half-width 12.71 * 0.318 / sqrt(2) = 2.86: overlaps 1.44 .. 2.16
        self.assertTrue(c[4].startswith("partly: overlaps 1.8 ± 20 %"), c[4])
        # half-width 4.30 * sd / sqrt(3): 0.124 (1.68 .. 1.92), 0.248 (1.75 .. 2.25 reaches past 2.16), 0.124
        self.assertEqual(claims.ratio_verdict([1.75, 1.8, 1.85]),
                         "reproduced within 20 % (interval 1.68 … 1.92, 1.8 inside it)")
        self.assertTrue(claims.ratio_verdict([1.9, 2.0, 2.1]).startswith("partly"))
        self.assertEqual(claims.ratio_verdict([1.95, 2.0, 2.05]),
                         "reproduced within 20 % (interval 1.88 … 2.12, 1.8 outside it)")
        self.assertTrue(claims.ratio_verdict([2.5, 2.6, 2.7]).startswith("not ("))
        self.assertTrue(claims.ratio_verdict([0.5, 0.6, 0.55]).startswith("contradicts"))
        self.assertTrue(claims.ratio_verdict([2.0]).startswith("not yet judged"))

    def test_class_grown_past_the_stage_is_shown_not_judged(self):
        rows = [self.row("0.1", "1", s, "protrusion", stop_cells=4000) for s in (1, 2, 3)]
        later = [self.row("0.1", "1", s, c, stop_cells=6000) for s, c in ((1, "thick_tube"), (2, "protrusion"))]
        later.append({**self.row("0.1", "1", 3, "thick_tube", stop_cells=6000), "status": "failed"})  # left out
        c = claims.class_claim(rows, "0.1", "1", "thick_tube", later)
        self.assertEqual(c[1], "protrusion, protrusion, protrusion; grown on to 6000 cells (figures/fig8/beyond/): "
                               "thick_tube, protrusion, 1/2 thick_tube")
        self.assertEqual((c[2], c[4]), (3, "not (0/3)"))  # the verdict stays the one at the stop size
        self.assertEqual(claims.class_claim(rows, "0.1", "1", "thick_tube")[1], "protrusion, protrusion, protrusion")

    def test_structures_grow_with_chi_at_equal_size(self):
        # chi 0.001 at gamma 1 ends at --t-max short of the stop size in every seed: without matched runs the
        # claim has no pair; with chi 0.01 runs stopped at about that size (matched), it is judged on those
        paper = {("0.01", "1"): "thin_tube"}
        short = [{**self.row("0.001", "1", s, "protrusion", median_diameter=d, cells=c, t_stop=1000), "reached": "0"}
                 for s, d, c in ((1, 4.1, 2878), (2, 3.9, 2935))]
        full = [self.row("0.01", "1", s, "thin_tube", median_diameter=4.0, stop_cells=4000) for s in (1, 2)]
        name = "the structures grow with χ (0.001 → 0.01, γ = 1)"

        def claim(text):
            return next(line for line in text.splitlines() if name in line).split(" | ")

        self.assertTrue(claim(claims.fig8(short + full, paper))[-1].startswith("not yet judged (0/0)"))
        matched = [self.row("0.01", "1", s, "thin_tube", median_diameter=d, stop_cells=2850) for s, d in
                   ((1, 4.5), (2, 3.5))]
        c = claim(claims.fig8(short + full, paper, matched))
        self.assertIn("at ~2850 cells", c[0])
        self.assertIn("2878–2935 cells", c[0])
        self.assertIn("χ = 0.01 4 ± 6.4 (4.5, 3.5)", c[1])  # 12.71 * 0.707 / sqrt(2) = 6.35, to 2 digits
        self.assertEqual(c[-1].rstrip(" |"), "partly (1/2)")  # seed 1: 4.5 > 4.1; seed 2: 3.5 < 3.9
        # once a chi 0.001 run of that gamma reached the stop size, the claim is at the stop size again
        reached = short + [self.row("0.001", "1", 3, "protrusion", median_diameter=5.0)] + full
        self.assertNotIn("cells (the", claim(claims.fig8(reached, paper, matched))[0])
        # ... with the chi 0.01 run of that seed at the stop size too: per seed, that seed at the stop size,
        # the short ones against the matched runs
        mixed = reached + [self.row("0.01", "1", 3, "thin_tube", median_diameter=5.5, stop_cells=4000)]
        c = claim(claims.fig8(mixed, paper, matched))
        self.assertIn("at the stop size where the χ = 0.001 run reached it (seed 3), else at ~2850 cells (seed 1, 2", c[0])
        # t(0.975, 2) = 4.303: sd 1 -> 4.303 / sqrt 3 = 2.48; sd 0.586 -> 1.46
        self.assertIn("χ = 0.01 4.5 ± 2.5 (5.5, 4.5, 3.5), χ = 0.001 4.33 ± 1.5 (5, 4.1, 3.9)", c[1])
        self.assertEqual(c[2], "3")
        self.assertEqual(c[-1].rstrip(" |"), "partly (2/3)")  # 5.5 > 5; 4.5 > 4.1; 3.5 < 3.9


class Tables(unittest.TestCase):
    def test_other_sizes_lists_each_run_of_each_csv(self):
        tmp = tempfile.mkdtemp(prefix="tv_test_other_sizes_")
        try:
            fig8 = os.path.join(tmp, "figures", "fig8")
            os.makedirs(os.path.join(fig8, "beyond"))
            md = os.path.join(fig8, "results.md")
            with open(md, "w") as f:
                f.write("no markers here\n")
            grid.write_other_sizes(tmp, [])  # a file without the markers is left as it is
            with open(md) as f:
                self.assertEqual(f.read(), "no markers here\n")
            with open(md, "w") as f:
                f.write("a\n<!-- other sizes: written by figures/fig8/grid.py -->\nstale text\n<!-- end of other sizes -->\nb\n")
            grid.write_other_sizes(tmp, [])
            with open(md) as f:
                self.assertIn("(none yet)", f.read())
            grid.write_rows(os.path.join(fig8, "beyond", "replicates.csv"),
                            [{"chi": "0.1", "gamma": "1", "seed": s, "stop_cells": 6000, "status": st, "cells": c,
                              "class": "thick_tube"} for s, st, c in ((2, "failed", 5100), (1, "ok", 6001))])
            grid.write_other_sizes(tmp, [])
            with open(md) as f:
                doc = f.read()
            self.assertTrue(doc.startswith("a\n") and doc.endswith("<!-- end of other sizes -->\nb\n"), doc)
            self.assertNotIn("stale text", doc)
            self.assertIn("`figures/fig8/beyond/replicates.csv`", doc)
            rows = [line for line in doc.splitlines() if line.startswith("| 0.1 | 1 |")]
            self.assertEqual([r.split(" | ")[2:6] for r in rows],
                             [["1", "6000", "ok", "6001"], ["2", "6000", "failed", "5100"]])  # sorted by seed
        finally:
            shutil.rmtree(tmp)

    def test_other_csv_without_md_root_is_refused(self):
        """--csv elsewhere without --md-root would write the repository's tables from that CSV's rows
        alone: refused (exit 2) before anything is written."""
        tmp = tempfile.mkdtemp(prefix="tv_test_md_root_")
        try:
            md = os.path.join(ROOT, "figures", "fig8", "results.md")
            before = os.path.getmtime(md)
            csv_path = os.path.join(tmp, "replicates.csv")
            grid.write_rows(csv_path, [{"chi": "0.1", "gamma": "1", "seed": 1, "status": "ok", "cells": 4000}])
            r = subprocess.run([sys.executable, os.path.join(ROOT, "figures", "fig8", "grid.py"), "--csv", csv_path,
                                "--tables"], capture_output=True, text=True)
            self.assertEqual(r.returncode, 2, r.stderr)
            self.assertIn("give --md-root", r.stderr)
            self.assertEqual(os.path.getmtime(md), before)
        finally:
            shutil.rmtree(tmp)

    def test_verdicts_collects_every_claims_table(self):
        tmp = tempfile.mkdtemp(prefix="tv_test_verdicts_")
        try:
            for rel, text in (("fig3/results.md", "<!-- claims: written by x -->\n| claim (paper) | seeds | verdict "
                               "| why |\n|---|---|---|---|\n| a | 5 | reproduced | r |\n| b | 5 | partly | r |\n"
                               "<!-- end of claims -->\n| claim | verdict |\n|---|---|\n| outside | not |\n"),
                              ("fig8/fig8a.md", "| claim (paper, Fig 8a) | between | verdict |\n|---|---|---|\n"
                               "| c | χ 1 → 2 | not yet judged (1/1) |\n"),
                              ("fig8/results.md", "<!-- claims: y -->\n| claim | verdict |\n|---|---|\n"
                               "| d | contradicts (0/3) |\n<!-- end of claims -->\n")):
                os.makedirs(os.path.dirname(os.path.join(tmp, rel)), exist_ok=True)
                with open(os.path.join(tmp, rel), "w") as f:
                    f.write(text)
            for rel in ("fig4/results.md", "fig5/results.md", "fig6/results.md", "fig7/results.md", "fig9/results.md"):
                os.makedirs(os.path.dirname(os.path.join(tmp, rel)), exist_ok=True)
                open(os.path.join(tmp, rel), "w").close()
            text = verdicts.table(tmp)
            self.assertIn("| Fig 3 | 2 | 1 | 1 | 0 | 0 | 0 |", text)  # the table outside the markers is not counted
            self.assertIn("| Fig 8 | 2 | 0 | 0 | 1 | 0 | 1 |", text)
            self.assertIn("| all | 4 | 1 | 1 | 1 | 0 | 1 |", text)
            self.assertIn("| Fig 8 | c (χ 1 → 2) | not yet judged (1/1) |", text)
            with open(os.path.join(tmp, "fig5/results.md"), "w") as f:
                f.write("<!-- claims: z -->\n| claim | verdict |\n|---|---|\n| e | maybe |\n<!-- end of claims -->\n")
            with self.assertRaises(SystemExit):
                verdicts.table(tmp)
        finally:
            shutil.rmtree(tmp)

    def test_committed_tables_regenerate_from_the_committed_measures(self):
        """figures/tools/regenerate.py on a copy of figures/ rewrites every .md and .csv to the same bytes
        (a table typed by hand or left stale after its CSV changed fails here)."""
        tmp = tempfile.mkdtemp(prefix="tv_test_regenerate_")
        try:
            copy = os.path.join(tmp, "figures")
            shutil.copytree(os.path.join(ROOT, "figures"), copy,
                            ignore=shutil.ignore_patterns("__pycache__"))
            r = subprocess.run([sys.executable, os.path.join(copy, "tools", "regenerate.py")],
                               capture_output=True, text=True)
            self.assertEqual(r.returncode, 0, r.stderr)
            differ = []
            for d, _, files in os.walk(copy):
                for name in files:
                    if not name.endswith((".md", ".csv")):
                        continue
                    new = os.path.join(d, name)
                    old = os.path.join(ROOT, "figures", os.path.relpath(new, copy))
                    with open(new, "rb") as a, open(old, "rb") as b:
                        if a.read() != b.read():
                            differ.append(os.path.relpath(new, copy))
            self.assertEqual(differ, [], "tables that regenerate differently from the committed ones")
        finally:
            shutil.rmtree(tmp)


if __name__ == "__main__":
    unittest.main()

"""tv.Simulation: the same scene stepped from Python and run by the CLI gives bit-identical run
folders; state access, changes and errors."""

import json
import os
import re

import numpy as np
import pytest

import turingvertex as tv
from conftest import cli

pytestmark = pytest.mark.skipif(
    not hasattr(tv, "Simulation"), reason="this build has no turingvertex.Simulation (src/run/simulation.h)"
)

# Every module on, small: a 40-cell vesicle growing and dividing under the activator.
COUPLED = """
[run]
name = "coupled"
t_end = 1.5
seed = 3
dt = 0.05
[tissue]
kind = "vesicle"
cells = 40
[mechanics]
[turing]
integrator = "ros2"
[growth]
mode = "activator"
tau_cycle = 3.0
[division]
[reconnection]
[output]
every = 0.5
vtu = false
"""

TIMING = {"cpu_s", "wall_s", "peak_rss_mb", "full_cpu_s", "step_cpu_s"}


def strip_timing(d):
    if isinstance(d, dict):
        return {k: strip_timing(v) for k, v in d.items() if k not in TIMING}
    return d


def series_without_wall(path):
    with open(path) as f:
        rows = [line.rstrip("\n").split(",") for line in f]
    col = rows[0].index("wall_s")
    return [r[:col] + r[col + 1 :] for r in rows]


def test_bit_identical_to_the_cli(tmp_path):
    scene = tmp_path / "coupled.toml"
    scene.write_text(COUPLED)
    a, b = tmp_path / "cli", tmp_path / "py"
    cli("run", scene, "--out", a, "--quiet")
    with tv.Simulation(str(scene), out=str(b)) as sim:
        for t in (0.3, 0.77, 0.9):  # pieces that do not line up with the outputs
            sim.advance(t)
        while sim.step():
            pass
        assert sim.status == "ok" and sim.time == 1.5
    files = sorted(os.listdir(a))
    assert sorted(os.listdir(b)) == files
    compared = 0
    for name in files:
        if name.startswith(("cells_", "adjacency_", "checkpoint_")) or name == "scene.toml":
            assert (a / name).read_bytes() == (b / name).read_bytes(), name
            compared += 1
    assert compared >= 13  # 4 outputs x 3 files + scene.toml
    assert series_without_wall(a / "series.csv") == series_without_wall(b / "series.csv")
    sa, sb = (strip_timing(json.loads((d / "summary.json").read_text())) for d in (a, b))
    assert re.match(r"\d+\.\d+\.\d+ \(commit ", sa.pop("version")) and "version" not in sb  # the CLI names its binary
    assert sa == sb
    assert tv.load_run(b).series.cells.iloc[-1] > 40  # it divided: the comparison covers topology changes


def test_step_state_and_changes(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    sim = tv.Simulation(COUPLED)  # TOML text, no files
    assert sim.time == 0 and sim.t_end == 1.5 and sim.status == "running"
    assert sim.step() and sim.time == pytest.approx(0.05)
    t = sim.tissue()
    assert t.kind == "simulation" and t.time == sim.time and t.species == ["A", "I"]
    np.testing.assert_array_equal(sim.concentration("A"), t.concentration("A"))
    c = np.full(t.num_cells, 0.7)
    sim.set_concentration("I", c)
    np.testing.assert_allclose(sim.concentration("I"), c, rtol=1e-15)
    with pytest.raises(tv.InvalidInput, match="values for"):
        sim.set_concentration("I", c[:-1])
    with pytest.raises(tv.InvalidInput, match="unknown species 'B'"):
        sim.concentration("B")
    ck = tmp_path / "now.tvc"
    sim.checkpoint(str(ck))
    back = tv.load_tissue(str(ck))
    np.testing.assert_array_equal(back.points, t.points)
    np.testing.assert_array_equal(back.concentration("I"), sim.concentration("I"))
    assert os.listdir(tmp_path) == ["now.tvc"]  # out=None wrote nothing else
    img = tv.render(sim, size=(80, 60))
    assert img.shape == (60, 80, 3)


def test_dict_scene_equals_text_scene():
    d = {
        "run": {"t_end": 0.2, "seed": 3, "dt": 0.05},
        "tissue": {"kind": "vesicle", "cells": 40},
        "mechanics": {},
        "turing": {"integrator": "ros2"},
    }
    text = tv.scene_text(d)[0]
    a, b = tv.Simulation(d), tv.Simulation(text, set={"run.seed": 3})
    a.advance(0.2)
    b.advance(0.2)
    np.testing.assert_array_equal(a.concentration("A"), b.concentration("A"))
    np.testing.assert_array_equal(a.tissue().points, b.tissue().points)


def test_bad_scenes_are_refused():
    with pytest.raises(tv.InvalidInput, match="chii"):
        tv.Simulation({"turing": {"chii": 0.1}})
    with pytest.raises(tv.InvalidInput, match="run.nope"):
        tv.Simulation("default", set={"run.nope": 1})
    with pytest.raises(FileNotFoundError, match="missing.toml"):
        tv.Simulation("missing.toml")
    with pytest.raises(TypeError):
        tv.Simulation(42)

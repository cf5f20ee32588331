"""tv.load_run on a run folder the CLI wrote: the tables read back exactly, and agree with the
checkpoints' tissues."""

import csv
import os

import numpy as np
import pytest

import turingvertex as tv


def exact_rows(path):
    """The CSV parsed by the standard library (float() is exact for 17 digits): the reference."""
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def test_series_and_times(small_run):
    run = tv.load_run(small_run)
    s = run.series
    ref = exact_rows(os.path.join(small_run, "series.csv"))
    assert list(s.columns) == list(ref[0].keys())
    assert len(s) == len(ref) == 4  # t = 0, 1, 2, 3
    for col in ("t", "conc_A_mean", "conc_I_max"):
        assert s[col].tolist() == [float(r[col]) for r in ref]  # bit for bit
    np.testing.assert_array_equal(run.times, [0.0, 1.0, 2.0, 3.0])
    assert run.outputs == [0, 1, 2, 3]
    assert "4 outputs" in repr(run)


def test_summary_and_scene(small_run):
    run = tv.load_run(small_run)
    assert run.summary["status"] == "ok"
    assert run.summary["outputs"] == 4
    sc = run.scene
    assert sc["tissue"]["cells"] == 40 and sc["turing"]["chi"] == 0.1
    assert sc["run"]["t_end"] == 3.0
    assert run.frames == []


def test_cells_match_the_checkpoint(small_run):
    run = tv.load_run(small_run)
    for k in (0, -1):
        cells = run.cells(k).set_index("id")
        t = run.checkpoint(k)
        assert t.kind == "checkpoint" and t.species == ["A", "I"]
        ids = t.ids
        # the checkpoint's exact state gives the CSV's 17-digit numbers exactly
        np.testing.assert_array_equal(cells.loc[ids, "volume"].to_numpy(), t.volumes())
        np.testing.assert_array_equal(cells.loc[ids, "area"].to_numpy(), t.areas())
        np.testing.assert_array_equal(cells.loc[ids, ["cx", "cy", "cz"]].to_numpy(), t.centroids())
        np.testing.assert_array_equal(cells.loc[ids, "conc_A"].to_numpy(), t.concentration("A"))
        np.testing.assert_array_equal(cells.loc[ids, "m_I"].to_numpy(), t.molecules("I"))
        np.testing.assert_array_equal(cells.loc[ids, "curvature"].to_numpy(), t.curvature())


def test_adjacency_matches_the_tissue(small_run):
    run = tv.load_run(small_run)
    adj = run.adjacency(2)
    a, b, area = run.checkpoint(2).adjacency()
    got = {frozenset(p): x for p, x in zip(zip(a, b), area)}
    want = {frozenset(p): x for p, x in zip(zip(adj.cell_a, adj.cell_b), adj.shared_area)}
    assert got == want
    frame = run.checkpoint(2).adjacency_frame()
    assert len(frame) == len(adj)


def test_vtu_fields(small_run):
    run = tv.load_run(small_run)
    t = run.vtu(3)
    cells = run.cells(3)
    assert t.kind == "vtu" and t.num_cells == len(cells)
    # the VTU orders its cells its own way (docs/outputs.md): compared as sets of exact values
    assert sorted(t.fields["conc_A"]) == sorted(cells["conc_A"])
    np.testing.assert_allclose(np.sort(t.volumes()), np.sort(cells["volume"].to_numpy()), rtol=1e-13)


def test_errors_name_the_file(small_run, tmp_path):
    run = tv.load_run(small_run)
    with pytest.raises(FileNotFoundError, match=r"cells_0009\.csv.*outputs 0\.\.3"):
        run.cells(9)
    with pytest.raises(IndexError):
        run.cells(-5)
    with pytest.raises(FileNotFoundError, match="not a run folder"):
        tv.load_run(tmp_path)
    with pytest.raises(FileNotFoundError, match="no such run folder"):
        tv.load_run(tmp_path / "missing")

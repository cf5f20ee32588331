"""examples/: the notebook is executed (nbclient) and the script run, so that neither can rot."""

import os
import subprocess
import sys

import pytest

import turingvertex as tv
from conftest import source

pytestmark = [
    pytest.mark.skipif(
        not hasattr(tv, "Simulation"), reason="this build has no turingvertex.Simulation (src/run/simulation.h)"
    ),
    # The examples are real runs (a growing vesicle, ~100-200 cells). The Release suite executes
    # them; under ASan+UBSan at -O1 they would take several times as long, and the bindings they
    # call are covered there by the other Python tests.
    pytest.mark.skipif(bool(os.environ.get("TV_SANITIZE")), reason="examples run in the Release suite only"),
]


def test_notebook_executes(tmp_path, monkeypatch):
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    nb = nbformat.read(source("examples", "grow_vesicle.ipynb"), as_version=4)
    monkeypatch.delenv("MPLBACKEND", raising=False)  # the kernel's own inline backend draws the figures
    monkeypatch.setenv("PYDEVD_DISABLE_FILE_VALIDATION", "1")  # ipykernel's debugger note on stderr
    client = nbclient.NotebookClient(
        nb, timeout=60, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}
    )
    client.execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]
    assert not [o for o in outputs if o.output_type == "error"]
    images = [o for o in outputs if "image/png" in o.get("data", {})]
    assert len(images) >= 2  # the frames and the spot plot
    text = "".join(o.get("text", "") for o in outputs if o.output_type == "stream")
    assert "t =  6.0" in text and "ok" in text


def test_script_runs(tmp_path):
    out = tmp_path / "grow"
    r = subprocess.run(
        [sys.executable, source("examples", "grow_vesicle.py"), str(out), "--t-end", "2"],
        capture_output=True,
        text=True,
        env={**os.environ, "MPLBACKEND": "Agg"},
    )
    assert r.returncode == 0, r.stderr
    assert "status: ok" in r.stdout
    assert (out / "spots.png").stat().st_size > 1000
    assert len(list(out.glob("frame_t*.png"))) == 3
    run = tv.load_run(out)
    assert run.series.cells.iloc[-1] > run.series.cells.iloc[0]  # it grew

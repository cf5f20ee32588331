"""turingvertex: the Turing model on a 3D vertex model (Okuda et al. 2018), from Python.

The compiled library (C++20) does the work; this package reads and drives it::

    import turingvertex as tv
    run = tv.load_run("runs/default")          # a run folder the CLI (or a Simulation) wrote
    run.series                                  # series.csv as a pandas DataFrame
    run.cells(3)                                # cells_0003.csv
    t = tv.load_tissue("meshes/vesicle_200.obj")
    t.volumes(), t.areas(), t.centroids()       # the model's geometry, as a run computes it
    img = tv.render(t, color="id", size=(800, 600))   # (600, 800, 3) uint8, off-screen (OSMesa)
    sim = tv.Simulation("scene.toml")           # a run you can step, inspect and change
    sim.advance(10.0)

Errors are the library's: ReadError (an OSError: a file that cannot be read), InvalidInput (a
ValueError: bad input), WriteError (an OSError), SimulationError (a RuntimeError: a guard stopped
the run); each message names the file or key and the problem. docs/python.md has the whole API.
"""

from ._core import (
    InvalidInput,
    ReadError,
    SimulationError,
    Tissue,
    WriteError,
    __version__,
    block,
    cube,
    from_polygons,
    generate,
    load_tissue,
    resolve_scene,
    scene_keys,
    write_image,
)
from ._render import render
from ._run import Run, load_run
from ._scene import scene_text

try:  # present once the library's steppable run (src/run/simulation.h) is bound
    from ._simulation import Simulation
except ImportError:  # pragma: no cover - a build without it
    pass

__all__ = [
    "InvalidInput",
    "ReadError",
    "Run",
    "Simulation",
    "SimulationError",
    "Tissue",
    "WriteError",
    "__version__",
    "block",
    "cube",
    "from_polygons",
    "generate",
    "load_run",
    "load_tissue",
    "render",
    "resolve_scene",
    "scene_keys",
    "scene_text",
    "write_image",
]


def _adjacency_frame(self):
    """Shared faces as a pandas DataFrame with columns cell_a, cell_b (ids) and shared_area
    (L^2): the same table as a run's adjacency_NNNN.csv."""
    import pandas as pd

    a, b, area = self.adjacency()
    return pd.DataFrame({"cell_a": a, "cell_b": b, "shared_area": area})


def _cells_frame(self):
    """One row per cell, the columns of a run's cells_NNNN.csv that the tissue knows: id, parent,
    birth_t, cx, cy, cz, volume, area, v_eq, then m_<S> and conc_<S> per species."""
    import pandas as pd

    c = self.centroids()
    d = {
        "id": self.ids,
        "parent": self.parents,
        "birth_t": self.birth_times,
        "cx": c[:, 0],
        "cy": c[:, 1],
        "cz": c[:, 2],
        "volume": self.volumes(),
        "area": self.areas(),
        "v_eq": self.v_eq,
    }
    for s in self.species:
        d["m_" + s] = self.molecules(s)
    for s in self.species:
        d["conc_" + s] = self.concentration(s)
    return pd.DataFrame(d)


Tissue.adjacency_frame = _adjacency_frame
Tissue.cells_frame = _cells_frame

"""tv.load_run: a run folder (docs/outputs.md) as pandas tables, dicts and tissues.

Pure Python: it only reads the files `turingvertex run` (or a Simulation) writes.
"""

import json
import os
import re
import tomllib

import numpy as np

_OUTPUT_FILE = re.compile(r"^(?:cells|adjacency|checkpoint|tissue)_(\d{4,})\.(?:csv|tvc|vtu)$")


def _read_csv(path):
    import pandas as pd

    # round_trip: the files hold 17 significant digits, which read back to the same double only
    # with the exact parser (pandas' default fast parser may be 1 ulp off).
    return pd.read_csv(path, float_precision="round_trip")


class Run:
    """A run folder written by ``turingvertex run`` or a Simulation: its tables as pandas
    DataFrames, its scene and summary as dicts, its checkpoints as Tissues.

    Output indices k are those of the file names (cells_0003.csv is k = 3); a negative k counts
    from the last output (-1 = the last). Files are read when asked for, so a run that is still
    going shows its latest rows.
    """

    def __init__(self, path):
        path = os.fspath(path)
        if not os.path.isdir(path):
            raise FileNotFoundError(f"{path}: no such run folder")
        markers = ("series.csv", "summary.json", "scene.toml")
        if not any(os.path.exists(os.path.join(path, m)) for m in markers):
            raise FileNotFoundError(
                f"{path}: not a run folder (it has none of {', '.join(markers)}; docs/outputs.md)"
            )
        self.dir = path

    def __repr__(self):
        outs = self.outputs
        return f"<turingvertex.Run {self.dir!r}: {len(outs)} outputs>"

    def _file(self, name):
        p = os.path.join(self.dir, name)
        if not os.path.exists(p):
            raise FileNotFoundError(f"{p}: no such file in the run folder")
        return p

    @property
    def series(self):
        """series.csv: one row per output (t, cells, vertices, spots, energy, conc_<S>_mean/min/max,
        ih, hi, sliver, divisions, rejected_ops, wall_s; docs/outputs.md gives units and which columns
        count per interval)."""
        return _read_csv(self._file("series.csv"))

    @property
    def times(self):
        """Model times of the outputs, in order (series.csv's t column), as a float64 array."""
        return self.series["t"].to_numpy(dtype=np.float64)

    @property
    def outputs(self):
        """The output indices k for which the folder holds a file (cells_, adjacency_, checkpoint_
        or tissue_NNNN), sorted."""
        ks = set()
        for name in os.listdir(self.dir):
            m = _OUTPUT_FILE.match(name)
            if m:
                ks.add(int(m.group(1)))
        return sorted(ks)

    def _index(self, k):
        k = int(k)
        if k < 0:
            outs = self.outputs
            if -k > len(outs):
                raise IndexError(f"{self.dir}: output {k} of {len(outs)} outputs")
            k = outs[k]
        return k

    def _output_file(self, stem, k, ext):
        k = self._index(k)
        p = os.path.join(self.dir, f"{stem}_{k:04d}.{ext}")
        if not os.path.exists(p):
            outs = self.outputs
            have = f"outputs {outs[0]}..{outs[-1]}" if outs else "no outputs"
            raise FileNotFoundError(
                f"{p}: no such file (the folder has {have}; output.{'cells' if stem == 'cells' else stem} may be off)"
            )
        return p

    def cells(self, k):
        """cells_NNNN.csv of output k: one row per cell (id, parent, birth_t, cx, cy, cz, volume,
        area, v_eq, m_<S>, conc_<S>, curvature, neighbours)."""
        return _read_csv(self._output_file("cells", k, "csv"))

    def adjacency(self, k):
        """adjacency_NNNN.csv of output k: one row per shared face (cell_a, cell_b ids,
        shared_area)."""
        return _read_csv(self._output_file("adjacency", k, "csv"))

    def checkpoint(self, k):
        """The tissue of checkpoint_NNNN.tvc (output k) as a Tissue, with its species and cell
        state (bit-exact: checkpoints store hexadecimal floats)."""
        from ._core import load_tissue

        return load_tissue(self._output_file("checkpoint", k, "tvc"))

    def checkpoint_path(self, k):
        """The path of checkpoint_NNNN.tvc (e.g. for a scene's tissue.path to continue from)."""
        return self._output_file("checkpoint", k, "tvc")

    def vtu(self, k):
        """The tissue of tissue_NNNN.vtu (output k), with its cell data in `fields`. The VTU
        orders its cells its own way (not as cells_NNNN.csv), and the loader numbers them anew:
        use checkpoint(k) to follow cells by id."""
        from ._core import load_tissue

        return load_tissue(self._output_file("tissue", k, "vtu"))

    @property
    def summary(self):
        """summary.json as a dict (status, error, t, steps, error_estimate, ...). Written at the
        end of a run: a run still going has none yet (FileNotFoundError)."""
        with open(self._file("summary.json"), encoding="utf-8") as f:
            return json.load(f)

    @property
    def scene(self):
        """scene.toml (the resolved scene the run used, every key filled in) as a dict of
        sections; [[stage]] tables under 'stage'."""
        with open(self._file("scene.toml"), "rb") as f:
            return tomllib.load(f)

    @property
    def frames(self):
        """Paths of frames/frame_NNNN.png, sorted ([] without [output.frames])."""
        d = os.path.join(self.dir, "frames")
        if not os.path.isdir(d):
            return []
        return sorted(os.path.join(d, n) for n in os.listdir(d) if n.endswith((".png", ".jpg")))


def load_run(path):
    """Opens a run folder (docs/outputs.md) and returns a Run: .series, .cells(k), .adjacency(k)
    (pandas DataFrames), .summary, .scene (dicts), .times, .outputs, .checkpoint(k), .vtu(k)
    (Tissues), .frames. Raises FileNotFoundError when the folder is not a run folder."""
    return Run(path)

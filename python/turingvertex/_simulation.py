"""tv.Simulation: a run you step from Python (the library's tv::Simulation, src/run/simulation.h)."""

import os

import numpy as np

from . import _core
from ._scene import _value, scene_text

if not getattr(_core, "_have_simulation", False):
    raise ImportError("this build of turingvertex has no Simulation (src/run/simulation.h was not there)")


class Simulation:
    """A scene run step by step, exactly as ``turingvertex run`` runs it.

    scene: a path to a scene file, the word 'default' (the built-in scene), TOML text, or a dict
        of sections, e.g. ``{'run': {'t_end': 20.0}, 'tissue': {'kind': 'vesicle', 'cells': 100},
        'mechanics': {}, 'turing': {}, 'growth': {'mode': 'activator'}, 'division': {}}``
        (an empty dict switches a module on with its defaults; keys: docs/model.md). The scene is
        checked by the library's schema: a bad key raises InvalidInput naming it.
    out: the run folder to write (series.csv, cells_NNNN.csv, checkpoints, frames, summary.json,
        as the CLI does); None (default) writes nothing (checkpoint() still writes when asked).
    set: overrides {'section.key': value} like the CLI's ``--set section.key=value``.
    quiet: no progress line on stderr (default True).
    overwrite: allow writing into a non-empty `out` folder (the CLI's --overwrite).

    The same scene advanced here in any pieces takes the same steps as the CLI run and gives
    bit-identical numbers. A tripped guard (blow-up, inverted cell) ends the run: step() and
    advance() then raise SimulationError with the library's message (and summary.json says
    "failed" when `out` is set). Use it as a context manager, or call finish(), to write the
    final summary. Relative paths in the scene (tissue.path, ...) are taken from the current
    directory, as by the CLI.
    """

    def __init__(self, scene, out=None, *, set=None, quiet=True, overwrite=False):
        text, source, _ = scene_text(scene)
        if text is None:  # 'default'
            text, source = _core._default_scene_text(), "<default scene>"
        overrides = []
        for k, v in (set or {}).items():
            overrides.append(f"{k}={v if isinstance(v, str) else _value(v, k)}")
        if out is not None:
            out = os.fspath(out)
        self._sim = _core._Simulation(text, source, out, overrides, bool(quiet), bool(overwrite))
        self.source = source
        self._check()

    def __repr__(self):
        return f"<turingvertex.Simulation {self.source!r}: t = {self.time:g} of {self.t_end:g}, {self.status}>"

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.finish()
        return False

    def _check(self):
        if self._sim.status == "failed":
            self.finish()
            raise _core.SimulationError(self._sim.error)

    @property
    def time(self):
        """Model time reached."""
        return self._sim.time

    @property
    def t_end(self):
        """The scene's run.t_end: step() and advance() stop there."""
        return self._sim.t_end

    @property
    def status(self):
        """'running', 'ok' (t_end or run.stop_cells reached), 'stopped' or 'failed' (see error)."""
        return self._sim.status

    @property
    def error(self):
        """The message that stopped a failed run ('' otherwise)."""
        return self._sim.error

    @property
    def dir(self):
        """The run folder ('' when out=None)."""
        return self._sim.dir

    @property
    def scene(self):
        """The resolved scene (every key with its value) as TOML text, as the run folder's
        scene.toml."""
        return self._sim.resolved_scene

    def step(self):
        """One coupling step (run.dt; a chemistry-only scene steps from output to output), then
        the stages and outputs due. Returns False once t_end (or run.stop_cells) is reached.
        Raises SimulationError when a guard stopped the run."""
        more = self._sim.step()
        self._check()
        return more

    def advance(self, t):
        """Steps until time >= t (whole steps: it may pass t by less than one step) or t_end.
        Returns False once the run has ended. Raises SimulationError when a guard stopped it.
        Ctrl-C is seen between calls: advance in pieces to keep a long run interruptible."""
        more = self._sim.advance_to(float(t))
        self._check()
        return more

    def run(self):
        """Advances to t_end and finishes; returns the result dict (exit_code, dir, error)."""
        self.advance(self.t_end)
        return self.finish()

    def tissue(self):
        """A snapshot of the current tissue (a Tissue: points, cells, volumes, species, ...)."""
        return self._sim.tissue()

    def concentration(self, species):
        """Concentration rho = m / v of a species ('A', 'I') per cell, in the current cell order."""
        return self._sim.concentration(species)

    def set_concentration(self, species, values):
        """Sets a species' concentration per cell (molecules m = rho v with the current volumes).
        values: one finite value >= 0 per cell. Raises InvalidInput otherwise."""
        self._sim.set_concentration(species, np.asarray(values, dtype=np.float64))

    def checkpoint(self, path):
        """Writes the exact restart state now (tissue, clock, module state, random streams) as a
        checkpoint: a scene with tissue.kind = "checkpoint", tissue.path = path continues it with
        the same steps."""
        self._sim.checkpoint(os.fspath(path))

    def finish(self):
        """Ends the run: the final outputs and summary.json (when writing files). Returns
        {'exit_code', 'dir', 'error'}. Once; later calls return the same result."""
        return self._sim.finish()

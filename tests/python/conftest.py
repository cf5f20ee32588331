"""Shared set-up of the Python tests (tests/python, run by ctest as Python.test_*).

The module comes from PYTHONPATH (ctest sets build/python); without it every test is skipped
with a message saying how to build it. TV_BINARY is the CLI the tests compare against.
"""

import os
import subprocess
import sys

import pytest

# Absolute module paths, so that subprocesses (the example script, the notebook's kernel) that run
# in another directory import the same build.
if os.environ.get("PYTHONPATH"):
    os.environ["PYTHONPATH"] = os.pathsep.join(os.path.abspath(p) for p in os.environ["PYTHONPATH"].split(os.pathsep) if p)
    sys.path[:0] = [p for p in os.environ["PYTHONPATH"].split(os.pathsep) if p not in sys.path]

SOURCE_DIR = os.environ.get("TV_SOURCE_DIR", os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..")))
BINARY = os.environ.get("TV_BINARY", os.path.join(SOURCE_DIR, "build", "turingvertex"))

try:
    import turingvertex  # noqa: F401

    _IMPORT_ERROR = None
except ImportError as e:  # not built, or PYTHONPATH not set
    if os.environ.get("TV_REQUIRE_MODULE"):  # ctest: the module was built, so not importing it is a failure
        raise
    _IMPORT_ERROR = e
    collect_ignore_glob = ["test_*.py"]

SKIP_MESSAGE = (
    "turingvertex Python tests skipped: the module is not importable ({}); build it with scripts/setup.sh "
    "(TV_PYTHON=ON, needs python3-dev and pybind11-dev) and run with PYTHONPATH=build/python"
)


def pytest_report_header(config):
    if _IMPORT_ERROR is not None:
        return SKIP_MESSAGE.format(_IMPORT_ERROR)
    return f"turingvertex {turingvertex.__version__} from {os.path.dirname(turingvertex.__file__)}"


def cli(*args, check=True):
    """Runs the turingvertex program; returns the CompletedProcess (text)."""
    r = subprocess.run([BINARY, *map(str, args)], capture_output=True, text=True, cwd=SOURCE_DIR)
    if check and r.returncode != 0:
        raise AssertionError(f"turingvertex {' '.join(map(str, args))} exited {r.returncode}:\n{r.stderr}")
    return r


def source(*parts):
    return os.path.join(SOURCE_DIR, *parts)


# A small coupled-free chemistry run: a 40-cell sheet, Gierer-Meinhardt, four outputs. Made once
# per test file by the CLI (about 0.1 s), read by the load_run tests.
SMALL_SCENE = """
[run]
name = "small"
t_end = 3.0
seed = 7
[tissue]
kind = "sheet"
cells = 40
[turing]
chi = 0.1
integrator = "ros2"
dt = 1.0
[output]
every = 1.0
"""


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    d = tmp_path_factory.mktemp("small")
    scene = d / "small.toml"
    scene.write_text(SMALL_SCENE)
    out = d / "run"
    cli("run", scene, "--out", out, "--quiet")
    return str(out)


sys.path.insert(0, os.path.dirname(__file__))

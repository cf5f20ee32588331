"""pip's entry: builds the turingvertex module with the project's CMake set-up and packages it.

    python3 -m venv --system-site-packages VENV && VENV/bin/pip install --no-build-isolation .

The module is built in build/ (or $TV_BUILD_DIR) by `cmake --build ... --target tv_python`, with
the same interpreter pip runs (so the extension matches it). docs/python.md says why
--no-build-isolation (offline) and a venv (Debian's PEP 668).
"""

import os
import shutil
import subprocess
import sys

from setuptools import Distribution, setup
from setuptools.command.build_py import build_py

ROOT = os.path.dirname(os.path.abspath(__file__))
os.makedirs(os.path.join(ROOT, "build", "pip"), exist_ok=True)  # setuptools' own files, out of the source tree


class BuildWithCMake(build_py):
    def run(self):
        build = os.path.abspath(os.environ.get("TV_BUILD_DIR", os.path.join(ROOT, "build")))
        if not os.path.exists(os.path.join(build, "build.ninja")) and not os.path.exists(os.path.join(build, "Makefile")):
            gen = ["-G", "Ninja"] if shutil.which("ninja") else []
            subprocess.check_call(["cmake", "-S", ROOT, "-B", build, *gen, "-DCMAKE_BUILD_TYPE=Release",
                                   "-DTV_PYTHON=ON", f"-DPython_EXECUTABLE={sys.executable}"])
        subprocess.check_call(["cmake", "--build", build, "--target", "tv_python", "-j", str(os.cpu_count() or 1)])
        src = os.path.join(build, "python", "turingvertex")
        dst = os.path.join(self.build_lib, "turingvertex")
        shutil.rmtree(dst, ignore_errors=True)
        shutil.copytree(src, dst, ignore=shutil.ignore_patterns("__pycache__"))


class BinaryDistribution(Distribution):
    def has_ext_modules(self):
        return True  # a platform wheel: the package holds a compiled module


setup(
    packages=["turingvertex"],
    package_dir={"turingvertex": "python/turingvertex"},
    cmdclass={"build_py": BuildWithCMake},
    distclass=BinaryDistribution,
    options={"build": {"build_base": os.path.join("build", "pip")}, "egg_info": {"egg_base": os.path.join("build", "pip")}},
)

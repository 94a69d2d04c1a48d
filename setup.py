"""Builds sarad._core with the project's CMake (the rest is in pyproject.toml).

The extension is configured without LibTorch (-DSARAD_WITH_TORCH=OFF) for the interpreter
that runs the build, in build-pip (CMAKE_BUILD_PARALLEL_LEVEL sets the jobs, default: all CPUs):
beside build/ and build-light/, at the same depth, so that ccache (which keys on paths relative
to the build directory, CMakeLists.txt) serves it the objects they compiled alike.
"""

from __future__ import annotations

import os
import pathlib
import shutil
import subprocess
import sys

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

SOURCE = pathlib.Path(__file__).resolve().parent


class CMakeBuild(build_ext):
    def build_extension(self, ext: Extension) -> None:
        build = SOURCE / "build-pip"
        layout = build / "python"
        jobs = os.environ.get("CMAKE_BUILD_PARALLEL_LEVEL", str(os.cpu_count() or 1))
        subprocess.run(["cmake", "-S", str(SOURCE), "-B", str(build), "-DCMAKE_BUILD_TYPE=Release",
                        "-DSARAD_WITH_TORCH=OFF", "-DSARAD_PYTHON=ON", f"-DPython_EXECUTABLE={sys.executable}",
                        f"-DSARAD_PYTHON_DIR={layout}"], check=True)
        subprocess.run(["cmake", "--build", str(build), "--target", "sarad_python", "-j", jobs], check=True)
        built = next((layout / "sarad").glob("_core*.so"))
        target = pathlib.Path(self.get_ext_fullpath(ext.name))
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(built, target)


setup(
    ext_modules=[Extension("sarad._core", sources=[])],
    cmdclass={"build_ext": CMakeBuild},
    options={"build": {"build_base": "build-pip/setuptools"}},
)

"""Shared setup of the Python tests (run by ctest; see tests/CMakeLists.txt).

The released packages the tests compare against (gymnasium, highway-env, Stable-Baselines3)
come from pip on a user's machine and from ../shared/third_party/python in CI: that folder is
appended to sys.path when it exists. A missing package skips its tests with the pip command
that installs it, unless SARAD_PYTHON_DEPS_REQUIRED=1 (CI) turns the skip into a failure.
"""

from __future__ import annotations

import importlib
import os
import pathlib
import subprocess
import sys

import pytest

SOURCE = pathlib.Path(__file__).resolve().parents[2]
THIRD_PARTY = SOURCE.parent / "shared" / "third_party" / "python"
if THIRD_PARTY.is_dir() and str(THIRD_PARTY) not in sys.path:
    sys.path.append(str(THIRD_PARTY))


def _has_avx512() -> bool:
    try:
        return " avx512f " in pathlib.Path("/proc/cpuinfo").read_text().replace("\n", " ")
    except OSError:
        return False


# On an AVX-512 machine numpy's SVML sin, tan, arcsin, ... and OpenBLAS's AVX-512 dot (np.linalg.norm,
# lane coordinates) differ from glibc's libm and plain x*x + y*y in the last bit; sarad and the
# recordings use those (docs/spec/index.md, Numerics: an AVX2 machine). Set before anything imports
# numpy, these keep highway-env on the AVX2 paths: where its dynamics amplify rounding (roundabout's
# nearly stopped ego steering hard left and right) the last bit grows past the 1e-6 the tests allow.
if _has_avx512():
    os.environ.setdefault("NPY_DISABLE_CPU_FEATURES", "AVX512F AVX512CD AVX512_SKX AVX512_CLX AVX512_CNL AVX512_ICL")
    os.environ.setdefault("OPENBLAS_CORETYPE", "Haswell")
os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")

# ctest reports a test that exits with this status as skipped (tests/CMakeLists.txt).
SKIP_STATUS = 77

PIP_NAMES = {"highway_env": "highway-env==1.12.1", "stable_baselines3": "stable-baselines3==2.4.1"}


def require(module: str):
    """The module, or a skip naming the pip command (a failure in CI)."""
    try:
        return importlib.import_module(module)
    except ImportError as e:
        message = f"{module} is missing ({e}): pip install {PIP_NAMES.get(module, module)}"
        if os.environ.get("SARAD_PYTHON_DEPS_REQUIRED") == "1":
            pytest.fail(message)
        pytest.skip(message)


def pytest_configure(config) -> None:
    """Without gymnasium nothing here can run (the package needs it): skip the file as a whole."""
    try:
        importlib.import_module("gymnasium")
    except ImportError as e:
        message = f"gymnasium is missing ({e}): pip install 'gymnasium>=1.0.0'"
        if os.environ.get("SARAD_PYTHON_DEPS_REQUIRED") == "1":
            raise pytest.UsageError(message) from None
        pytest.exit(message, returncode=SKIP_STATUS)


def sarad_binary() -> pathlib.Path:
    """The CLI the tests compare against (SARAD_BINARY, set by ctest)."""
    path = os.environ.get("SARAD_BINARY")
    if not path:
        pytest.skip("SARAD_BINARY is not set (run the Python tests through ctest)")
    return pathlib.Path(path)


def training_binary() -> pathlib.Path:
    """sarad_binary() for the commands beyond sim and bench (collect, eval, fit-predictor): a build
    configured with -DSARAD_WITH_TORCH=OFF has none, and the tests that need them skip there."""
    if os.environ.get("SARAD_WITH_TORCH") == "0":  # tests/CMakeLists.txt: $<BOOL:${SARAD_WITH_TORCH}>
        pytest.skip("this build has the simulator commands only (-DSARAD_WITH_TORCH=OFF)")
    return sarad_binary()


@pytest.fixture(scope="session")
def predictor(tmp_path_factory) -> pathlib.Path:
    """A GBDT+LR predictor for the sarad preset, fitted by the CLI on a small collection."""
    binary = training_binary()
    work = tmp_path_factory.mktemp("predictor")
    subprocess.run([binary, "collect", "--env", "sarad", "--policy", "mixed", "--per-class", "400", "--seed", "3",
                    "--out", work / "data"], check=True, capture_output=True)
    subprocess.run([binary, "fit-predictor", "--kind", "gbdt-lr", "--data", work / "data", "--out",
                    work / "gbdt-lr.bin"], check=True, capture_output=True)
    return work / "gbdt-lr.bin"

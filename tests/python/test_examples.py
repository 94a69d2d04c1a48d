"""Each example runs as written, with a tiny budget."""

from __future__ import annotations

import os
import pathlib
import subprocess
import sys

from conftest import SOURCE, require

EXAMPLES = SOURCE / "examples" / "python"


def run_example(name: str, *args: str) -> str:
    # the examples see what the tests see: the built package and the third-party folder
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in sys.path if p)}
    done = subprocess.run([sys.executable, str(EXAMPLES / name), *args], capture_output=True, text=True, timeout=600,
                          env=env)
    assert done.returncode == 0, done.stderr
    return done.stdout


def test_sb3_dqn():
    require("stable_baselines3")
    out = run_example("sb3_dqn.py", "--steps", "300", "--episodes", "2")
    assert "trained 300 steps" in out and "greedy: total reward" in out


def test_vector_loop():
    out = run_example("vector_loop.py", "--envs", "4", "--threads", "2", "--steps", "400")
    assert "400 env steps" in out and "episodes ended" in out


def test_shielded_agent(predictor: pathlib.Path):
    out = run_example("shielded_agent.py", str(predictor), "--episodes", "2")
    assert "random agent + shield" in out and "interventions in" in out

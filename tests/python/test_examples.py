"""Each example runs as written, with a tiny budget."""

from __future__ import annotations

import json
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


def test_sb3_her_parking():
    require("stable_baselines3")
    # past the first 500 steps, so that HER relabels goals with the env's compute_reward
    out = run_example("sb3_her_parking.py", "--steps", "520", "--episodes", "1")
    result = json.loads(out.strip().splitlines()[-1])
    assert result["env"] == "sarad/parking-v0" and result["steps"] == 520 and result["episodes"] == 1
    assert 0 <= result["success_rate"] <= 1 and result["train_s"] > 0

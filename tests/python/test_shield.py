"""The shield from Python against `sarad eval --shield all`, and its bad input."""

from __future__ import annotations

import json
import pathlib
import subprocess

import numpy as np
import pytest

import sarad
from conftest import training_binary
from sarad.expert import RuleExpert
from sarad.safety import Shield, ShieldWrapper

EPISODES, SEED = 4, 1_000_000


def cli_eval(predictor: pathlib.Path, threshold: float) -> dict:
    out = subprocess.run([training_binary(), "eval", "--policy", "rule", "--lookahead", "2", "--env", "sarad",
                          "--shield", "all", "--predictor", predictor, "--threshold", str(threshold),
                          "--episodes", str(EPISODES), "--seed", str(SEED)], check=True, capture_output=True, text=True)
    return json.loads(out.stdout)


@pytest.mark.parametrize("threshold", [0.5, 0.2])
def test_the_wrapper_intervenes_as_sarad_eval_does(predictor, threshold):
    expected = cli_eval(predictor, threshold)
    shield = Shield.load(predictor, threshold=threshold)
    env = ShieldWrapper(sarad.make("sarad-v0"), shield)
    expert = RuleExpert(lookahead=2)
    by_reason = {"emergency braking": 0, "lane keeping": 0, "lowest risk": 0}
    totals, collisions = [], 0
    for episode in range(EPISODES):
        env.reset(seed=SEED + episode)
        total = 0.0
        while True:
            _, reward, terminated, truncated, info = env.step(expert.act(env))
            total += reward
            if info["shield"]["intervened"]:
                by_reason[info["shield"]["reason"]] += 1
            if terminated or truncated:
                collisions += info["crashed"]
                break
        totals.append(total)
    cli = expected["shield"]
    assert shield.stats["screened"] == cli["screened"]
    assert shield.stats["interventions"] == cli["interventions"] == sum(by_reason.values())
    assert by_reason == {"emergency braking": cli["by_reason"]["emergency_braking"],
                         "lane keeping": cli["by_reason"]["lane_keeping"],
                         "lowest risk": cli["by_reason"]["lowest_risk"]}
    assert np.mean(totals) == pytest.approx(expected["mean_total_reward"]["mean"], abs=1e-9)
    assert collisions / EPISODES == pytest.approx(expected["collision_rate"]["mean"])
    if threshold == 0.2:
        assert cli["interventions"] > 0  # the comparison covered real interventions


def test_risk_and_screen_agree(predictor):
    shield = Shield.load(predictor, threshold=0.0)
    env = sarad.make("sarad-v0")
    env.reset(seed=8)
    for action in range(5):
        risk = shield.risk(env, action)
        assert 0.0 <= risk <= 1.0
        executed, screened_risk, reason = shield.screen(env, action)
        assert screened_risk == pytest.approx(risk)
        assert (executed != action) == (reason != "")


def test_missing_corrupt_and_mismatched_predictors_raise(predictor, tmp_path):
    with pytest.raises(FileNotFoundError, match="missing predictor"):
        Shield.load(tmp_path / "nothing.bin")
    corrupt = tmp_path / "corrupt.bin"
    corrupt.write_bytes(predictor.read_bytes()[:100])
    with pytest.raises(ValueError, match="corrupt.bin"):
        Shield.load(corrupt)
    shield = Shield.load(predictor)
    with pytest.raises(ValueError, match="made for"):
        shield.risk(sarad.make("highway-v0"), 1)  # another observation layout
    with pytest.raises(TypeError, match="expected a sarad env"):
        ShieldWrapper(object(), shield)
    with pytest.raises(ValueError, match="is not one of 0..4"):
        shield.screen(sarad.make("sarad-v0"), 9)


def test_the_neural_predictor_is_refused_naming_libtorch(predictor):
    neural = predictor.parent / "models" / "neural.bin"  # in a folder fit-predictor creates
    subprocess.run([training_binary(), "fit-predictor", "--kind", "neural", "--epochs", "1", "--data",
                    predictor.parent / "data", "--out", neural], check=True, capture_output=True)
    with pytest.raises(ValueError, match="neural collision predictor needs LibTorch"):
        Shield.load(neural)


def test_a_run_directory_without_config_is_refused(tmp_path):
    with pytest.raises(ValueError, match="not a run directory"):
        Shield.load(tmp_path)


def test_the_rule_expert_decides_as_sarad_eval_does():
    """RuleExpert is the library's policy: its default lookahead and decisions are `sarad eval --policy rule`'s."""
    out = subprocess.run([training_binary(), "eval", "--policy", "rule", "--env", "sarad", "--episodes", "2",
                          "--seed", str(SEED)], check=True, capture_output=True, text=True)
    expected = json.loads(out.stdout)
    expert = RuleExpert()
    assert expert.lookahead == sarad._core.RULE_EXPERT_LOOKAHEAD
    env = sarad.make("sarad-v0")
    totals = []
    for episode in range(2):
        env.reset(seed=SEED + episode)
        total = 0.0
        while True:
            decision = expert.decide(env)
            assert decision["source"] == "expert" and decision["risk"] is None and decision["note"]
            _, reward, terminated, truncated, _ = env.step(decision["action"])
            total += reward
            if terminated or truncated:
                break
        totals.append(total)
    assert np.mean(totals) == pytest.approx(expected["mean_total_reward"]["mean"], abs=1e-9)

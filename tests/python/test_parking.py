"""parking-v0, parking-ActionRepeat-v0, parking-parked-v0: sarad against highway-env 1.12.1's ParkingEnv
itself, live (random continuous actions, the dict observation), compute_reward on random batches, the
env checkers and the config's errors.

highway-env's parking runs at tens of steps a second: each live case is capped at
SARAD_PARKING_LIVE_STEPS policy steps (default 30; its episodes run to 500)."""

from __future__ import annotations

import os
import random
import warnings

import gymnasium
from gymnasium.utils.env_checker import check_env
import numpy as np
import pytest

import sarad
from conftest import require

IDS = ["parking-v0", "parking-ActionRepeat-v0", "parking-parked-v0"]
CASES = 3
STEPS = int(os.environ.get("SARAD_PARKING_LIVE_STEPS", "30"))
KEYS = ["observation", "achieved_goal", "desired_goal"]


def random_config(rng: random.Random) -> dict:
    """The default config, or one with the keys ParkingEnv reads drawn anew (parking-v0 only: the
    subclasses upstream take no config)."""
    if rng.random() < 0.3:
        return {}
    config = {
        "vehicles_count": rng.choice([0, 5, 30]),
        "collision_reward": rng.choice([-5, -1]),
        "success_goal_reward": rng.choice([0.12, 0.3]),
        "reward_weights": rng.choice([[1, 0.3, 0, 0, 0.02, 0.02], [1, 1, 0.1, 0.1, 0.1, 0.1]]),
        "add_walls": rng.choice([True, False]),
        "policy_frequency": rng.choice([5, 1, 3]),
        "duration": rng.choice([100, 3]),
    }
    if rng.random() < 0.4:
        features = rng.choice([["x", "y", "vx", "vy", "cos_h", "sin_h"], ["presence", "x", "y", "cos_h"]])
        config["observation"] = {"type": "KinematicsGoal", "features": features,
                                 "scales": [rng.choice([1, 10, 100]) for _ in features], "normalize": False}
    return config


def expect_same_observation(got: dict, want: dict, at: str) -> None:
    assert list(got) == KEYS and list(want) == KEYS, at
    for key in KEYS:
        assert got[key].shape == want[key].shape, f"{at} {key}"
        np.testing.assert_allclose(got[key], want[key], atol=1e-6, rtol=0, err_msg=f"{at} {key}")


def episode_alongside(env_id: str, config: dict, seed: int, rng: random.Random) -> None:
    require("highway_env")
    ours = sarad.make(env_id, config=config)
    theirs = gymnasium.make(env_id, config=config) if config else gymnasium.make(env_id)
    where = f"{env_id} (seed {seed}, config {config})"
    obs, info = ours.reset(seed=seed)
    expected, expected_info = theirs.reset(seed=seed)
    expect_same_observation(obs, expected, f"{where} reset")
    assert info["is_success"] == expected_info["is_success"], where
    for step in range(STEPS):
        # uniform in the box, now and then beyond it (clipped by ContinuousAction)
        bound = 1.5 if rng.random() < 0.2 else 1.0
        action = np.array([rng.uniform(-bound, bound), rng.uniform(-bound, bound)], dtype=np.float32)
        got, want = ours.step(action), theirs.step(action)
        at = f"{where} step {step}"
        expect_same_observation(got[0], want[0], at)
        assert got[1] == pytest.approx(want[1], abs=1e-6), at
        assert got[2:4] == want[2:4], at
        info, expected_info = got[4], want[4]
        assert sorted(info) == sorted(expected_info) == ["action", "crashed", "is_success", "speed"], at
        assert info["speed"] == pytest.approx(expected_info["speed"], abs=1e-6), at
        assert info["crashed"] == expected_info["crashed"], at
        assert info["is_success"] == expected_info["is_success"], at
        np.testing.assert_array_equal(info["action"], expected_info["action"], err_msg=at)
        assert ours.unwrapped.compute_reward(got[0]["achieved_goal"], got[0]["desired_goal"], info) == pytest.approx(
            theirs.unwrapped.compute_reward(want[0]["achieved_goal"], want[0]["desired_goal"], expected_info),
            abs=1e-6), at
        if got[2] or got[3]:
            return


@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize("case", range(CASES))
def test_every_step_equals_highway_env(env_id, case):
    rng = random.Random(case)
    config = random_config(rng) if env_id == "parking-v0" else {}
    episode_alongside(env_id, config, rng.randrange(10_000), rng)


@pytest.mark.parametrize("weights", [None, [1, 1, 0.5, 0.5, 0.1, 0.1]])
def test_compute_reward_on_batches_equals_highway_env(weights):
    require("highway_env")
    config = {"reward_weights": weights} if weights else {}
    ours = sarad.make("parking-v0", config=config).unwrapped
    theirs = gymnasium.make("parking-v0", config=config).unwrapped
    rng = np.random.default_rng(0)
    for batch in [1, 7, 256]:
        achieved, desired = rng.normal(size=(batch, 6)), rng.normal(size=(batch, 6))
        infos = np.array([{} for _ in range(batch)])
        got = ours.compute_reward(achieved, desired, infos)
        assert got.shape == (batch,)
        np.testing.assert_allclose(got, theirs.compute_reward(achieved, desired, infos), atol=1e-12, rtol=0)
    single = ours.compute_reward(achieved[0], desired[0], {})
    assert np.ndim(single) == 0 and single == pytest.approx(theirs.compute_reward(achieved[0], desired[0], {}))


@pytest.mark.parametrize("env_id", IDS)
def test_env_checkers_pass(env_id):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(sarad.make(env_id).unwrapped, skip_render_check=True)
    sb3 = require("stable_baselines3.common.env_checker")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sb3.check_env(sarad.make(env_id).unwrapped, warn=True)


def test_spaces_info_and_goal_reward():
    env = sarad.make("parking-v0")
    assert isinstance(env.unwrapped, sarad.GoalEnv)
    assert set(env.observation_space.spaces) == set(KEYS)
    assert env.observation_space["desired_goal"].shape == (6,)
    obs, info = env.reset(seed=0)
    assert list(obs) == KEYS and obs["observation"].dtype == np.float32
    assert "rewards" not in info and info["is_success"] is False
    np.testing.assert_array_equal(obs["observation"], obs["achieved_goal"])
    assert obs["desired_goal"][2] == 0 and obs["desired_goal"][3] == 0  # the goal is at rest
    obs, reward, _, _, info = env.step(np.zeros(2, dtype=np.float32))
    assert reward == pytest.approx(env.unwrapped.compute_reward(obs["achieved_goal"], obs["desired_goal"], info), abs=1e-6)


def test_the_config_names_what_parking_does_not_read():
    with pytest.raises(ValueError, match="lanes_count: not read by parking-v0"):
        sarad.make("parking-v0", config={"lanes_count": 2})
    with pytest.raises(ValueError, match="one scale per feature"):
        sarad.make("parking-v0", config={"observation": {"type": "KinematicsGoal", "features": ["x"], "scales": [1, 2]}})
    with pytest.raises(ValueError, match="KinematicsGoal"):
        sarad.make("parking-v0", config={"observation": {"type": "Kinematics"}})

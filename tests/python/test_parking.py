"""parking-v0, parking-ActionRepeat-v0, parking-parked-v0: sarad against highway-env 1.12.1's ParkingEnv
itself, live (the scene of a reset, the dict observation), compute_reward on random batches against
highway-env's, and the config's errors."""

from __future__ import annotations

import random

import gymnasium
import numpy as np
import pytest

import sarad
from conftest import require

# not registered yet (their step waits for ContinuousAction): the classes themselves
CLASSES = {"parking-v0": sarad.ParkingEnv, "parking-ActionRepeat-v0": sarad.ParkingActionRepeatEnv,
           "parking-parked-v0": sarad.ParkingParkedEnv}
IDS = list(CLASSES)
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


def test_every_reset_equals_highway_env():
    """The scene of a reset (the dict observation, is_success) for random seeds and configs."""
    require("highway_env")
    rng = random.Random(0)
    for case in range(6):
        env_id = IDS[case % 3]
        config = random_config(rng) if env_id == "parking-v0" else {}
        seed = rng.randrange(10_000)
        ours = CLASSES[env_id](config=config)
        theirs = gymnasium.make(env_id, config=config) if config else gymnasium.make(env_id)
        obs, info = ours.reset(seed=seed)
        expected, expected_info = theirs.reset(seed=seed)
        expect_same_observation(obs, expected, f"{env_id} seed {seed} config {config}")
        assert info["is_success"] == expected_info["is_success"]


@pytest.mark.parametrize("weights", [None, [1, 1, 0.5, 0.5, 0.1, 0.1]])
def test_compute_reward_on_batches_equals_highway_env(weights):
    require("highway_env")
    config = {"reward_weights": weights} if weights else {}
    ours = sarad.ParkingEnv(config=config)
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


def test_spaces_info_and_goal_reward():
    env = sarad.ParkingEnv()
    assert isinstance(env, sarad.GoalEnv)
    assert set(env.observation_space.spaces) == set(KEYS)
    assert env.observation_space["desired_goal"].shape == (6,)
    obs, info = env.reset(seed=0)
    assert list(obs) == KEYS and obs["observation"].dtype == np.float32
    assert "rewards" not in info and info["is_success"] is False
    np.testing.assert_array_equal(obs["observation"], obs["achieved_goal"])
    assert obs["desired_goal"][2] == 0 and obs["desired_goal"][3] == 0  # the goal is at rest
    assert env.compute_reward(obs["achieved_goal"], obs["desired_goal"], info) == pytest.approx(
        -np.sqrt(0.26 + 0.3 * 0.14 + 0.02 * (abs(obs["achieved_goal"][4]) + abs(obs["achieved_goal"][5] - 1))), abs=1e-6)


def test_the_config_names_what_parking_does_not_read():
    with pytest.raises(ValueError, match="lanes_count: not read by parking-v0"):
        sarad.ParkingEnv(config={"lanes_count": 2})
    with pytest.raises(ValueError, match="one scale per feature"):
        sarad.ParkingEnv(config={"observation": {"type": "KinematicsGoal", "features": ["x"], "scales": [1, 2]}})
    with pytest.raises(ValueError, match="KinematicsGoal"):
        sarad.ParkingEnv(config={"observation": {"type": "Kinematics"}})


def test_a_step_is_refused_until_continuous_action_lands():
    env = sarad.ParkingEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError, match="parking-v0 is driven by ContinuousAction values"):
        env.step(1)

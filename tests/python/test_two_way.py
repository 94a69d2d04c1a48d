"""two-way-v0: sarad against highway-env 1.12.1's TwoWayEnv itself, live, plus its API and config."""

from __future__ import annotations

import random

import gymnasium
import numpy as np
import pytest

import sarad
from conftest import require
from live import cases, episode_alongside

CASES = cases(15)
TERMS = ["high_speed_reward", "left_lane_reward"]


def random_config(rng: random.Random) -> dict:
    """The default config, or one with the keys TwoWayEnv reads drawn anew."""
    if rng.random() < 0.3:
        return {}
    config = {
        "high_speed_reward": rng.choice([0.8, 0.4, 1.0]),
        "left_lane_reward": rng.choice([0.2, 0, 0.5]),
        "collision_reward": rng.choice([0, -1]),  # in the defaults, never read
        "observation": {"type": "TimeToCollision", "horizon": rng.choice([5, 3, 10])},
    }
    if rng.random() < 0.4:
        config["action"] = {"type": "DiscreteMetaAction", "target_speeds": rng.choice([[20, 25, 30], [10, 20, 30, 40]])}
    if rng.random() < 0.3:
        config["simulation_frequency"], config["policy_frequency"] = rng.choice([(10, 2), (15, 3), (5, 1)])
    if rng.random() < 0.2:
        config["observation"] = {"type": "TimeToCollision"}  # horizon 10 by default
    return config


@pytest.mark.parametrize("case", range(CASES))
def test_every_step_equals_highway_env(case):
    rng = random.Random(case)
    config, seed = random_config(rng), rng.randrange(10_000)
    # overtaking on the oncoming lane now and then
    if not episode_alongside("two-way-v0", config, seed, rng, 20, TERMS):
        pytest.fail("the episode outlived the TimeLimit of 15 steps")


def test_reset_info_and_the_observation_space():
    env = sarad.make("two-way-v0")
    obs, info = env.reset(seed=0)
    assert list(info) == ["speed", "crashed", "action", "rewards"]
    assert info["rewards"] == {"high_speed_reward": 1.0, "left_lane_reward": 0.0} and info["speed"] == 30.0
    assert env.observation_space == gymnasium.spaces.Box(0.0, 1.0, (3, 3, 5), np.float32)
    assert obs.dtype == np.float32 and obs.shape == (3, 3, 5)
    np.testing.assert_array_equal(obs[:, 2], np.ones((3, 5)))  # beyond the rightmost lane


def test_default_config_holds_the_keys_two_way_env_reads():
    config = sarad.TwoWayEnv.default_config()
    for key, value in {"observation": {"type": "TimeToCollision", "horizon": 5}, "collision_reward": 0,
                       "left_lane_constraint": 1, "left_lane_reward": 0.2, "high_speed_reward": 0.8,
                       "simulation_frequency": 15, "policy_frequency": 1}.items():
        assert config[key] == value, key
    assert "lanes_count" not in config and "duration" not in config and "right_lane_reward" not in config
    highway_env = require("highway_env")
    assert set(config) <= set(highway_env.envs.TwoWayEnv.default_config())


def test_keys_it_does_not_read_are_errors():
    with pytest.raises(ValueError, match="lanes_count: not read by two-way-v0"):
        sarad.make("two-way-v0", config={"lanes_count": 3})
    with pytest.raises(ValueError, match="left_lane_reward: not read by highway-v0"):
        sarad.make("highway-v0", config={"left_lane_reward": 0.5})
    with pytest.raises(ValueError, match="observation.vehicles_count: not read by the TimeToCollision"):
        sarad.make("two-way-v0", config={"observation": {"type": "TimeToCollision", "vehicles_count": 5}})
    with pytest.raises(gymnasium.error.NameNotFound, match="did you mean 'sarad/two-way-v0'"):
        sarad.make("two-way-v1")


def test_time_to_collision_on_highway_equals_highway_env():
    require("highway_env")
    config = {"observation": {"type": "TimeToCollision", "horizon": 8}, "lanes_count": 3, "vehicles_count": 15}
    ours = sarad.make("highway-v0", config=config)
    theirs = gymnasium.make("highway-v0", config=config)
    assert ours.observation_space == theirs.observation_space
    np.testing.assert_array_equal(ours.reset(seed=4)[0], theirs.reset(seed=4)[0])
    for action in [3, 0, 1, 2, 4, 1, 0, 1]:
        got, want = ours.step(action), theirs.step(action)
        np.testing.assert_array_equal(got[0], want[0])
        if got[2] or got[3]:
            break

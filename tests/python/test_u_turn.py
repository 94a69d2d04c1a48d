"""u-turn-v0 and u-turn-v1: sarad against highway-env 1.12.1's UTurnEnv itself, live, plus its API and config."""

from __future__ import annotations

import random

import gymnasium
import numpy as np
import pytest

import sarad
from conftest import require
from live import cases, episode_alongside

CASES = cases(10)
TERMS = ["collision_reward", "left_lane_reward", "high_speed_reward", "on_road_reward"]


def random_config(rng: random.Random) -> dict:
    """The default config, or one with the keys UTurnEnv reads drawn anew."""
    if rng.random() < 0.3:
        return {}
    config = {
        "collision_reward": rng.choice([-1, -0.5]),
        "left_lane_reward": rng.choice([0.1, 0, 0.3]),
        "high_speed_reward": rng.choice([0.4, 1.0]),
        "reward_speed_range": rng.choice([[8, 24], [5, 20]]),
        "normalize_reward": rng.choice([True, False]),
        "duration": rng.choice([10, 6, 15]),
    }
    if rng.random() < 0.3:
        config["observation"] = {"type": "TimeToCollision", "horizon": rng.choice([16, 8])}
    return config


@pytest.mark.parametrize("env_id", ["u-turn-v0", "u-turn-v1"])
@pytest.mark.parametrize("case", range(CASES))
def test_every_step_equals_highway_env(env_id, case):
    rng = random.Random(case)
    config, seed = random_config(rng), rng.randrange(10_000)
    if not episode_alongside(env_id, config, seed, rng, 20, TERMS, compare_action=False):
        pytest.fail("the episode outlived its duration")


def test_keys_and_spaces():
    env = sarad.make("u-turn-v0")
    obs, info = env.reset(seed=0)
    assert obs.shape == (3, 3, 16) and list(info["rewards"]) == TERMS
    assert env.observation_space == gymnasium.spaces.Box(0.0, 1.0, (3, 3, 16), np.float32)
    with pytest.raises(ValueError, match="lanes_count: not read by u-turn-v0"):
        sarad.make("u-turn-v0", config={"lanes_count": 3})
    highway_env = require("highway_env")
    assert set(sarad.UTurnEnv.default_config()) <= set(highway_env.envs.UTurnEnv.default_config())
    assert sarad.UTurnV1Env.default_config() == {**sarad.UTurnEnv.default_config(),
                                                 "neighbour_vehicles_connected_lanes": True}

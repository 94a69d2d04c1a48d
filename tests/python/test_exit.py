"""exit-v0 and exit-v1: sarad against highway-env 1.12.1's ExitEnv itself, live, plus its API and config."""

from __future__ import annotations

import random
import warnings

import gymnasium
from gymnasium.utils.env_checker import check_env
import numpy as np
import pytest

import sarad
from conftest import require
from live import cases, episode_alongside

CASES = cases(10)
TERMS = ["collision_reward", "goal_reward", "high_speed_reward", "right_lane_reward"]
FEATURES = ["presence", "x", "y", "vx", "vy", "cos_h", "sin_h"]


def random_config(rng: random.Random) -> dict:
    """The default config, or one with the keys ExitEnv reads drawn anew."""
    if rng.random() < 0.3:
        return {}
    config = {
        "lanes_count": rng.choice([6, 3, 4]),
        "vehicles_count": rng.choice([20, 5, 30]),
        "vehicles_density": rng.choice([1.5, 1, 2.5]),
        "ego_spacing": rng.choice([2, 1]),
        "duration": rng.choice([18, 10, 30]),
        "collision_reward": rng.choice([0, -1]),
        "high_speed_reward": rng.choice([0.1, 0.5]),
        "right_lane_reward": rng.choice([0, 0.1]),
        "goal_reward": rng.choice([1, 2]),
        "reward_speed_range": rng.choice([[20, 30], [18, 26]]),
        "normalize_reward": rng.choice([True, False]),
    }
    if rng.random() < 0.3:
        config["action"] = {"type": "DiscreteMetaAction", "target_speeds": rng.choice([[18, 24, 30], [10, 20, 30, 40]])}
    if rng.random() < 0.4:
        config["observation"] = {
            "type": rng.choice(["ExitObservation", "ExitObservation", "Kinematics"]),
            "vehicles_count": rng.choice([15, 5]),
            "features": FEATURES,
            "clip": rng.choice([True, False]),
            "see_behind": rng.choice([True, False]),
            "absolute": rng.choice([True, False]),
        }
    return config


@pytest.mark.parametrize("env_id", ["exit-v0", "exit-v1"])
@pytest.mark.parametrize("case", range(CASES))
def test_every_step_equals_highway_env(env_id, case):
    rng = random.Random(case)
    config, seed = random_config(rng), rng.randrange(10_000)
    if not episode_alongside(env_id, config, seed, rng, 40, TERMS, compare_spaces=False):
        pytest.fail("the episode outlived its duration")


def test_keys_spaces_and_info():
    env = sarad.make("exit-v0")
    obs, info = env.reset(seed=0)
    assert obs.shape == (15, 7) and obs.dtype == np.float32
    assert list(info) == ["speed", "crashed", "action", "rewards"] and list(info["rewards"]) == TERMS
    assert info["speed"] == 25.0
    assert -1.31 < obs[0, 1] < -1.28  # the ego's x along the exit lane, (x - 400) / 200, unclipped
    _, _, _, _, info = env.step(1)
    assert list(info) == ["speed", "crashed", "action", "rewards", "is_success"] and info["is_success"] is False


def test_default_config_holds_the_keys_exit_env_reads():
    config = sarad.ExitEnv.default_config()
    for key, value in {"lanes_count": 6, "vehicles_count": 20, "vehicles_density": 1.5, "duration": 18,
                       "collision_reward": 0, "high_speed_reward": 0.1, "right_lane_reward": 0, "goal_reward": 1,
                       "normalize_reward": True, "simulation_frequency": 5, "scaling": 5}.items():
        assert config[key] == value, key
    assert config["action"]["target_speeds"] == [18, 24, 30]
    assert config["observation"]["type"] == "ExitObservation" and config["observation"]["features"] == FEATURES
    assert config["observation"]["clip"] is False
    highway_env = require("highway_env")
    theirs = highway_env.envs.exit_env.ExitEnv.default_config()
    assert set(config) <= set(theirs)
    assert sarad.ExitV1Env.default_config() == {**config, "neighbour_vehicles_connected_lanes": True}


def test_keys_it_does_not_read_and_bad_values_are_errors():
    with pytest.raises(ValueError, match="npc_collisions: not read by exit-v0"):
        sarad.make("exit-v0", config={"npc_collisions": False})
    with pytest.raises(ValueError, match="lanes_count 1"):
        sarad.make("exit-v0", config={"lanes_count": 1})
    with pytest.raises(ValueError, match="goal_reward: not read by highway-v0"):
        sarad.make("highway-v0", config={"goal_reward": 1})
    with pytest.raises(ValueError, match="ExitObservation"):
        sarad.make("highway-v0", config={"observation": {"type": "ExitObservation"}})
    with pytest.raises(gymnasium.error.NameNotFound, match="did you mean 'sarad/exit-v0'"):
        sarad.make("exti-v0")


# ExitObservation is unclipped (highway-env's exit config), so its x, y, vx and vy are
# unbounded, as in highway-env's own space: the checker's only advice is about that.
UNBOUNDED_ADVICE = "observation space minimum value is -infinity", "observation space maximum value is infinity"


@pytest.mark.parametrize("env_id", ["sarad/exit-v0", "sarad/exit-v1"])
def test_gymnasium_env_checker_passes_without_warnings_but_the_unbounded_observation(env_id):
    env = gymnasium.make(env_id)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    assert sorted(advice for advice in UNBOUNDED_ADVICE if any(advice in str(w.message) for w in caught)) == sorted(
        UNBOUNDED_ADVICE)
    assert [str(w.message) for w in caught if not any(advice in str(w.message) for advice in UNBOUNDED_ADVICE)] == []
    clipped = gymnasium.make(env_id, config={"observation": {"type": "ExitObservation", "clip": True}})
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(clipped.unwrapped)
    assert [str(w.message) for w in caught] == []

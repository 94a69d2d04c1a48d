"""merge-v0, merge-v1, merge-generic-v0 and merge-generic-v1: sarad against highway-env 1.12.1's MergeEnv and
MergeGenericEnv themselves, live, plus their API and config."""

from __future__ import annotations

import importlib
import random

import gymnasium
import pytest

import sarad
from conftest import require
from live import cases, episode_alongside

CASES = cases(12)
TERMS = ["collision_reward", "right_lane_reward", "high_speed_reward", "lane_change_reward", "merging_speed_reward"]


def random_config(rng: random.Random) -> dict:
    """The default config, or one with every reward key MergeEnv reads drawn anew."""
    if rng.random() < 0.4:
        return {}
    return {
        "collision_reward": rng.choice([-1, -0.5, -2]),
        "right_lane_reward": rng.choice([0.1, 0, 0.3]),
        "high_speed_reward": rng.choice([0.2, 0.4, 1.0]),
        "reward_speed_range": rng.choice([[20, 30], [15, 35]]),
        "merging_speed_reward": rng.choice([-0.5, -1, 0]),
        "lane_change_reward": rng.choice([-0.05, 0, -0.2]),
    }


def random_generic_config(rng: random.Random) -> dict:
    """MergeGenericEnv's default config, or one with its own keys (the road's size and traffic) and
    MergeEnv's reward keys drawn anew."""
    if rng.random() < 0.2:
        return {}
    config = {
        "lanes_count": rng.choice([1, 2, 3, 4]),
        "vehicles_count": rng.choice([0, 3, 6, 12]),
        "before_merge_length": rng.choice([60, 150, 220.5]),
        "converge_merge_length": rng.choice([40, 80, 130]),
        "parallel_merge_length": rng.choice([30, 80, 160]),
        "after_merge_length": rng.choice([90, 150, 300]),
    }
    if rng.random() < 0.5:
        config.update(random_config(rng) or {"merging_speed_reward": -1})
    return config


@pytest.mark.parametrize("env_id", ["merge-generic-v0", "merge-generic-v1"])
@pytest.mark.parametrize("case", range(CASES))
def test_every_step_of_the_generic_road_equals_highway_env(env_id, case):
    rng = random.Random(1000 + case)
    config, seed = random_generic_config(rng), rng.randrange(10_000)
    if not episode_alongside(env_id, config, seed, rng, 200, TERMS, compare_spaces=False):
        pytest.fail("the episode never ended")


@pytest.mark.parametrize("env_id", ["merge-v0", "merge-v1"])
@pytest.mark.parametrize("case", range(CASES))
def test_every_step_equals_highway_env(env_id, case):
    rng = random.Random(case)
    config, seed = random_config(rng), rng.randrange(10_000)
    # mostly keep going, so that episodes reach the ramp and its end
    if not episode_alongside(env_id, config, seed, rng, 200, TERMS, compare_spaces=False):
        pytest.fail("the episode never ended")


def test_reset_info_reports_the_sampled_action_and_its_terms():
    env = sarad.make("merge-v0")
    _, info = env.reset(seed=0)
    assert list(info) == ["speed", "crashed", "action", "rewards"]
    assert info["rewards"]["lane_change_reward"] == float(info["action"] in (0, 2))
    assert info["rewards"]["right_lane_reward"] == 1.0 and info["speed"] == 30.0


def test_default_config_holds_the_keys_merge_env_reads():
    config = sarad.MergeEnv.default_config()
    for key, value in {"collision_reward": -1, "right_lane_reward": 0.1, "high_speed_reward": 0.2,
                       "reward_speed_range": [20, 30], "merging_speed_reward": -0.5,
                       "lane_change_reward": -0.05, "simulation_frequency": 15, "policy_frequency": 1}.items():
        assert config[key] == value, key
    assert "lanes_count" not in config and "duration" not in config
    highway_env = require("highway_env")
    theirs = highway_env.envs.MergeEnv.default_config()
    assert set(config) <= set(theirs)
    assert config["neighbour_vehicles_connected_lanes"] is False
    assert sarad.MergeV1Env.default_config() == {**config, "neighbour_vehicles_connected_lanes": True}
    assert highway_env.envs.merge_env.ConnectedLaneMergeEnv.default_config()["neighbour_vehicles_connected_lanes"]


def test_keys_it_does_not_read_and_unknown_ids_are_errors():
    with pytest.raises(ValueError, match="lanes_count: not read by merge-v0"):
        sarad.make("merge-v0", config={"lanes_count": 3})
    with pytest.raises(ValueError, match="merging_speed_reward: not read by highway-v0"):
        sarad.make("highway-v0", config={"merging_speed_reward": -1})
    with pytest.raises(gymnasium.error.NameNotFound, match="did you mean 'sarad/merge-v0'"):
        sarad.make("merg-v0")


def test_generic_default_config_holds_the_keys_merge_generic_env_reads():
    config = sarad.MergeGenericEnv.default_config()
    for key, value in {"lanes_count": 2, "vehicles_count": 3, "before_merge_length": 150,
                       "converge_merge_length": 80, "parallel_merge_length": 80, "after_merge_length": 150,
                       "merging_speed_reward": -0.5, "lane_change_reward": -0.05}.items():
        assert config[key] == value, key
    assert "duration" not in config
    require("highway_env")
    theirs = importlib.import_module("highway_env.envs.merge_env").MergeGenericEnv.default_config()
    assert set(config) <= set(theirs)
    assert {k: v for k, v in theirs.items() if k in config and k not in ("observation", "action")} == {
        k: v for k, v in config.items() if k not in ("observation", "action")}
    assert sarad.MergeGenericV1Env.default_config() == {**config, "neighbour_vehicles_connected_lanes": True}


@pytest.mark.parametrize("key, value, message", [
    ("before_merge_length", -10, "before_merge_length: must be a finite number > 0, got -10"),
    ("converge_merge_length", 0, "converge_merge_length: must be a finite number > 0, got 0"),
    ("parallel_merge_length", "80", "parallel_merge_length: expected a number"),
    ("after_merge_length", 89.5, "after_merge_length: must be a finite number >= 90, got 89.5"),
    ("lanes_count", 0, "lanes_count: must be in \\[1, 100\\], got 0"),
    ("vehicles_count", -1, "vehicles_count: must be in \\[0, 10000\\], got -1"),
    ("duration", 10, "duration: not read by merge-generic-v0"),
])
def test_generic_bad_values_are_one_line_errors_naming_the_key(key, value, message):
    with pytest.raises(ValueError, match=message) as error:
        sarad.make("merge-generic-v0", config={key: value})
    assert "\n" not in str(error.value)


def test_generic_keys_are_not_read_by_merge_v0():
    with pytest.raises(ValueError, match="after_merge_length: not read by merge-v0"):
        sarad.make("merge-v0", config={"after_merge_length": 200})

"""roundabout-v0, roundabout-v1, roundabout-generic-v0 and roundabout-generic-v1: sarad against highway-env 1.12.1's
RoundaboutEnv and RoundaboutGenericEnv themselves, live, plus their API and config."""

from __future__ import annotations

import importlib
import random

import gymnasium
import numpy as np
import pytest

import sarad
from conftest import require
from live import cases, episode_alongside

CASES = cases(8)
TERMS = ["collision_reward", "high_speed_reward", "lane_change_reward", "on_road_reward"]


def random_config(rng: random.Random) -> dict:
    """The default config, or one with RoundaboutEnv's own keys drawn anew."""
    if rng.random() < 0.3:
        return {}
    config = {
        "collision_reward": rng.choice([-1, -0.5, -2]),
        "high_speed_reward": rng.choice([0.2, 0.4, 1.0]),
        "lane_change_reward": rng.choice([-0.05, 0, -0.2]),
        "incoming_vehicle_destination": rng.choice([None, 0, 1, 2]),
        "duration": rng.choice([11, 20, 40]),
        "normalize_reward": rng.choice([True, False]),
    }
    if rng.random() < 0.3:
        config["action"] = {"type": "DiscreteMetaAction", "target_speeds": rng.choice([[0, 8, 16], [0, 5, 10, 15]])}
    if rng.random() < 0.3:
        config["observation"] = {
            "type": "Kinematics",
            "absolute": rng.choice([True, False]),
            "vehicles_count": rng.choice([5, 8]),
            "features": ["presence", "x", "y", "vx", "vy", "cos_h", "sin_h"],
            "features_range": rng.choice([None, {"x": [-100, 100], "y": [-100, 100], "vx": [-15, 15], "vy": [-15, 15]}]),
            "see_behind": rng.choice([True, False]),
        }
    return config


def random_generic_config(rng: random.Random) -> dict:
    """RoundaboutGenericEnv's default config, or one with its own keys (the ring, the traffic) and
    RoundaboutEnv's drawn anew (every NPC's destination, Python's negative and clamped indices included)."""
    if rng.random() < 0.2:
        return {}
    config = {
        "roundabout_radius": rng.choice([12, 20, 31.5, 45]),
        "roundabout_lanes": rng.choice([1, 2, 3]),
        "vehicles_count": rng.choice([0, 5, 10, 16]),
    }
    if rng.random() < 0.6:
        config.update(random_config(rng))
        config["incoming_vehicle_destination"] = rng.choice([None, 0, 1, 2, 3, -1, -4, 7])
        config["duration"] = rng.choice([17, 25])
    return config


@pytest.mark.parametrize("env_id", ["roundabout-generic-v0", "roundabout-generic-v1"])
@pytest.mark.parametrize("case", range(CASES))
def test_every_step_of_the_generic_ring_equals_highway_env(env_id, case):
    rng = random.Random(1000 + case)
    config, seed = random_generic_config(rng), rng.randrange(10_000)
    if not episode_alongside(env_id, config, seed, rng, 100, TERMS, compare_spaces=False):
        pytest.fail("the episode never ended")


def assert_info_equal(got: dict, want: dict, where: str) -> None:
    assert got["speed"] == pytest.approx(want["speed"], abs=1e-6), where
    assert got["crashed"] == want["crashed"], where
    assert got["action"] == want["action"], where
    assert list(got["rewards"]) == list(want["rewards"]) == TERMS, where
    for term in TERMS:
        assert got["rewards"][term] == pytest.approx(float(want["rewards"][term]), abs=1e-6), f"{where} {term}"


@pytest.mark.parametrize("env_id", ["roundabout-v0", "roundabout-v1"])
@pytest.mark.parametrize("case", range(CASES))
def test_every_step_equals_highway_env(env_id, case):
    require("highway_env")
    rng = random.Random(case)
    config, seed = random_config(rng), rng.randrange(10_000)
    ours = sarad.make(env_id, config=config)
    theirs = gymnasium.make(env_id, config=config)
    obs, _ = ours.reset(seed=seed)
    expected, _ = theirs.reset(seed=seed)
    np.testing.assert_allclose(obs, expected, atol=1e-6, rtol=0)
    for step in range(100):
        action = 1 if rng.random() < 0.4 else rng.randrange(5)
        got = ours.step(action)
        want = theirs.step(action)
        where = f"{env_id} case {case} (seed {seed}, config {config}) step {step}"
        np.testing.assert_allclose(got[0], want[0], atol=1e-6, rtol=0, err_msg=where)
        assert got[1] == pytest.approx(want[1], abs=1e-6), where
        assert got[2:4] == want[2:4], where
        assert_info_equal(got[4], want[4], where)
        assert ours.unwrapped.get_available_actions() == theirs.unwrapped.get_available_actions(), where
        if got[2] or got[3]:
            break
    else:
        pytest.fail("the episode never ended")


def test_reset_info_reports_the_sampled_action_and_its_terms():
    env = sarad.make("roundabout-v0")
    _, info = env.reset(seed=0)
    assert list(info) == ["speed", "crashed", "action", "rewards"]
    assert list(info["rewards"]) == TERMS
    assert info["rewards"]["lane_change_reward"] == float(info["action"] in (0, 2))
    assert info["rewards"]["high_speed_reward"] == 0.5 and info["speed"] == 8.0


def test_default_config_holds_the_keys_roundabout_env_reads():
    config = sarad.RoundaboutEnv.default_config()
    for key, value in {"collision_reward": -1, "high_speed_reward": 0.2, "right_lane_reward": 0,
                       "lane_change_reward": -0.05, "duration": 11, "normalize_reward": True,
                       "incoming_vehicle_destination": None, "screen_width": 600, "screen_height": 600,
                       "centering_position": [0.5, 0.6]}.items():
        assert config[key] == value, key
    assert config["action"]["target_speeds"] == [0, 8, 16]
    assert config["observation"]["absolute"] is True
    assert config["observation"]["features_range"] == {"x": [-100, 100], "y": [-100, 100], "vx": [-15, 15], "vy": [-15, 15]}
    assert "vehicles_count" not in config and "lanes_count" not in config
    highway_env = require("highway_env")
    theirs = highway_env.envs.RoundaboutEnv.default_config()
    assert set(config) <= set(theirs)
    assert sarad.RoundaboutV1Env.default_config() == {**config, "neighbour_vehicles_connected_lanes": True}


def test_keys_it_does_not_read_and_bad_values_are_errors():
    with pytest.raises(ValueError, match="vehicles_count: not read by roundabout-v0"):
        sarad.make("roundabout-v0", config={"vehicles_count": 3})
    with pytest.raises(ValueError, match="incoming_vehicle_destination"):
        sarad.make("roundabout-v0", config={"incoming_vehicle_destination": 5})
    with pytest.raises(gymnasium.error.NameNotFound, match="did you mean 'sarad/roundabout-v0'"):
        sarad.make("roundabot-v0")


def test_generic_default_config_holds_the_keys_roundabout_generic_env_reads():
    config = sarad.RoundaboutGenericEnv.default_config()
    for key, value in {"roundabout_radius": 20, "roundabout_lanes": 2, "vehicles_count": 5, "duration": 17,
                       "incoming_vehicle_destination": None, "normalize_reward": True}.items():
        assert config[key] == value, key
    assert "lanes_count" not in config
    require("highway_env")
    theirs = importlib.import_module("highway_env.envs.roundabout_env").RoundaboutGenericEnv.default_config()
    assert set(config) <= set(theirs)
    assert {k: v for k, v in theirs.items() if k in config and k not in ("observation", "action")} == {
        k: v for k, v in config.items() if k not in ("observation", "action")}
    assert sarad.RoundaboutGenericV1Env.default_config() == {**config, "neighbour_vehicles_connected_lanes": True}


@pytest.mark.parametrize("key, value, message", [
    ("roundabout_radius", -5, "roundabout_radius: must be a finite number > 0, got -5"),
    ("roundabout_lanes", 0, "roundabout_lanes: must be in \\[1, 100\\], got 0"),
    ("roundabout_lanes", 1.5, "roundabout_lanes: expected an integer, got 1.5"),
    ("vehicles_count", -2, "vehicles_count: must be in \\[0, 10000\\], got -2"),
    ("incoming_vehicle_destination", -5, "incoming_vehicle_destination: must be in \\[-4, "),
    ("lanes_count", 2, "lanes_count: not read by roundabout-generic-v0"),
])
def test_generic_bad_values_are_one_line_errors_naming_the_key(key, value, message):
    with pytest.raises(ValueError, match=message) as error:
        sarad.make("roundabout-generic-v0", config={key: value})
    assert "\n" not in str(error.value)


def test_generic_keys_are_not_read_by_roundabout_v0():
    with pytest.raises(ValueError, match="roundabout_radius: not read by roundabout-v0"):
        sarad.make("roundabout-v0", config={"roundabout_radius": 30})

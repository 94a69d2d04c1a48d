"""racetrack-v0/-v1, racetrack-large-v0/-v1 and racetrack-oval-v0/-v1: sarad against highway-env 1.12.1's
RacetrackEnv, RacetrackEnvLarge and RacetrackEnvOval themselves, live (random seeds, random continuous
actions, config overrides drawn from each env's default keys, every step to the episode's end), and the
keys sarad refuses (docs/spec/racetrack.md s.8).

Each id runs 2 episodes (times SARAD_LIVE_SCALE, as every live test); highway-env steps a racetrack a few
dozen times per second, so the drawn durations are short.
"""

from __future__ import annotations

import random

import gymnasium
import numpy as np
import pytest

import sarad
from conftest import require
from live import assert_step_refused, cases, drawn_episode_alongside

CASES = cases(2)
IDS = ["racetrack-v0", "racetrack-v1", "racetrack-large-v0", "racetrack-large-v1", "racetrack-oval-v0",
       "racetrack-oval-v1"]
TERMS = ["lane_centering_reward", "action_reward", "collision_reward", "on_road_reward"]


def random_config(rng: random.Random, env_id: str) -> dict:
    """The default config, or one with keys of the env's default config drawn anew (some left as they are)."""
    if rng.random() < 0.2:
        return {}
    config: dict = {
        "other_vehicles": rng.choice([0, 1, 4, 8, 15]),
        "duration": rng.choice([2, 4, 6]),
        "terminate_off_road": rng.random() < 0.7,
    }
    for key, values in [("collision_reward", [-1, -0.5, -3]), ("lane_centering_cost", [4, 1, 10.5]),
                        ("lane_centering_reward", [1, 0.5, 2]), ("action_reward", [-0.3, 0, -1]),
                        ("neighbour_vehicles_connected_lanes", [True, False])]:
        if rng.random() < 0.5:
            config[key] = rng.choice(values)
    if rng.random() < 0.3:
        config["simulation_frequency"], config["policy_frequency"] = rng.choice([(15, 5), (15, 3), (10, 5), (12, 4)])
    if "large" in env_id and rng.random() < 0.6:
        config["speed_limit"] = rng.choice([5.0, 10.0, 17.5])
    if "oval" in env_id:
        if rng.random() < 0.6:
            config["length"] = rng.choice([60, 100, 150.5])
        if rng.random() < 0.6:
            config["no_lanes"] = rng.choice([1, 2, 3, 5])
        config["block_lane"] = rng.random() < 0.3
        config["force_decision"] = rng.random() < 0.3
    if rng.random() < 0.4:
        action: dict = {"type": rng.choice(["ContinuousAction", "ContinuousAction", "DiscreteAction"])}
        if rng.random() < 0.5:
            action["longitudinal"] = True
            action["lateral"] = rng.random() < 0.7
        if rng.random() < 0.4:
            action["steering_range"] = rng.choice([[-0.3, 0.3], [-0.05, 0.1]])
        if rng.random() < 0.4:
            action["acceleration_range"] = rng.choice([[-3, 3], [-1, 4]])
        if action["type"] == "ContinuousAction" and rng.random() < 0.3:
            action["speed_range"] = rng.choice([[0, 15], [5, 12]])
        if action["type"] == "DiscreteAction" and rng.random() < 0.5:
            action["actions_per_axis"] = rng.choice([2, 5])
        config["action"] = action
    if rng.random() < 0.4:
        config["observation"] = {
            "type": "OccupancyGrid",
            "features": rng.choice([["presence", "on_road"], ["presence", "vx", "vy", "on_road"], ["on_road"]]),
            "grid_size": rng.choice([[[-18, 18], [-18, 18]], [[-30, 30], [-12, 12]]]),
            "grid_step": rng.choice([[3, 3], [5, 2]]),
            "align_to_vehicle_axes": rng.random() < 0.7,
            "as_image": rng.random() < 0.2,
        }
    return config


@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize("case", range(CASES))
def test_every_step_equals_highway_env(env_id, case):
    rng = random.Random(f"{env_id} {case}")
    config, seed = random_config(rng, env_id), rng.randrange(10_000)
    if not drawn_episode_alongside(env_id, config, seed, rng.randrange(10_000), 300, TERMS):
        pytest.fail("the episode never ended")


@pytest.mark.parametrize("env_id", IDS)
def test_the_default_config_is_highway_envs(env_id):
    require("highway_env")
    ours = sarad.make(env_id).unwrapped.config
    theirs = gymnasium.make(env_id).unwrapped.config
    for key in ("simulation_frequency", "policy_frequency", "duration", "collision_reward", "lane_centering_cost",
                "lane_centering_reward", "action_reward", "controlled_vehicles", "other_vehicles", "speed_limit",
                "terminate_off_road", "neighbour_vehicles_connected_lanes", "screen_width", "screen_height",
                "centering_position"):
        assert ours[key] == theirs[key], key
    assert set(ours) - {"render_mode"} <= set(theirs)
    if "oval" in env_id:
        for key in ("length", "no_lanes", "block_lane", "force_decision"):
            assert ours[key] == theirs[key], key


@pytest.mark.parametrize("config, words", [
    ({"action": {"type": "DiscreteMetaAction"}}, "make_on_lane"),
    ({"high_speed_reward": 0.4}, "high_speed_reward"),
    ({"length": 120}, "length"),  # an oval key
    ({"other_vehicles": -1}, "other_vehicles"),
    ({"controlled_vehicles": 2}, "controlled_vehicles"),
    ({"other_vehicles_type": "highway_env.vehicle.behavior.LinearVehicle"}, "other_vehicles_type"),
])
def test_racetrack_refuses_what_it_does_not_read_or_run(config, words):
    with pytest.raises(ValueError, match=words):
        sarad.make("racetrack-v0", config=config)


@pytest.mark.parametrize("config, words", [
    ({"length": 0}, "length"), ({"no_lanes": 0}, "no_lanes"), ({"length": -5}, "length"),
])
def test_the_oval_refuses_its_unseeded_draws_and_bad_sizes(config, words):
    with pytest.raises(ValueError, match=words):
        sarad.make("racetrack-oval-v0", config=config)



@pytest.mark.parametrize("env_id", ["racetrack-v0", "racetrack-large-v1", "racetrack-oval-v0"])
@pytest.mark.parametrize("action, message", [
    (np.array([np.nan], dtype=np.float32), "action[0] is NaN"),
    ([1.5], "action[0] 1.5 is outside [-1, 1]"),
    ([-1.0000001], "action[0] -1.0000001 is outside [-1, 1]"),
    ([0.5, 0.5], "must have shape (1,)"),
])
def test_a_bad_steering_action_is_refused_and_nothing_steps(env_id, action, message):
    env = sarad.make(env_id, config={"other_vehicles": 4})
    env.reset(seed=0)
    assert_step_refused(env, action, message)

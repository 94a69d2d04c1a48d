"""highway-env's OccupancyGrid and LidarObservation on sarad's roads, live against highway-env
1.12.1 itself (drawn options, every step to the episode's end), plus their spaces and errors.

Each road runs 3 live cases (times SARAD_LIVE_SCALE, as every live test)."""

from __future__ import annotations

import random

import gymnasium
import numpy as np
import pytest

import sarad
from live import cases, episode_alongside

CASES = cases(3)
VEHICLE_FEATURES = ["presence", "x", "y", "vx", "vy", "heading", "cos_h", "sin_h", "long_off", "lat_off", "ang_off"]
# each road: its reward terms and a config of its own keys kept small for highway-env's speed
ROADS = {
    "highway-v0": (["collision_reward", "right_lane_reward", "high_speed_reward", "on_road_reward"],
                   {"vehicles_count": 15, "duration": 15}),
    "roundabout-v0": (["collision_reward", "high_speed_reward", "lane_change_reward", "on_road_reward"], {}),
    # a road object (the obstacle closing the ramp) for the lidar
    "merge-v0": (["collision_reward", "right_lane_reward", "high_speed_reward", "lane_change_reward",
                  "merging_speed_reward"], {}),
}


def random_occupancy_grid(rng: random.Random) -> dict:
    """An OccupancyGrid config over every option highway-env has (its defaults a third of the time)."""
    observation = {"type": "OccupancyGrid"}
    if rng.random() < 0.3:
        return observation
    features = rng.sample(VEHICLE_FEATURES, rng.randint(1, 5))
    if rng.random() < 0.7:
        features.insert(rng.randrange(len(features) + 1), "on_road")
    observation["features"] = features
    if rng.random() < 0.7:
        half_x, half_y = rng.choice([20, 27.5, 40, 60]), rng.choice([10, 12.5, 27.5])
        observation["grid_size"] = [[-half_x, half_x * rng.choice([1, 0.5])], [-half_y, half_y]]
        observation["grid_step"] = [rng.choice([2, 2.5, 5, 7]), rng.choice([1, 2, 3.5, 5])]
    if rng.random() < 0.5:
        ranges = {"x": [-60, 60], "y": [-30, 30], "vx": [-20, 20], "vy": [-10, 10], "heading": [-3.2, 3.2],
                  "presence": [0, 2], "long_off": [0, 500]}
        observation["features_range"] = dict(rng.sample(sorted(ranges.items()), rng.randint(1, len(ranges))))
    for key, p in [("align_to_vehicle_axes", 0.5), ("clip", 0.7), ("as_image", 0.3)]:
        if rng.random() < 0.8:
            observation[key] = rng.random() < p
    if rng.random() < 0.2:
        observation["absolute"] = False
    return observation


@pytest.mark.parametrize("env_id", ["highway-v0", "roundabout-v0"])
@pytest.mark.parametrize("case", range(CASES))
def test_occupancy_grid_equals_highway_env_every_step(env_id, case):
    rng = random.Random(7000 + case + (100 if env_id != "highway-v0" else 0))
    terms, road_config = ROADS[env_id]
    config = {**road_config, "observation": random_occupancy_grid(rng)}
    if not episode_alongside(env_id, config, rng.randrange(10_000), rng, 200, terms):
        pytest.fail(f"the episode outlived 200 steps: {config}")


def test_occupancy_grid_space_and_layers():
    env = sarad.make("highway-v0", config={"observation": {"type": "OccupancyGrid"}})
    assert env.observation_space == gymnasium.spaces.Box(-np.inf, np.inf, (4, 11, 11), np.float32)
    obs, _ = env.reset(seed=3)
    assert obs.dtype == np.float32 and obs.shape == (4, 11, 11)
    assert obs[0, 5, 5] == 1  # the ego's own cell: presence, and 0 relative speed
    assert obs[1, 5, 5] == 0 and obs[2, 5, 5] == 0
    assert obs[3, 5, 5] == 1 and obs[3].sum() > 11  # the lanes around the ego are on the road
    image = sarad.make("highway-v0", config={"observation": {"type": "OccupancyGrid", "as_image": True}})
    assert image.observation_space == gymnasium.spaces.Box(0, 255, (4, 11, 11), np.uint8)
    pixels, _ = image.reset(seed=3)
    assert pixels.dtype == np.uint8 and pixels[0, 5, 5] == 255 and pixels[1, 5, 5] == 127


@pytest.mark.parametrize("observation, message", [
    ({"type": "OccupancyGrid", "vehicles_count": 5}, "observation.vehicles_count: unknown key"),
    ({"type": "OccupancyGrid", "absolute": True}, "observation.absolute: only false is supported"),
    ({"type": "OccupancyGrid", "grid_step": [0, 5]}, "observation.grid_step: needs finite steps > 0"),
    ({"type": "OccupancyGrid", "grid_size": [[10, -10], [-5, 5]]}, "observation.grid_size: needs finite min < max"),
    ({"type": "OccupancyGrid", "grid_size": [[0, 1], [0, 1]], "grid_step": [5, 5]}, "the grid needs 1 to 10"),
    ({"type": "OccupancyGrid", "features": ["presence", "speed"]}, "observation.features: unknown feature 'speed'"),
    ({"type": "OccupancyGrid", "features_range": {"on_road": [0, 1]}}, "observation.features_range: unknown feature 'on_road'"),
    ({"type": "Kinematics", "features": ["presence", "on_road"]}, "on_road is an OccupancyGrid layer"),
    ({"type": "OccupancyGrid", "as_image": 1}, "observation.as_image: expected true or false"),
])
def test_bad_occupancy_grid_options_are_one_line_errors(observation, message):
    with pytest.raises(ValueError, match=message) as raised:
        sarad.make("highway-v0", config={"observation": observation})
    assert "\n" not in str(raised.value)


def random_lidar(rng: random.Random) -> dict:
    """A LidarObservation config (its defaults a quarter of the time)."""
    observation = {"type": "LidarObservation"}
    if rng.random() < 0.25:
        return observation
    for key, values in [("cells", [16, 8, 7, 24, 36]), ("maximum_range", [60, 30, 45.5, 100]),
                        ("normalize", [True, False])]:
        if rng.random() < 0.8:
            observation[key] = rng.choice(values)
    return observation


@pytest.mark.parametrize("env_id", sorted(ROADS))
@pytest.mark.parametrize("case", range(CASES))
def test_lidar_equals_highway_env_every_step(env_id, case):
    rng = random.Random(8000 + case + 100 * sorted(ROADS).index(env_id))
    terms, road_config = ROADS[env_id]
    config = {**road_config, "observation": random_lidar(rng)}
    if not episode_alongside(env_id, config, rng.randrange(10_000), rng, 200, terms):
        pytest.fail(f"the episode outlived 200 steps: {config}")


def test_lidar_space_and_rays():
    env = sarad.make("highway-v0", config={"observation": {"type": "LidarObservation", "cells": 8}})
    assert env.observation_space == gymnasium.spaces.Box(-1.0, 1.0, (8, 2), np.float32)
    obs, _ = env.reset(seed=1)
    assert obs.dtype == np.float32 and obs.shape == (8, 2)
    assert (obs[:, 0] <= 1).all() and (obs[:, 0] < 1).any()  # a ray meets a vehicle within 60 m
    far = sarad.make("highway-v0", config={"observation": {"type": "LidarObservation", "normalize": False,
                                                           "maximum_range": 30}})
    assert far.observation_space == gymnasium.spaces.Box(-30.0, 30.0, (16, 2), np.float32)


@pytest.mark.parametrize("observation, message", [
    ({"type": "LidarObservation", "features": ["x"]}, "observation.features: unknown key"),
    ({"type": "LidarObservation", "cells": 0}, "observation.cells: must be in"),
    ({"type": "LidarObservation", "maximum_range": -5}, "observation.maximum_range: must be a finite number > 0"),
    ({"type": "LidarObservation", "normalize": "yes"}, "observation.normalize: expected true or false"),
])
def test_bad_lidar_options_are_one_line_errors(observation, message):
    with pytest.raises(ValueError, match=message) as raised:
        sarad.make("highway-v0", config={"observation": observation})
    assert "\n" not in str(raised.value)

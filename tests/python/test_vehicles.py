"""other_vehicles_type: IDMVehicle, LinearVehicle, AggressiveVehicle and DefensiveVehicle on every road,
against highway-env 1.12.1 itself, live, plus the bad class name, snapshots and the renderer's colours."""

from __future__ import annotations

import pickle
import random
import zlib

import numpy as np
import pytest

import sarad
from live import cases, episode_alongside

PATH = "highway_env.vehicle.behavior."
CLASSES = ["IDMVehicle", "LinearVehicle", "AggressiveVehicle", "DefensiveVehicle"]
# each road with its default reward terms and, for the roads whose default traffic is large, a smaller one
ROADS = {
    "highway-v0": (["collision_reward", "right_lane_reward", "high_speed_reward", "on_road_reward"],
                   {"vehicles_count": 12, "duration": 15}),
    "merge-v0": (["collision_reward", "right_lane_reward", "high_speed_reward", "lane_change_reward",
                  "merging_speed_reward"], {}),
    "merge-generic-v0": (["collision_reward", "right_lane_reward", "high_speed_reward", "lane_change_reward",
                          "merging_speed_reward"], {"vehicles_count": 8}),
    "two-way-v0": (["high_speed_reward", "left_lane_reward"], {}),
    "u-turn-v0": (["collision_reward", "left_lane_reward", "high_speed_reward", "on_road_reward"], {}),
    "roundabout-v0": (["collision_reward", "high_speed_reward", "lane_change_reward", "on_road_reward"], {}),
    "roundabout-generic-v0": (["collision_reward", "high_speed_reward", "lane_change_reward", "on_road_reward"],
                              {"vehicles_count": 8}),
    "exit-v0": (["collision_reward", "goal_reward", "high_speed_reward", "right_lane_reward"],
                {"vehicles_count": 10, "duration": 12}),
}
# Seeds per (road, class), times SARAD_LIVE_SCALE as every live test.
SEEDS = cases(1)


def every_vehicle_observed(count: int) -> dict:
    """An absolute, unnormalised Kinematics observation of `count` rows: every vehicle's state, not only the
    ego's neighbourhood, compared at every step."""
    return {"type": "Kinematics", "vehicles_count": count, "features": ["presence", "x", "y", "vx", "vy", "heading"],
            "absolute": True, "normalize": False, "clip": False, "see_behind": True}


@pytest.mark.parametrize("road", sorted(ROADS))
@pytest.mark.parametrize("vehicle_class", CLASSES)
def test_every_step_of_each_class_equals_highway_env(road, vehicle_class):
    terms, traffic = ROADS[road]
    for case in range(SEEDS):
        rng = random.Random(zlib.crc32(f"{road} {vehicle_class} {case}".encode()))
        seed = rng.randrange(10_000)
        config = {**traffic, "other_vehicles_type": PATH + vehicle_class, "observation": every_vehicle_observed(30)}
        assert episode_alongside(road, config, seed, rng, 100, terms, compare_spaces=False), "the episode never ended"


def test_an_unknown_class_is_named_with_the_known_ones():
    with pytest.raises(ValueError, match=r"other_vehicles_type: unknown class \"highway_env.vehicle.behavior."
                                         r"Bogus\"; known: highway_env.vehicle.behavior.IDMVehicle, "
                                         r".*LinearVehicle, .*AggressiveVehicle, .*DefensiveVehicle"):
        sarad.make("roundabout-v0", config={"other_vehicles_type": PATH + "Bogus"})


@pytest.mark.parametrize("vehicle_class", CLASSES[1:])
def test_a_snapshot_keeps_each_vehicles_class_and_parameters(vehicle_class):
    config = {"other_vehicles_type": PATH + vehicle_class, "observation": every_vehicle_observed(10)}
    env = sarad.make("roundabout-v0", config=config)
    env.reset(seed=3)
    for _ in range(2):
        env.step(1)
    state = env.unwrapped.get_state()
    fresh = sarad.make("roundabout-v0", config={"observation": every_vehicle_observed(10)})
    fresh.reset(seed=0)
    fresh.unwrapped.set_state(state)  # made with IDM traffic: the config and each vehicle's class come from the state
    restored = pickle.loads(pickle.dumps(env.unwrapped))
    for step in range(6):
        action = step % 5
        want = env.step(action)
        for copy in (fresh, restored):
            got = copy.step(action)
            np.testing.assert_array_equal(got[0], want[0])
            assert got[1:4] == want[1:4]
        if want[2] or want[3]:
            break


@pytest.mark.parametrize("vehicle_class,drawn_in_yellow", [("IDMVehicle", False), ("LinearVehicle", True),
                                                           ("DefensiveVehicle", True)])
def test_the_linear_family_is_drawn_in_yellow(vehicle_class, drawn_in_yellow):
    # graphics.py: a LinearVehicle (or subclass) is YELLOW (200, 200, 0), an IDMVehicle BLUE (100, 200, 255)
    env = sarad.make("highway-v0", render_mode="rgb_array",
                     config={"other_vehicles_type": PATH + vehicle_class, "vehicles_count": 20})
    env.reset(seed=1)
    colours = {tuple(c) for c in env.render().reshape(-1, 3)}
    assert ((200, 200, 0) in colours) == drawn_in_yellow
    assert ((100, 200, 255) in colours) != drawn_in_yellow

"""ContinuousAction and DiscreteAction on sarad's roads: live against highway-env 1.12.1 (random
continuous actions, random seeds, drawn action configs, to each episode's end), the action spaces,
the errors, and Gymnasium's and Stable-Baselines3's env checkers.

Each road runs 2 episodes (times SARAD_LIVE_SCALE, as every live test); each case is a short episode (few vehicles,
a short duration), as highway-env steps a few times per second here.
"""

from __future__ import annotations

import random
import warnings

import gymnasium
from gymnasium import spaces
from gymnasium.utils.env_checker import check_env
import numpy as np
import pytest

import sarad
from conftest import require
from live import assert_step_refused, cases, drawn_episode_alongside

CASES = cases(2)


def random_action_config(rng: random.Random, kind: str, axes: str = "any") -> dict:
    """An action sub-config of type `kind` with its keys drawn (some left to their defaults).
    `axes`: "any", "one" (a single axis) or "both"."""
    config: dict = {"type": kind}
    if axes == "one" or (axes == "any" and rng.random() < 0.4):
        config[rng.choice(["longitudinal", "lateral"])] = False
    if rng.random() < 0.5:
        config["acceleration_range"] = rng.choice([[-3, 3], [-8.0, 2.5], [-1, 6]])
    if rng.random() < 0.5:
        config["steering_range"] = rng.choice([[-0.3, 0.3], [-np.pi / 8, np.pi / 6], [-0.05, 0.1]])
    if rng.random() < 0.3:
        config["clip"] = rng.random() < 0.5
    if kind == "ContinuousAction" and rng.random() < 0.4:
        config["speed_range"] = rng.choice([[0, 30], [10, 25], [-5, 45]])
    if kind == "DiscreteAction" and rng.random() < 0.7:
        config["actions_per_axis"] = rng.choice([2, 3, 5, 7])
    return config


# Each road with the action configs highway-env runs there, and a small scene so that highway-env
# reaches the episode's end within the test's minute: the road's keys, the steps to the end.
ROADS = {
    "highway-v0": ({"vehicles_count": 6, "duration": 12}, "any", 12),
    "exit-v0": ({"vehicles_count": 6, "duration": 8}, "any", 8),
    # merge and roundabout: `action in [0, 2]` takes one axis, or DiscreteAction's ids
    "merge-v0": ({}, "one", 40),
    "roundabout-v0": ({"duration": 8}, "one", 8),
    # u-turn: the TimeToCollision observation reads the MDPVehicle's speed index, so Kinematics
    "u-turn-v0": ({"observation": {"type": "Kinematics"}, "duration": 8}, "any", 8),
}


@pytest.mark.parametrize("kind", ["ContinuousAction", "DiscreteAction"])
@pytest.mark.parametrize("env_id", list(ROADS))
@pytest.mark.parametrize("case", range(CASES))
def test_every_step_equals_highway_env(env_id, kind, case):
    rng = random.Random(f"{env_id} {kind} {case}")
    road, axes, steps = ROADS[env_id]
    config = {**road, "action": random_action_config(rng, kind, axes)}
    seed = rng.randrange(10_000)
    if not drawn_episode_alongside(env_id, config, seed, seed + 1, steps, compare_spaces=False) and env_id != "merge-v0":
        pytest.fail(f"{env_id}: the episode did not end in {steps} steps")


def test_the_action_spaces_are_highway_envs():
    env = sarad.make("highway-v0", config={"action": {"type": "ContinuousAction"}})
    assert env.action_space == spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
    env = sarad.make("highway-v0", config={"action": {"type": "ContinuousAction", "lateral": False}})
    assert env.action_space == spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)
    env = sarad.make("highway-v0", config={"action": {"type": "DiscreteAction", "actions_per_axis": 4}})
    assert env.action_space == spaces.Discrete(16)
    assert sarad.make("highway-v0").action_space == spaces.Discrete(5)


def test_the_continuous_ego_is_driven_by_its_command():
    """Full throttle straight ahead: the ego speeds up by 5 m/s per second; a little right steering
    turns it right (hard steering would spin it round within the second)."""
    env = sarad.make("highway-v0", config={"vehicles_count": 0, "action": {"type": "ContinuousAction"}})
    env.reset(seed=3)
    _, _, _, _, info = env.step(np.array([1, 0], dtype=np.float32))
    assert info["speed"] == pytest.approx(25 + 5, abs=1e-9)  # created at 25 m/s
    obs, _, _, _, info = env.step([0.0, 0.1])
    assert info["speed"] == pytest.approx(30, abs=1e-9)
    assert obs[0, 4] > 0  # vy: turned right (y grows to the right)


@pytest.mark.parametrize(
    "action, message",
    [
        (np.array([np.nan, 0.0], dtype=np.float32), "action[0] is NaN"),
        ([0.5, 1.5], "action[1] 1.5 is outside [-1, 1]"),
        ([-1.0000001, 0.0], "action[0] -1.0000001 is outside [-1, 1]"),
        ([0.5], "must have shape (2,)"),
        ([[0.5, 0.5]], "must have shape (2,)"),
        ("fast", "must be 2 numbers"),
    ],
)
def test_a_bad_continuous_action_is_refused_and_nothing_steps(action, message):
    env = sarad.make("highway-v0", config={"vehicles_count": 3, "action": {"type": "ContinuousAction"}})
    env.reset(seed=0)
    assert_step_refused(env, action, message)


def test_a_bad_discrete_action_is_refused():
    env = sarad.make("highway-v0", config={"action": {"type": "DiscreteAction"}})
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action 9 is not one of 0..8"):
        env.step(9)
    with pytest.raises(ValueError, match="an integer 0..8"):
        env.step("left")


@pytest.mark.parametrize(
    "env_id, action, message",
    [
        ("highway-v0", {"type": "ContinuousAction", "target_speeds": [20, 30]}, "action.target_speeds: unknown key"),
        ("highway-v0", {"type": "DiscreteAction", "speed_range": [0, 30]}, "action.speed_range: unknown key"),
        ("highway-v0", {"type": "ContinuousAction", "steering": 1}, "action.steering: unknown key"),
        ("highway-v0", {"type": "ContinuousAction", "acceleration_range": [-5]}, "action.acceleration_range"),
        ("highway-v0", {"type": "ContinuousAction", "longitudinal": False, "lateral": False}, "at least one axis"),
        ("highway-v0", {"type": "DiscreteAction", "actions_per_axis": 0}, "action.actions_per_axis"),
        ("highway-v0", {"type": "ContinuousAction", "dynamical": True}, "action.dynamical"),
        ("highway-v0", {"type": "MultiAgentAction"}, "action.type"),
        ("merge-v0", {"type": "ContinuousAction"}, "lane_change_reward"),
        ("roundabout-v0", {"type": "ContinuousAction"}, "lane_change_reward"),
        ("two-way-v0", {"type": "ContinuousAction"}, "TimeToCollision"),
        ("u-turn-v0", {"type": "DiscreteAction"}, "TimeToCollision"),
    ],
)
def test_an_action_config_highway_env_cannot_run_is_refused(env_id, action, message):
    with pytest.raises(ValueError) as error:
        sarad.make(env_id, config={"action": action})
    assert message in str(error.value) and "\n" not in str(error.value)


def test_two_way_refuses_them_on_any_observation():
    with pytest.raises(ValueError, match="speed_index"):
        sarad.make("two-way-v0", config={"observation": {"type": "Kinematics"}, "action": {"type": "DiscreteAction"}})


def test_get_state_continues_a_continuous_episode_exactly():
    config = {"vehicles_count": 5, "action": {"type": "ContinuousAction", "speed_range": [0, 28]}}
    env = sarad.make("highway-v0", config=config)
    env.reset(seed=2)
    env.step([0.3, -0.1])
    saved = env.unwrapped.get_state()
    after = [env.step([1.0, 0.05])[0] for _ in range(3)]
    env.unwrapped.set_state(saved)
    again = [env.step([1.0, 0.05])[0] for _ in range(3)]
    for a, b in zip(after, again):
        np.testing.assert_array_equal(a, b)


def test_a_state_one_frame_past_the_speed_bound_is_restored():
    """Full throttle takes the ego a frame past MAX_SPEED (40 m/s), from where clip_actions brakes it back:
    a state a step made, so set_state takes it."""
    env = sarad.make("highway-v0", config={"vehicles_count": 0, "action": {"type": "ContinuousAction"}}).unwrapped
    env.reset(seed=0)
    for _ in range(5):
        _, _, _, _, info = env.step([1.0, 0.0])
    assert info["speed"] > 40
    saved = env.get_state()
    after = env.step([1.0, 0.0])
    env.set_state(saved)
    again = env.step([1.0, 0.0])
    np.testing.assert_array_equal(again[0], after[0])
    assert again[4]["speed"] == after[4]["speed"]


@pytest.mark.parametrize("kind", ["ContinuousAction", "DiscreteAction"])
def test_gymnasium_and_sb3_env_checkers_pass(kind):
    env = gymnasium.make("sarad/highway-v0", config={"vehicles_count": 5, "action": {"type": kind}})
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    assert [str(w.message) for w in caught] == []
    require("stable_baselines3")
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        sb3_check_env(env.unwrapped, warn=True)
    # SB3 recommends flattening the 2-D Kinematics observation, whatever the actions
    assert [str(w.message) for w in caught if "unconventional shape" not in str(w.message)] == []

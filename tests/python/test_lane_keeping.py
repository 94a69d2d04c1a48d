"""lane-keeping-v0 (docs/spec/lane-keeping.md) live against highway-env 1.12.1: random seeds, random
float32 steering (or action ids of a drawn DiscreteAction), config overrides drawn from the keys
LaneKeepingEnv reads (the noise, the frequencies, the action and observation sub-configs, other
roads' observation types included), every
step to the episode's end (the registration's TimeLimit of 200 steps); its spaces and its errors.
Snapshots, make_vec, rendering and the env checkers of every id are in test_every_id.py and
test_env.py.

live.cases(20) episodes (about 0.1 s each beside highway-env).
"""

from __future__ import annotations

import random

import gymnasium
import numpy as np
import pytest

import sarad
from conftest import require
from live import assert_step_refused, cases, random_action

CASES = cases(20)
ATTRIBUTES = ["state", "derivative", "reference_state"]


def random_config(rng: random.Random) -> dict:
    """Overrides of LaneKeepingEnv's keys, each drawn or left to its default."""
    config: dict = {}
    if rng.random() < 0.6:
        config["state_noise"] = rng.choice([0.0, 0.01, 0.2, 1.5])
    if rng.random() < 0.6:
        config["derivative_noise"] = rng.choice([0.0, 0.02, 0.3])
    if rng.random() < 0.5:
        policy = rng.choice([1, 2, 5, 10])
        config["policy_frequency"] = policy
        config["simulation_frequency"] = policy * rng.choice([1, 2, 3])
    if rng.random() < 0.6:
        action: dict = {"type": rng.choice(["ContinuousAction", "ContinuousAction", "DiscreteAction"]),
                        "dynamical": True, "longitudinal": rng.random() < 0.4, "lateral": True}
        if rng.random() < 0.6:  # [-2, 2] steers past BicycleVehicle's clip at +-pi/2
            action["steering_range"] = rng.choice([[-0.3, 0.3], [-np.pi / 2, np.pi / 4], [-2.0, 2.0]])
        if action["longitudinal"] and rng.random() < 0.7:  # [-9, 1] stops and reverses (low-speed dynamics)
            action["acceleration_range"] = rng.choice([[-5, 5], [-9, 1], [-2, 4]])
        if action["type"] == "ContinuousAction" and action["longitudinal"] and rng.random() < 0.4:
            action["speed_range"] = rng.choice([[0, 12], [-3, 20]])
        if action["type"] == "DiscreteAction":
            action["actions_per_axis"] = rng.choice([2, 3, 5])
        config["action"] = action
    if rng.random() < 0.4:
        config["observation"] = {"type": "AttributesObservation",
                                 "attributes": rng.sample(ATTRIBUTES, rng.randint(1, 3))}
    elif rng.random() < 0.2:  # any road's observations, of the bicycle
        config["observation"] = {"type": rng.choice(["Kinematics", "OccupancyGrid", "LidarObservation"])}
    return config


def assert_same_observation(got, want, at: str) -> None:
    """The same OrderedDict (keys in order, each a float64 (4, 1) array) or array (shape, dtype), within 1e-6."""
    if not isinstance(want, dict):
        assert got.shape == want.shape and got.dtype == want.dtype, at
        np.testing.assert_allclose(got, want, atol=1e-6, rtol=0, err_msg=at)
        return
    assert list(got) == list(want), at
    for key in want:
        assert got[key].shape == want[key].shape == (4, 1) and got[key].dtype == want[key].dtype, f"{at} {key}"
        np.testing.assert_allclose(got[key], want[key], atol=1e-6, rtol=0, err_msg=f"{at} {key}")


def run_alongside(config: dict, seed: int, action_seed: int) -> int:
    """sarad's lane-keeping-v0 and highway-env's, made with `config`, reset with `seed` and stepped with
    the same random actions to the episode's end: the spaces (AttributesObservation's; the shape of the
    others), every observation, reward, flags and info agree within 1e-6 (reset's info but its
    sampled action). Returns the steps."""
    require("highway_env")
    ours = sarad.make("lane-keeping-v0", config=config)
    theirs = gymnasium.make("lane-keeping-v0", config=config)
    where = f"lane-keeping-v0 (seed {seed}, config {config})"
    if config.get("observation", {}).get("type", "AttributesObservation") == "AttributesObservation":
        assert ours.observation_space == theirs.observation_space, where
    else:  # sarad bounds a Kinematics space by its features' ranges (highway-env: +-inf)
        assert ours.observation_space.shape == theirs.observation_space.shape, where
    assert ours.action_space == theirs.action_space, where
    obs, info = ours.reset(seed=seed)
    expected, expected_info = theirs.reset(seed=seed)
    assert_same_observation(obs, expected, f"{where} reset")
    assert list(info) == list(expected_info) == ["speed", "crashed", "action"], where
    assert (info["speed"], info["crashed"]) == (expected_info["speed"], expected_info["crashed"]), where
    rng = np.random.default_rng(action_seed)
    for step in range(1000):
        action = random_action(ours.action_space, rng)
        got, want = ours.step(action), theirs.step(action)
        at = f"{where} step {step} action {action!r}"
        assert_same_observation(got[0], want[0], at)
        assert got[1] == pytest.approx(want[1], abs=1e-6), at
        assert got[2:4] == want[2:4], at
        assert got[4] == want[4] == {}, at
        if got[2] or got[3]:
            return step + 1
    raise AssertionError(f"{where}: no end in 1000 steps")


@pytest.mark.parametrize("case", range(CASES))
def test_every_step_equals_highway_env(case):
    rng = random.Random(7919 * case + 13)
    config = random_config(rng) if case > 0 else {}  # the first case: the default config
    steps = run_alongside(config, seed=rng.randrange(2**31), action_seed=rng.randrange(2**31))
    assert steps == 200, "the TimeLimit of the registration"


def test_the_spaces_are_highway_envs():
    env = sarad.make("lane-keeping-v0")
    assert env.action_space == gymnasium.spaces.Box(-1.0, 1.0, (1,), np.float32)
    assert env.observation_space == gymnasium.spaces.Dict(
        {name: gymnasium.spaces.Box(-np.inf, np.inf, (4, 1), np.float64) for name in ATTRIBUTES})
    obs, _ = env.reset(seed=0)
    assert list(obs) == ATTRIBUTES, "highway-env's OrderedDict, in the attributes' order"
    assert obs in env.observation_space


@pytest.mark.parametrize("action, message", [
    (np.array([np.nan], dtype=np.float32), "action[0] is NaN"),
    ([1.5], "action[0] 1.5 is outside [-1, 1]"),
    ([0.1, 0.2], "must have shape (1,)"),
    ("left", "must be 1 numbers"),
])
def test_a_bad_action_is_refused_and_nothing_steps(action, message):
    env = sarad.make("lane-keeping-v0")
    env.reset(seed=4)
    assert_step_refused(env, action, message)


@pytest.mark.parametrize("config, message", [
    ({"collision_reward": -1}, "collision_reward: not read by lane-keeping-v0"),
    ({"lanes_count": 3}, "lanes_count: not read by lane-keeping-v0"),
    ({"state_noise": -1}, "state_noise: must be a finite number >= 0"),
    ({"derivative_noise": float("inf")}, "derivative_noise"),
    ({"observation": {"type": "AttributesObservation", "attributes": ["state", "velocity"]}}, "unknown attribute"),
    ({"observation": {"type": "AttributesObservation", "attributes": ["state"], "noise": 1}}, "observation.noise"),
    ({"action": {"type": "ContinuousAction"}}, "dynamical true"),
    ({"action": {"type": "DiscreteMetaAction"}}, "dynamical true"),
])
def test_keys_it_does_not_read_and_values_out_of_range_raise_value_error(config, message):
    with pytest.raises(ValueError) as error:
        sarad.make("lane-keeping-v0", config=config)
    assert message in str(error.value) and "\n" not in str(error.value)


def test_the_bicycle_and_its_observation_are_lane_keepings_alone():
    """(and the intersection's bicycle: intersection-v1)"""
    with pytest.raises(ValueError, match="lane-keeping-v0 and the intersection only, not on highway-v0"):
        sarad.make("highway-v0", config={"action": {"type": "ContinuousAction", "dynamical": True}})
    with pytest.raises(ValueError, match="AttributesObservation"):
        sarad.make("highway-v0", config={"observation": {"type": "AttributesObservation", "attributes": ["state"]}})

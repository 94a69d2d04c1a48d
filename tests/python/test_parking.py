"""parking-v0, parking-ActionRepeat-v0, parking-parked-v0: sarad against highway-env 1.12.1's ParkingEnv
itself, live (random seeds, random continuous actions and drawn configs, every step to the episode's
end: the dict observation, reward, flags and info), compute_reward on random batches against
highway-env's, the bad actions, and the config's errors.

live.cases(2) episodes per id beyond the resets (each to its end; highway-env steps parking-parked-v0
some 40 times a second).
"""

from __future__ import annotations

import random

import gymnasium
import numpy as np
import pytest

import sarad
from conftest import require
from live import assert_same_observation, assert_same_step, cases
from test_continuous_actions import random_action_config

CLASSES = {"parking-v0": sarad.ParkingEnv, "parking-ActionRepeat-v0": sarad.ParkingActionRepeatEnv,
           "parking-parked-v0": sarad.ParkingParkedEnv}
IDS = list(CLASSES)
KEYS = ["observation", "achieved_goal", "desired_goal"]
CASES = cases(2)


def random_config(rng: random.Random) -> dict:
    """The default config, or one with the keys ParkingEnv reads drawn anew (parking-v0 only: the
    subclasses upstream take no config)."""
    if rng.random() < 0.3:
        return {}
    config = {
        "vehicles_count": rng.choice([0, 5, 30]),
        "collision_reward": rng.choice([-5, -1]),
        "success_goal_reward": rng.choice([0.12, 0.3]),
        "reward_weights": rng.choice([[1, 0.3, 0, 0, 0.02, 0.02], [1, 1, 0.1, 0.1, 0.1, 0.1]]),
        "add_walls": rng.choice([True, False]),
        "duration": rng.choice([100, 3, 8]),
    }
    # (simulation, policy) frequencies: sarad takes whole sub-steps per policy step
    config["simulation_frequency"], config["policy_frequency"] = rng.choice([(15, 5), (15, 1), (15, 3), (10, 5), (10, 2)])
    if rng.random() < 0.4:
        config["action"] = random_action_config(rng, "ContinuousAction")
    if rng.random() < 0.4:
        features = rng.choice([["x", "y", "vx", "vy", "cos_h", "sin_h"], ["presence", "x", "y", "cos_h"]])
        config["observation"] = {"type": "KinematicsGoal", "features": features,
                                 "scales": [rng.choice([1, 10, 100]) for _ in features], "normalize": False}
    return config


def expect_same_observation(got: dict, want: dict, at: str) -> None:
    assert list(want) == KEYS, at
    assert_same_observation(got, want, at)


def test_every_reset_equals_highway_env():
    """The scene of a reset (the dict observation, is_success) for random seeds and configs."""
    require("highway_env")
    rng = random.Random(0)
    for case in range(6):
        env_id = IDS[case % 3]
        config = random_config(rng) if env_id == "parking-v0" else {}
        seed = rng.randrange(10_000)
        ours = sarad.make(env_id, config=config)
        theirs = gymnasium.make(env_id, config=config) if config else gymnasium.make(env_id)
        assert ours.observation_space == theirs.observation_space
        obs, info = ours.reset(seed=seed)
        expected, expected_info = theirs.reset(seed=seed)
        expect_same_observation(obs, expected, f"{env_id} seed {seed} config {config}")
        assert info["is_success"] == expected_info["is_success"]


@pytest.mark.parametrize("weights", [None, [1, 1, 0.5, 0.5, 0.1, 0.1]])
def test_compute_reward_on_batches_equals_highway_env(weights):
    require("highway_env")
    config = {"reward_weights": weights} if weights else {}
    ours = sarad.ParkingEnv(config=config)
    theirs = gymnasium.make("parking-v0", config=config).unwrapped
    rng = np.random.default_rng(0)
    for batch in [1, 7, 256]:
        achieved, desired = rng.normal(size=(batch, 6)), rng.normal(size=(batch, 6))
        infos = np.array([{} for _ in range(batch)])
        got = ours.compute_reward(achieved, desired, infos)
        assert got.shape == (batch,)
        np.testing.assert_allclose(got, theirs.compute_reward(achieved, desired, infos), atol=1e-12, rtol=0)
    single = ours.compute_reward(achieved[0], desired[0], {})
    assert np.ndim(single) == 0 and single == theirs.compute_reward(achieved[0], desired[0], {})
    # every row of a batch bit for bit its goal's alone (what HER's relabelled rewards rely on)
    rows = [ours.compute_reward(achieved[k], desired[k], {}) for k in range(len(achieved))]
    np.testing.assert_array_equal(ours.compute_reward(achieved, desired, infos), rows)


def test_spaces_info_and_goal_reward():
    env = sarad.ParkingEnv()
    assert isinstance(env, sarad.GoalEnv)
    assert set(env.observation_space.spaces) == set(KEYS)
    assert env.observation_space["desired_goal"].shape == (6,)
    obs, info = env.reset(seed=0)
    assert list(obs) == KEYS and obs["observation"].dtype == np.float64
    assert "rewards" not in info and info["is_success"] is False
    np.testing.assert_array_equal(obs["observation"], obs["achieved_goal"])
    assert obs["desired_goal"][2] == 0 and obs["desired_goal"][3] == 0  # the goal is at rest
    assert env.compute_reward(obs["achieved_goal"], obs["desired_goal"], info) == pytest.approx(
        -np.sqrt(0.26 + 0.3 * 0.14 + 0.02 * (abs(obs["achieved_goal"][4]) + abs(obs["achieved_goal"][5] - 1))), abs=1e-6)


@pytest.mark.parametrize("env_id", IDS)
def test_every_step_reward_is_compute_reward_of_its_observation(env_id):
    """The float64 observation is the one the reward was computed from: a step's reward is bit for bit
    compute_reward(achieved_goal, desired_goal) plus collision_reward on a crash, as HER relabels it."""
    env = sarad.make(env_id).unwrapped
    actions = np.random.default_rng(5)
    for episode in range(3):
        env.reset(seed=episode)
        for _ in range(300):
            obs, reward, terminated, truncated, info = env.step(actions.uniform(-1, 1, 2).astype(np.float32))
            goal = env.compute_reward(obs["achieved_goal"], obs["desired_goal"], info)
            assert reward == goal + env.config["collision_reward"] * info["crashed"], (episode, info)
            if terminated or truncated:
                break


def test_the_config_holds_highway_envs_keys_and_the_values_given():
    """env.config has every key of ParkingEnv's config with its value, the given ones too (steering_range
    included, which upstream keeps but never reads)."""
    require("highway_env")
    given = {"steering_range": 0.5, "vehicles_count": 3, "success_goal_reward": 0.2, "add_walls": False}
    ours = sarad.ParkingEnv(config=given).config
    theirs = gymnasium.make("parking-v0", config=given).unwrapped.config
    for key in ["steering_range", "vehicles_count", "success_goal_reward", "add_walls", "reward_weights",
                "collision_reward", "duration", "controlled_vehicles", "policy_frequency", "simulation_frequency"]:
        assert ours[key] == theirs[key], key
    assert ours["observation"]["type"] == "KinematicsGoal" and ours["observation"]["scales"] == [100, 100, 5, 5, 1, 1]
    assert ours["action"]["type"] == "ContinuousAction"


def test_the_config_names_what_parking_does_not_read():
    with pytest.raises(ValueError, match="lanes_count: not read by parking-v0"):
        sarad.ParkingEnv(config={"lanes_count": 2})
    with pytest.raises(ValueError, match="one scale per feature"):
        sarad.ParkingEnv(config={"observation": {"type": "KinematicsGoal", "features": ["x"], "scales": [1, 2]}})
    with pytest.raises(ValueError, match="KinematicsGoal"):
        sarad.ParkingEnv(config={"observation": {"type": "Kinematics"}})


@pytest.mark.parametrize("env_id", IDS)
def test_every_step_to_the_episode_end_equals_highway_env(env_id):
    """Random seeds, configs (parking-v0's drawn from ParkingEnv's keys) and uniform float32 actions,
    every step to the episode's end: the dict observation, reward, terminated, truncated and info
    (speed, crashed, action, is_success) within 1e-6; the ego crashes into walls and parked vehicles
    as upstream's."""
    require("highway_env")
    rng = random.Random(IDS.index(env_id))
    for case in range(CASES):
        config = random_config(rng) if env_id == "parking-v0" else {}
        seed = rng.randrange(10_000)
        ours = sarad.make(env_id, config=config)
        theirs = gymnasium.make(env_id, config=config) if config else gymnasium.make(env_id)
        where = f"{env_id} (seed {seed}, config {config})"
        assert ours.action_space == theirs.action_space, where
        obs, _ = ours.reset(seed=seed)
        expected, _ = theirs.reset(seed=seed)
        expect_same_observation(obs, expected, where)
        actions = np.random.default_rng(seed)
        for step in range(1000):
            action = actions.uniform(-1, 1, ours.action_space.shape).astype(np.float32)
            got, want = ours.step(action), theirs.step(action)
            assert_same_step(got, want, f"{where} step {step}")
            if got[2] or got[3]:
                break
        assert got[2] or got[3], f"{where}: no end within 1000 steps"


def test_a_crash_into_a_wall_or_a_parked_vehicle_ends_with_the_collision_reward():
    """Full throttle straight ahead from the centre: the ego crashes into a wall (parking-v0) and
    the episode ends with -5 added, as upstream's."""
    require("highway_env")
    for env_id, seed in [("parking-v0", 1), ("parking-parked-v0", 4)]:
        ours, theirs = sarad.make(env_id), gymnasium.make(env_id)
        ours.reset(seed=seed)
        theirs.reset(seed=seed)
        for step in range(200):
            got, want = ours.step(np.array([1, 0], np.float32)), theirs.step(np.array([1, 0], np.float32))
            assert_same_step(got, want, f"{env_id} seed {seed} step {step}")
            if got[2] or got[3]:
                break
        assert got[4]["crashed"] and got[2], env_id


def test_bad_actions_raise_and_step_nothing():
    env = sarad.make("parking-v0")
    env.reset(seed=0)
    state = env.unwrapped.get_state()
    for bad, match in [([2.0, 0.0], "outside"), ([float("nan"), 0.0], "NaN|not a number|finite"),
                       ([0.5], "shape"), ("fast", "numbers")]:
        with pytest.raises(ValueError, match=match):
            env.step(bad)
        assert env.unwrapped.get_state() == state, bad
    with pytest.raises(ValueError, match="DiscreteMetaAction"):
        sarad.make("parking-v0", config={"action": {"type": "DiscreteMetaAction"}})
    with pytest.raises(ValueError, match="action.speed: unknown key"):
        sarad.make("parking-v0", config={"action": {"type": "ContinuousAction", "speed": 1}})


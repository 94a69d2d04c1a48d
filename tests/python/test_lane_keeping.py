"""lane-keeping-v0 (docs/spec/lane-keeping.md) live against highway-env 1.12.1: random seeds, random
continuous (or discrete) actions and config overrides drawn from the env's own default keys (the
noise, the frequencies, the action and observation sub-configs), every step to the episode's end
(its TimeLimit of 200 steps); the spaces, the errors, snapshots and the env checkers.

SARAD_LIVE_CASES (default 3) sets the number of drawn episodes.
"""

from __future__ import annotations

import os
import pickle
import random
import warnings

import gymnasium
from gymnasium.utils.env_checker import check_env
import numpy as np
import pytest

import sarad
from conftest import require

CASES = int(os.environ.get("SARAD_LIVE_CASES", "3"))
ATTRIBUTES = ["state", "derivative", "reference_state"]


def random_config(rng: random.Random) -> dict:
    """Overrides of LaneKeepingEnv's default keys, each drawn or left to its default."""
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
        if rng.random() < 0.6:
            action["steering_range"] = rng.choice([[-0.3, 0.3], [-np.pi / 2, np.pi / 4], [-2.0, 2.0]])
        if action["longitudinal"] and rng.random() < 0.7:
            action["acceleration_range"] = rng.choice([[-5, 5], [-9, 1], [-2, 4]])
        if action["type"] == "ContinuousAction" and action["longitudinal"] and rng.random() < 0.4:
            action["speed_range"] = rng.choice([[0, 12], [-3, 20]])
        if action["type"] == "DiscreteAction":
            action["actions_per_axis"] = rng.choice([2, 3, 5])
        config["action"] = action
    if rng.random() < 0.4:
        attributes = rng.sample(ATTRIBUTES, rng.randint(1, 3))
        config["observation"] = {"type": "AttributesObservation", "attributes": attributes}
    return config


def assert_same_observation(got, want, at: str) -> None:
    assert list(got) == list(want), at
    for key in want:
        assert got[key].shape == want[key].shape == (4, 1) and got[key].dtype == want[key].dtype, f"{at} {key}"
        np.testing.assert_allclose(got[key], want[key], atol=1e-6, rtol=0, err_msg=f"{at} {key}")


def run_alongside(config: dict, seed: int, action_seed: int) -> int:
    """sarad's lane-keeping-v0 and highway-env's, made with `config`, reset with `seed` and stepped with
    the same random actions to the episode's end: the spaces, every observation (keys in order, shape,
    dtype, values), reward, flags and info agree within 1e-6. Returns the steps."""
    require("highway_env")
    ours = sarad.make("lane-keeping-v0", config=config)
    theirs = gymnasium.make("lane-keeping-v0", config=config)
    where = f"lane-keeping-v0 (seed {seed}, config {config})"
    assert ours.observation_space == theirs.observation_space, where
    assert ours.action_space == theirs.action_space, where
    obs, info = ours.reset(seed=seed)
    expected, expected_info = theirs.reset(seed=seed)
    assert_same_observation(obs, expected, f"{where} reset")
    assert list(info) == list(expected_info) == ["speed", "crashed", "action"], where
    assert info["speed"] == pytest.approx(expected_info["speed"], abs=1e-6) and not info["crashed"], where
    rng = np.random.default_rng(action_seed)
    for step in range(1000):
        if isinstance(ours.action_space, gymnasium.spaces.Box):
            action = rng.uniform(-1, 1, ours.action_space.shape).astype(np.float32)
        else:
            action = int(rng.integers(ours.action_space.n))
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
    assert list(obs) == ATTRIBUTES
    assert obs in env.observation_space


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
    with pytest.raises(ValueError, match=message):
        sarad.make("lane-keeping-v0", config=config)


def test_the_bicycle_and_its_observation_are_lane_keepings_alone():
    with pytest.raises(ValueError, match="lane-keeping-v0 only"):
        sarad.make("highway-v0", config={"action": {"type": "ContinuousAction", "dynamical": True}})
    with pytest.raises(ValueError, match="AttributesObservation"):
        sarad.make("highway-v0", config={"observation": {"type": "AttributesObservation", "attributes": ["state"]}})


def test_snapshots_carry_the_bicycle_and_the_noise():
    env = sarad.make("lane-keeping-v0", config={"state_noise": 0.3}).unwrapped
    env.reset(seed=11)
    for value in np.linspace(-1, 1, 25):
        env.step(np.array([value], dtype=np.float32))
    saved = env.get_state()
    copy = pickle.loads(pickle.dumps(env))
    actions = [np.array([a], dtype=np.float32) for a in np.random.default_rng(3).uniform(-1, 1, 30)]
    want = [env.step(a) for a in actions]
    env.set_state(saved)
    for replay in (env, copy):
        for action, expected in zip(actions, want):
            got = replay.step(action)
            for key in expected[0]:
                np.testing.assert_array_equal(got[0][key], expected[0][key])
            assert got[1:] == expected[1:]


def test_a_random_episode_renders():
    env = sarad.make("lane-keeping-v0", render_mode="rgb_array")
    env.reset(seed=2)
    frames = [env.render()]
    for _ in range(20):
        env.step(env.action_space.sample())
    frames.append(env.render())
    for frame in frames:
        assert frame.shape == (250, 600, 3) and frame.dtype == np.uint8
    assert not np.array_equal(frames[0], frames[1]), "the ego moved"


def test_gymnasium_and_sb3_env_checkers_pass():
    env = gymnasium.make("sarad/lane-keeping-v0")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    assert [str(w.message) for w in caught] == []
    require("stable_baselines3")
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        sb3_check_env(env.unwrapped, warn=True)
    # SB3 recommends flattening the (4, 1) entries of a Dict observation
    assert [str(w.message) for w in caught if "unconventional shape" not in str(w.message)] == []

"""Stepping a sarad env beside highway-env's own, live: the one comparison of the road tests."""

from __future__ import annotations

import os
import random

import gymnasium
import numpy as np
import pytest

import sarad
from conftest import require


def cases(default: int) -> int:
    """How many drawn cases (seeds and configs) a live test runs: `default` under `make test`, times
    SARAD_LIVE_SCALE (a whole number; `make test-live` runs 5 times as many)."""
    scale = os.environ.get("SARAD_LIVE_SCALE", "1")
    if not scale.isdigit() or int(scale) < 1:
        raise ValueError(f"SARAD_LIVE_SCALE: {scale!r} is not a whole number of at least 1")
    return default * int(scale)


def random_action(space: gymnasium.Space, rng: np.random.Generator):
    """A uniform draw from a Box (float32 in [-1, 1], the continuous actions' range) or a Discrete space."""
    if isinstance(space, gymnasium.spaces.Box):
        return rng.uniform(-1, 1, space.shape).astype(np.float32)
    return int(rng.integers(space.n))


def assert_step_refused(env, action, message: str) -> None:
    """env.step(action) raises a one-line ValueError containing `message` and changes nothing."""
    before = env.unwrapped.get_state()
    with pytest.raises(ValueError) as error:
        env.step(action)
    assert message in str(error.value) and "\n" not in str(error.value)
    assert env.unwrapped.get_state() == before, "no draw, no motion"


def episode_alongside(env_id: str, config: dict, seed: int, rng: random.Random, steps: int, terms: list[str],
                      compare_action: bool = True, compare_spaces: bool = True) -> bool:
    """sarad's `env_id` and highway-env's, made with `config` and reset with `seed` (the same
    observation space when `compare_spaces`, the same first observation), then step_alongside."""
    require("highway_env")
    ours = sarad.make(env_id, config=config)
    theirs = gymnasium.make(env_id, config=config)
    if compare_spaces:
        assert ours.observation_space == theirs.observation_space
    obs, _ = ours.reset(seed=seed)
    expected, _ = theirs.reset(seed=seed)
    assert_same_observation(obs, expected, f"{env_id} reset")
    return step_alongside(ours, theirs, rng, steps, terms, f"{env_id} (seed {seed}, config {config})", compare_action)


def drawn_episode_alongside(env_id: str, config: dict, seed: int, action_seed: int, steps: int,
                            terms: list[str] | None = None, compare_spaces: bool = True) -> bool:
    """sarad's `env_id` and highway-env's, made with `config` and reset with `seed` (the same action space,
    the same observation space when `compare_spaces`, the same first observation and reset reward terms),
    then stepped with the same random_action draws from numpy.random.default_rng(action_seed) (float32
    values uniform in [-1, 1], or uniform ids) until the episode ends or `steps` steps pass, each step
    agreeing as assert_same_step says (`terms`: None, highway-env's own). Returns whether the episode ended."""
    require("highway_env")
    ours = sarad.make(env_id, config=config)
    theirs = gymnasium.make(env_id, config=config)
    where = f"{env_id} (seed {seed}, config {config})"
    assert ours.action_space == theirs.action_space, where
    if compare_spaces:
        assert ours.observation_space == theirs.observation_space, where
    obs, info = ours.reset(seed=seed)
    expected, expected_info = theirs.reset(seed=seed)
    assert_same_observation(obs, expected, f"{where} reset")
    assert list(info["rewards"]) == list(expected_info["rewards"]) == (terms or list(expected_info["rewards"])), where
    rng = np.random.default_rng(action_seed)
    for step in range(steps):
        action = random_action(ours.action_space, rng)
        got, want = ours.step(action), theirs.step(action)
        assert_same_step(got, want, f"{where} step {step} action {action!r}", terms)
        if got[2] or got[3]:
            return True
    return False


def step_alongside(ours, theirs, rng: random.Random, steps: int, terms: list[str], where: str,
                   compare_action: bool = True) -> bool:
    """Steps both (just reset) envs with the same actions, IDLE 40 % of the time, else uniform over
    the action space (a Tuple's: so for each agent), until the episode ends or `steps` steps pass. Every step's observation (shape,
    dtype, values), reward, flags, info (speed, crashed, is_success, agents_rewards and
    agents_terminated where highway-env has them, the action when `compare_action`, the reward
    `terms` in order) and available actions agree within 1e-6. Returns whether the episode ended."""
    assert ours.action_space == theirs.action_space, where
    def draw(space):
        return 1 if rng.random() < 0.4 else rng.randrange(space.n)

    for step in range(steps):
        space = ours.action_space
        action = tuple(draw(s) for s in space.spaces) if isinstance(space, gymnasium.spaces.Tuple) else draw(space)
        got, want = ours.step(action), theirs.step(action)
        at = f"{where} step {step}"
        assert_same_step(got, want, at, terms, compare_action)
        assert list(ours.unwrapped.get_available_actions()) == list(theirs.unwrapped.get_available_actions()), at
        # under the MultiAgentWrapper terminated is a tuple per agent: the env's own rule ends the episode
        terminated = theirs.unwrapped._is_terminated() if isinstance(got[2], tuple) else got[2]
        if terminated or got[3]:
            return True
    return False


def assert_same_observation(got, want, at: str) -> None:
    """Equal observations within 1e-6 (shape, dtype, values): arrays, dicts of them (GoalEnv's: the
    same keys in the same order) or tuples of them (MultiAgentObservation)."""
    if isinstance(want, dict):
        assert isinstance(got, dict) and list(got) == list(want), at
        for key in want:
            assert_same_observation(got[key], want[key], f"{at} {key}")
        return
    if isinstance(want, tuple):
        assert isinstance(got, tuple) and len(got) == len(want), at
        for k, (g, w) in enumerate(zip(got, want)):
            assert_same_observation(g, w, f"{at} agent {k}")
        return
    assert got.shape == want.shape and got.dtype == want.dtype, at
    np.testing.assert_allclose(got, want, atol=1e-6, rtol=0, err_msg=at)


def assert_same_step(got: tuple, want: tuple, at: str, terms: list[str] | None = None,
                     compare_action: bool = True) -> None:
    """One step's results agree: the observation (assert_same_observation), reward, flags and info
    (speed, crashed, is_success, agents_rewards and agents_terminated where highway-env has them,
    the action when `compare_action`, the reward `terms` in order, or highway-env's own when None)
    within 1e-6."""
    assert_same_observation(got[0], want[0], at)
    assert type(got[1]) is type(want[1]) or not isinstance(want[1], tuple), f"{at} reward"
    assert got[1] == pytest.approx(want[1], abs=1e-6), at  # a float, or the MultiAgentWrapper's tuple
    assert got[2:4] == want[2:4], at
    info, expected = got[4], want[4]
    assert info["speed"] == pytest.approx(expected["speed"], abs=1e-6), at
    assert info["crashed"] == expected["crashed"], at
    assert ("is_success" in info) == ("is_success" in expected), at
    if "is_success" in expected:
        assert info["is_success"] == expected["is_success"], at
    for key in ("agents_rewards", "agents_terminated"):
        assert (key in info) == (key in expected), f"{at} {key}"
        if key in expected:
            assert isinstance(info[key], tuple) and len(info[key]) == len(expected[key]), f"{at} {key}"
            np.testing.assert_allclose(np.array(info[key], dtype=float), np.array(expected[key], dtype=float),
                                       atol=1e-6, rtol=0, err_msg=f"{at} {key}")
    if compare_action:
        assert np.array_equal(np.asarray(info["action"]), np.asarray(expected["action"])), at
    if "rewards" not in expected:  # envs without _rewards (parking)
        assert "rewards" not in info and not terms, at
        return
    if terms is None:
        terms = list(expected["rewards"])
    assert list(info["rewards"]) == list(expected["rewards"]) == terms, at
    for term in terms:
        assert info["rewards"][term] == pytest.approx(float(expected["rewards"][term]), abs=1e-6), f"{at} {term}"

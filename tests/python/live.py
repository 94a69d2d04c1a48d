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
    np.testing.assert_allclose(obs, expected, atol=1e-6, rtol=0)
    return step_alongside(ours, theirs, rng, steps, terms, f"{env_id} (seed {seed}, config {config})", compare_action)


def step_alongside(ours, theirs, rng: random.Random, steps: int, terms: list[str], where: str,
                   compare_action: bool = True) -> bool:
    """Steps both (just reset) envs with the same actions, IDLE 40 % of the time, else uniform over
    the action space, until the episode ends or `steps` steps pass. Every step's observation (shape,
    dtype, values), reward, flags, info (speed, crashed, is_success, agents_rewards and
    agents_terminated where highway-env has them, the action when `compare_action`, the reward
    `terms` in order) and available actions agree within 1e-6. Returns whether the episode ended."""
    assert ours.action_space == theirs.action_space, where
    for step in range(steps):
        action = 1 if rng.random() < 0.4 else rng.randrange(ours.action_space.n)
        got, want = ours.step(action), theirs.step(action)
        at = f"{where} step {step}"
        assert_same_step(got, want, at, terms, compare_action)
        assert ours.unwrapped.get_available_actions() == theirs.unwrapped.get_available_actions(), at
        if got[2] or got[3]:
            return True
    return False


def assert_same_step(got: tuple, want: tuple, at: str, terms: list[str] | None = None,
                     compare_action: bool = True) -> None:
    """One step's results agree: the observation (shape, dtype, values), reward, flags and info
    (speed, crashed, is_success, agents_rewards and agents_terminated where highway-env has them,
    the action when `compare_action`, the reward `terms` in order, or highway-env's own when None)
    within 1e-6."""
    assert got[0].shape == want[0].shape and got[0].dtype == want[0].dtype, at
    np.testing.assert_allclose(got[0], want[0], atol=1e-6, rtol=0, err_msg=at)
    assert got[1] == pytest.approx(want[1], abs=1e-6), at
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
        assert np.array_equal(info["action"], expected["action"]), at
    if terms is None:
        terms = list(expected["rewards"])
    assert list(info["rewards"]) == list(expected["rewards"]) == terms, at
    for term in terms:
        assert info["rewards"][term] == pytest.approx(float(expected["rewards"][term]), abs=1e-6), f"{at} {term}"

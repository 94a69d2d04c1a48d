"""The vector env against N single envs stepped one by one."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest

import sarad
from sarad.vector import HighwayVectorEnv

CONFIG = {"vehicles_count": 8, "duration": 6}  # short episodes: many autoresets


@pytest.mark.parametrize("threads", [1, 2])
def test_next_step_autoreset_equals_single_envs(threads):
    n = 5
    vec = HighwayVectorEnv("sarad/highway-fast-v0", n, config=CONFIG, threads=threads)
    singles = [sarad.make("highway-fast-v0", config=CONFIG) for _ in range(n)]
    obs, infos = vec.reset(seed=40)
    for i, env in enumerate(singles):
        o, info = env.reset(seed=40 + i)
        np.testing.assert_array_equal(obs[i], o)
        assert infos["speed"][i] == info["speed"] and infos["_speed"][i]
    rng = np.random.default_rng(0)
    autoresets = 0
    needs_reset = [False] * n
    for _ in range(40):
        actions = rng.integers(0, 5, size=n)
        obs, rewards, terminated, truncated, infos = vec.step(actions)
        assert obs.shape == (n, 5, 5) and obs.dtype == np.float32
        for i, env in enumerate(singles):
            if needs_reset[i]:
                o, info = env.reset()
                r, te, tr = 0.0, False, False
                autoresets += 1
            else:
                o, r, te, tr, info = env.step(int(actions[i]))
            np.testing.assert_array_equal(obs[i], o)
            assert (rewards[i], terminated[i], truncated[i]) == (r, te, tr)
            assert infos["speed"][i] == info["speed"] and infos["crashed"][i] == info["crashed"]
            assert infos["rewards"]["high_speed_reward"][i] == info["rewards"]["high_speed_reward"]
            needs_reset[i] = te or tr
    assert autoresets >= n  # every env went through at least one autoreset


@pytest.mark.parametrize("threads", [1, 2])
def test_same_step_autoreset_returns_final_obs_and_info(threads):
    n = 4
    vec = HighwayVectorEnv("sarad/highway-fast-v0", n, config=CONFIG, threads=threads, autoreset_mode="same_step")
    assert vec.metadata["autoreset_mode"] == "same_step"
    singles = [sarad.make("highway-fast-v0", config=CONFIG) for _ in range(n)]
    vec.reset(seed=7)
    for i, env in enumerate(singles):
        env.reset(seed=7 + i)
    rng = np.random.default_rng(1)
    finals = 0
    for _ in range(30):
        actions = rng.integers(0, 5, size=n)
        obs, rewards, terminated, truncated, infos = vec.step(actions)
        for i, env in enumerate(singles):
            o, r, te, tr, info = env.step(int(actions[i]))
            assert (rewards[i], terminated[i], truncated[i]) == (r, te, tr)
            if te or tr:
                finals += 1
                assert infos["_final_obs"][i] and infos["_final_info"][i]
                np.testing.assert_array_equal(infos["final_obs"][i], o)
                assert infos["final_info"]["crashed"][i] == info["crashed"]
                assert infos["final_info"]["speed"][i] == info["speed"]
                o, info = env.reset()
            elif "_final_obs" in infos:
                assert not infos["_final_obs"][i] and infos["final_obs"][i] is None
            np.testing.assert_array_equal(obs[i], o)
            assert infos["speed"][i] == info["speed"]
    assert finals >= n


def test_same_step_autoreset_gives_the_resets_is_success_and_the_final_steps_in_final_info():
    # parking's reset info has is_success: where an episode ended, the info is
    # the new episode's reset info (Gymnasium 1.1), final_info the last step's
    n, config = 3, {"duration": 4}
    vec = HighwayVectorEnv("sarad/parking-ActionRepeat-v0", n, config=config, autoreset_mode="same_step")
    singles = [sarad.make("parking-ActionRepeat-v0", config=config) for _ in range(n)]
    _, infos = vec.reset(seed=11)
    for i, env in enumerate(singles):
        _, info = env.reset(seed=11 + i)
        assert infos["_is_success"][i] and infos["is_success"][i] == info["is_success"]
    rng = np.random.default_rng(3)
    finals = 0
    for _ in range(9):
        actions = rng.uniform(-1, 1, size=(n, 2))
        obs, _, terminated, truncated, infos = vec.step(actions)
        for i, env in enumerate(singles):
            o, _, te, tr, info = env.step(actions[i])
            assert (terminated[i], truncated[i]) == (te, tr)
            if te or tr:
                finals += 1
                assert infos["final_info"]["_is_success"][i]
                assert infos["final_info"]["is_success"][i] == info["is_success"]
                o, info = env.reset()
            assert infos["_is_success"][i] and infos["is_success"][i] == info["is_success"]
            np.testing.assert_array_equal(obs["observation"][i], o["observation"])
    assert finals >= 2 * n


def test_results_do_not_depend_on_the_thread_count():
    runs = []
    for threads in (1, 2):
        vec = HighwayVectorEnv("sarad/sarad-v0", 6, threads=threads)
        obs, _ = vec.reset(seed=3)
        trace = [obs]
        rng = np.random.default_rng(2)
        for _ in range(25):
            step = vec.step(rng.integers(0, 5, size=6))
            trace.extend(step[:4])
        runs.append(trace)
    for a, b in zip(*runs):
        np.testing.assert_array_equal(a, b)


def test_make_vec_returns_it_and_unseeded_resets_continue_each_generator():
    vec = gymnasium.make_vec("sarad/highway-v0", num_envs=3, vectorization_mode="vector_entry_point")
    assert isinstance(vec, HighwayVectorEnv) and vec.num_envs == 3
    assert vec.single_action_space == gymnasium.spaces.Discrete(5)
    assert vec.observation_space.shape == (3, 5, 5)
    first, _ = vec.reset(seed=0)
    second, _ = vec.reset()
    assert not np.array_equal(first, second)
    again, _ = vec.reset(seed=0)
    np.testing.assert_array_equal(first, again)


def test_bad_arguments_raise():
    with pytest.raises(gymnasium.error.NameNotFound):
        HighwayVectorEnv("highway-v0", 2)
    with pytest.raises(ValueError, match="num_envs"):
        HighwayVectorEnv("sarad/highway-v0", 0)
    with pytest.raises(ValueError, match="autoreset_mode"):
        HighwayVectorEnv("sarad/highway-v0", 2, autoreset_mode="sometimes")
    vec = HighwayVectorEnv("sarad/highway-v0", 2)
    with pytest.raises(gymnasium.error.ResetNeeded):
        vec.step([1, 1])
    vec.reset(seed=0)
    with pytest.raises(ValueError, match=r"expected shape \(2,\)"):
        vec.step([1, 1, 1])
    with pytest.raises(ValueError, match="is not one of 0..4"):
        vec.step([1, 7])
    with pytest.raises(ValueError, match="unknown key"):
        HighwayVectorEnv("sarad/highway-v0", 2, config={"lanez": 3})
    # a multi-agent env's tuples are Gymnasium's SyncVectorEnv's to batch (make_vec gives it)
    with pytest.raises(ValueError, match="observations and info are not HighwayVectorEnv's arrays"):
        HighwayVectorEnv("sarad/intersection-multi-agent-v0", 2)

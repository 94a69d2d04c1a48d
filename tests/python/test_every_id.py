"""What every id must do, whatever its road, observation and action: snapshots (get_state/set_state,
pickle) continue exactly, and ``gymnasium.make_vec`` steps the same episodes as single envs. Each id's
own rules are checked against highway-env in its own file (test_merge.py, ...); the env checkers
over every id are in test_env.py."""

from __future__ import annotations

import pickle

import gymnasium
import numpy as np
import pytest

import sarad

IDS = list(sarad.ENV_IDS)


def assert_same(got, want, where="obs", ordered=True):
    """Equal observations or infos, element for element: arrays, numbers, and dicts or tuples of them;
    dict keys in the same order when `ordered` (a vector env's Dict batches follow its space's sorted
    keys, a single env's highway-env's order)."""
    if isinstance(want, dict):
        assert (list(got) == list(want)) if ordered else (sorted(got) == sorted(want)), where
        for key in want:
            assert_same(got[key], want[key], f"{where}[{key!r}]", ordered)
    elif isinstance(want, tuple):
        assert isinstance(got, tuple) and len(got) == len(want), where
        for i, (g, w) in enumerate(zip(got, want)):
            assert_same(g, w, f"{where}[{i}]", ordered)
    else:
        np.testing.assert_array_equal(got, want, err_msg=where)


def ended(terminated, truncated) -> bool:
    """A step's end flags (the MultiAgentWrapper's terminated: a tuple per agent, any of them)."""
    return bool((any(terminated) if isinstance(terminated, tuple) else terminated) or truncated)


def seeded_actions(space: gymnasium.Space, n: int, seed: int) -> list:
    space.seed(seed)
    return [space.sample() for _ in range(n)]


@pytest.mark.parametrize("env_id", IDS)
def test_snapshots_and_pickled_envs_continue_exactly(env_id):
    env = gymnasium.make(env_id).unwrapped
    env.reset(seed=3)
    for action in seeded_actions(env.action_space, 2, seed=1):
        _, _, terminated, truncated, _ = env.step(action)
        assert not ended(terminated, truncated), "a seed whose episode lasts past the snapshot"
    state = env.get_state()
    copy = pickle.loads(pickle.dumps(env))
    actions = seeded_actions(env.action_space, 8, seed=2)
    want = []
    for action in actions:
        want.append(env.step(action))
        if ended(*want[-1][2:4]):
            break
    for replay in (copy, env):
        if replay is env:
            env.set_state(state)
        for action, expected in zip(actions, want):
            got = replay.step(action)
            assert_same(got[0], expected[0])
            assert got[1:4] == expected[1:4]
            assert_same(got[4], expected[4], "info")


# The vector env's infos leave out the action (the caller's own). At reset a single env reports an
# action drawn from its action space and that action's reward terms (highway-env's
# action_space.sample()), which the vector env does not draw.
VECTOR_INFO_OMITS = {"action"}
VECTOR_RESET_INFO_OMITS = {"action", "rewards"}


def assert_vector_info(infos: dict, i: int, info: dict, where="info", omits=VECTOR_INFO_OMITS):
    """A vector env's infos (arrays with their `_key` masks) hold env i's single info."""
    for key, value in info.items():
        if key in omits:
            continue
        assert infos[f"_{key}"][i], f"{where}[{key!r}] of env {i}"
        if isinstance(value, dict):
            assert_vector_info(infos[key], i, value, f"{where}[{key!r}]", omits=())
        else:
            assert_same(infos[key][i], value, f"{where}[{key!r}] of env {i}")


@pytest.mark.parametrize("env_id", IDS)
def test_make_vec_steps_the_same_episodes_as_single_envs(env_id):
    if env_id in sarad.MULTI_AGENT_WRAPPER_IDS:
        # registered with the MultiAgentWrapper, as highway-env's ids are: Gymnasium refuses (a tuple reward
        # per agent is nothing a vector env holds either)
        with pytest.raises(gymnasium.error.Error, match="additional_wrappers"):
            gymnasium.make_vec(env_id, num_envs=2, vectorization_mode="vector_entry_point")
        return
    n = 3
    vec = gymnasium.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point")
    singles = [gymnasium.make(env_id) for _ in range(n)]
    assert vec.single_observation_space == singles[0].observation_space
    assert vec.single_action_space == singles[0].action_space
    def each(batch):  # env by env, whatever the observation space (a Box, a Dict, ...)
        return list(gymnasium.vector.utils.iterate(vec.observation_space, batch))

    obs, infos = vec.reset(seed=7)
    for i, env in enumerate(singles):
        o, info = env.reset(seed=7 + i)
        assert_same(each(obs)[i], o, ordered=False)
        assert_vector_info(infos, i, info, omits=VECTOR_RESET_INFO_OMITS)
    action_rows = seeded_actions(vec.single_action_space, 4 * n, seed=0)
    for step in range(4):
        rows = action_rows[step * n:(step + 1) * n]
        actions = gymnasium.vector.utils.concatenate(
            vec.single_action_space, rows, gymnasium.vector.utils.create_empty_array(vec.single_action_space, n))
        obs, reward, terminated, truncated, infos = vec.step(actions)
        for i, env in enumerate(singles):
            o, r, te, tr, info = env.step(rows[i])
            assert_same(each(obs)[i], o, ordered=False)
            assert (reward[i], terminated[i], truncated[i]) == (r, te, tr)
            assert_vector_info(infos, i, info)
        if terminated.any() or truncated.any():
            break  # the vector env resets it at its next step (next-step autoreset): test_vector.py

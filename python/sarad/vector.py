"""A vector env that steps N sarad envs in one call on a C++ thread pool."""

from __future__ import annotations

import copy
import json
import os
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces
from gymnasium.vector.utils import batch_space

from sarad import _core

#: Gymnasium's autoreset modes (gymnasium.vector.AutoresetMode in Gymnasium >= 1.1).
AUTORESET_MODES = ("next_step", "same_step")


class HighwayVectorEnv(gymnasium.vector.VectorEnv):
    """``num_envs`` sarad envs of one id, stepped together with the GIL released.

    A ``gymnasium.vector.VectorEnv`` as Gymnasium 1.0 defines it: observations
    (num_envs, rows, columns) float32 (a GoalEnv's: a dict of (num_envs, features) float64
    arrays, the env class's ``_observation`` of the batch), actions ids or ContinuousAction rows
    (num_envs, size), rewards float64, terminations and truncations bool,
    infos as a dict of arrays each with its ``"_key"`` mask (``speed``, ``crashed``,
    ``rewards``). ``reset(seed=s)`` seeds env i with ``s + i``; without a seed every env
    continues its own generator.

    ``autoreset_mode="next_step"`` (Gymnasium 1.0's only mode): the step after an env's episode
    ended resets it, ignoring its action, with reward 0 and no flags. ``"same_step"``
    (Gymnasium 1.1's ``AutoresetMode.SAME_STEP``): the ending step resets at once and puts the
    last observation and info under ``infos["final_obs"]`` / ``infos["final_info"]``.

    ``threads`` (default: the CPUs available, at most ``num_envs``) share the envs; results do
    not depend on it. Also made by ``gymnasium.make_vec(env_id, num_envs=N,
    vectorization_mode="vector_entry_point")``.
    """

    metadata = {"render_modes": [], "autoreset_mode": "next_step"}

    def __init__(
        self,
        env_id: str,
        num_envs: int,
        config: dict | None = None,
        threads: int | None = None,
        autoreset_mode: str = "next_step",
    ) -> None:
        from sarad import ENV_IDS

        if env_id not in ENV_IDS:
            raise gymnasium.error.NameNotFound(f"sarad has no env {env_id!r}; ids: {', '.join(ENV_IDS)}")
        if autoreset_mode not in AUTORESET_MODES:
            raise ValueError(f"autoreset_mode must be one of {AUTORESET_MODES}, got {autoreset_mode!r}")
        if not isinstance(num_envs, (int, np.integer)) or isinstance(num_envs, bool) or num_envs < 1:
            raise ValueError(f"num_envs must be an integer >= 1, got {num_envs!r}")
        if threads is None:
            threads = min(int(num_envs), len(os.sched_getaffinity(0)))
        elif not isinstance(threads, (int, np.integer)) or threads < 1:
            raise ValueError(f"threads must be an integer >= 1, got {threads!r}")
        env_class = ENV_IDS[env_id]
        if not env_class.THREADED_VECTOR_ENV:
            raise ValueError(f"{env_id}'s observations and info are not HighwayVectorEnv's arrays; "
                             f"use gymnasium.make_vec({env_id!r}, ...) (a SyncVectorEnv)")
        full_config = env_class.default_config()
        if config:
            if not isinstance(config, dict):
                raise TypeError(f"config must be a dict, got {type(config).__name__}")
            full_config.update(copy.deepcopy(config))
        try:
            text = json.dumps(full_config)
        except (TypeError, ValueError) as e:
            raise ValueError(f"config: not expressible as JSON ({e})") from None
        self._core = _core.VectorEnv(env_class.PRESET, text, int(num_envs), int(threads), autoreset_mode == "same_step")
        self.env_id = env_id
        self.num_envs = int(num_envs)
        self.threads = int(threads)
        self.autoreset_mode = autoreset_mode
        self.metadata = {**type(self).metadata, "autoreset_mode": autoreset_mode}
        # the single env's spaces, from its resolved config
        single = env_class(config=config)
        self._observation = single._observation  # the single env's observation layout, batched alike
        self.config = single.config
        self.single_observation_space = single.observation_space
        self.single_action_space = single.action_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._needs_reset = True

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[np.ndarray, dict]:
        """Resets every env: env i from ``seed + i``, or continuing its own generator."""
        if options:
            raise ValueError("HighwayVectorEnv.reset takes no options (make a new vector env for another config)")
        if seed is not None and not isinstance(seed, (int, np.integer)):
            raise ValueError(f"seed must be an integer (env i gets seed + i), got {seed!r}")
        obs, infos = self._core.reset(None if seed is None else int(seed))
        self._needs_reset = False
        return self._observation(obs), infos

    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict]:
        """Steps every env with its action; one call into C++ for all of them."""
        if self._needs_reset:
            raise gymnasium.error.ResetNeeded("Cannot call step() before calling reset()")
        if isinstance(self.single_action_space, spaces.Box):  # ContinuousAction
            obs, rewards, terminations, truncations, infos = self._core.step_continuous(
                np.asarray(actions, dtype=np.float64))
        else:
            obs, rewards, terminations, truncations, infos = self._core.step(np.asarray(actions))
        if "final_obs" in infos:
            final = infos["final_obs"]
            for i in range(self.num_envs):
                if final[i] is not None:
                    final[i] = self._observation(final[i])
        return self._observation(obs), rewards, terminations, truncations, infos


def sync_vector_env(env_id: str, num_envs: int, config: dict | None = None, **kwargs: Any) -> gymnasium.vector.SyncVectorEnv:
    """``num_envs`` envs of an id HighwayVectorEnv does not step (its class's THREADED_VECTOR_ENV false:
    lane-keeping-v0's empty info, the multi-agent ids' tuples) in Gymnasium's ``SyncVectorEnv`` (next-step autoreset; ``reset(seed=s)`` seeds env i with
    ``s + i``). What ``gymnasium.make_vec(env_id, vectorization_mode="vector_entry_point")`` makes for
    such an id; ``kwargs`` go to SyncVectorEnv."""
    from sarad import ENV_IDS

    if env_id not in ENV_IDS:
        raise gymnasium.error.NameNotFound(f"sarad has no env {env_id!r}; ids: {', '.join(ENV_IDS)}")
    if not isinstance(num_envs, (int, np.integer)) or isinstance(num_envs, bool) or num_envs < 1:
        raise ValueError(f"num_envs must be an integer >= 1, got {num_envs!r}")
    env_class = ENV_IDS[env_id]
    return gymnasium.vector.SyncVectorEnv([lambda: env_class(config=copy.deepcopy(config)) for _ in range(int(num_envs))],
                                          **kwargs)

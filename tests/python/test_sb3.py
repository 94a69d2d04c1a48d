"""Stable-Baselines3 trains on sarad as on highway-env (smoke)."""

from __future__ import annotations

import gymnasium

import sarad  # noqa: F401  (registers the ids)
from conftest import require


def test_dqn_learns_for_a_few_hundred_steps_and_drives_an_episode():
    sb3 = require("stable_baselines3")
    env = gymnasium.make("sarad/highway-fast-v0")
    model = sb3.DQN("MlpPolicy", env, learning_rate=1e-4, buffer_size=1000, learning_starts=100, batch_size=32,
                    gamma=0.9, train_freq=1, gradient_steps=1, target_update_interval=50, seed=0, device="cpu")
    model.learn(total_timesteps=300)
    assert model.num_timesteps == 300
    assert model._n_updates > 0
    obs, _ = env.reset(seed=1)
    steps = 0
    while True:
        action, _ = model.predict(obs, deterministic=True)
        assert env.action_space.contains(int(action))
        obs, reward, terminated, truncated, _ = env.step(int(action))
        steps += 1
        if terminated or truncated:
            break
    assert 1 <= steps <= 30  # highway-fast-v0: 30 s at 1 Hz


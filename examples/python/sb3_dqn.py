"""The paper's DQN baseline in Stable-Baselines3, on sarad instead of highway-env.

    python3 examples/python/sb3_dqn.py                  # 160,000 steps, the paper's budget
    python3 examples/python/sb3_dqn.py --steps 2000     # a quick look

The hyper-parameters are the paper's (DESIGN.md, "Agent"): an MLP 256 x 256, Adam lr 1e-4,
batch 32, a 15,000-transition buffer, gamma 0.9, one gradient step per env step, the target
network copied every 50 steps, epsilon from 1.0 to 0.05 over the first 10 % of the run.
"""

from __future__ import annotations

import argparse
import time

import gymnasium
from stable_baselines3 import DQN

import sarad  # noqa: F401  (registers the sarad/... ids)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=160_000, help="env steps to train")
    parser.add_argument("--env", default="sarad/sarad-v0", help="a sarad id, or highway-env's (import highway_env)")
    parser.add_argument("--episodes", type=int, default=10, help="greedy evaluation episodes afterwards")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()

    env = gymnasium.make(args.env)
    model = DQN("MlpPolicy", env, policy_kwargs={"net_arch": [256, 256]}, learning_rate=1e-4, batch_size=32,
                buffer_size=15_000, learning_starts=200, gamma=0.9, train_freq=1, gradient_steps=1,
                target_update_interval=50, exploration_fraction=0.1, exploration_final_eps=0.05,
                seed=args.seed, device="cpu")
    start = time.perf_counter()
    model.learn(total_timesteps=args.steps)
    seconds = time.perf_counter() - start
    print(f"trained {args.steps} steps in {seconds:.1f} s ({args.steps / seconds:.0f} env steps/s)")

    totals, crashes = [], 0
    for episode in range(args.episodes):
        obs, _ = env.reset(seed=1_000_000 + episode)
        total, done = 0.0, False
        while not done:
            action, _ = model.predict(obs, deterministic=True)
            obs, reward, terminated, truncated, info = env.step(int(action))
            total += reward
            done = terminated or truncated
        totals.append(total)
        crashes += info["crashed"]
    print(f"greedy: total reward {sum(totals) / len(totals):.2f} per episode, "
          f"collisions {100 * crashes / args.episodes:.0f} % over {args.episodes} episodes")


if __name__ == "__main__":
    main()

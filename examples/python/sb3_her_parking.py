"""SAC + HER on parking, in Stable-Baselines3: highway-env's own parking example, on sarad.

    python3 examples/python/sb3_her_parking.py                      # 200,000 steps, highway-env's budget
    python3 examples/python/sb3_her_parking.py --steps 3000         # a quick look
    python3 examples/python/sb3_her_parking.py --env parking-v0     # the same on highway-env (import highway_env)

The setup is highway-env's README example for parking-v0: SAC with a MultiInputPolicy of
256 x 256 x 256, a HerReplayBuffer relabelling 4 goals per transition with the "future"
strategy (it calls the env's ``compute_reward`` on batches), a 1e6-transition buffer, lr 1e-3,
gamma 0.95, batch 256. Then ``--episodes`` deterministic episodes from fixed seeds: the success
rate (``info["is_success"]`` at the episode's end) and the wall time of training.
"""

from __future__ import annotations

import argparse
import json
import time

import gymnasium
from stable_baselines3 import SAC, HerReplayBuffer


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=200_000, help="env steps to train")
    parser.add_argument("--env", default="sarad/parking-v0", help="a sarad id, or highway-env's (import highway_env)")
    parser.add_argument("--episodes", type=int, default=20, help="deterministic evaluation episodes afterwards")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    if args.env.startswith("sarad/"):
        import sarad  # noqa: F401  (registers the sarad/... ids)
    else:
        import highway_env  # noqa: F401  (registers highway-env's ids)

    env = gymnasium.make(args.env)
    model = SAC("MultiInputPolicy", env, replay_buffer_class=HerReplayBuffer,
                replay_buffer_kwargs={"n_sampled_goal": 4, "goal_selection_strategy": "future"},
                buffer_size=int(1e6), learning_rate=1e-3, gamma=0.95, batch_size=256,
                policy_kwargs={"net_arch": [256, 256, 256]}, seed=args.seed, device="cpu")
    start = time.perf_counter()
    model.learn(total_timesteps=args.steps)
    train_seconds = time.perf_counter() - start

    successes = crashes = 0
    start = time.perf_counter()
    for episode in range(args.episodes):
        obs, _ = env.reset(seed=1_000_000 + episode)
        done = False
        while not done:
            action, _ = model.predict(obs, deterministic=True)
            obs, _, terminated, truncated, info = env.step(action)
            done = terminated or truncated
        successes += bool(info["is_success"])
        crashes += bool(info["crashed"])
    eval_seconds = time.perf_counter() - start
    print(json.dumps({"env": args.env, "steps": args.steps, "seed": args.seed, "train_s": round(train_seconds, 1),
                      "episodes": args.episodes, "success_rate": successes / args.episodes,
                      "crash_rate": crashes / args.episodes, "eval_s": round(eval_seconds, 1)}))


if __name__ == "__main__":
    main()

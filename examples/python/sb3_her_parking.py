"""SAC + HER on parking, in Stable-Baselines3: highway-env's own parking example, on sarad.

    python3 examples/python/sb3_her_parking.py                      # 20,000 steps, the example's budget
    python3 examples/python/sb3_her_parking.py --steps 3000         # a quick look
    python3 examples/python/sb3_her_parking.py --env parking-v0     # the same on highway-env (import highway_env)

The setup is highway-env's scripts/parking_her.ipynb: SAC with a MultiInputPolicy of 512 x 512 x 512,
a HerReplayBuffer relabelling 4 goals per transition with the "future" strategy (it calls the env's
``compute_reward`` on batches), a 1e6-transition buffer, lr 1e-3, gamma 0.95, batch 1024, tau 0.05,
trained on parking-v0 without walls (``add_walls`` false) for 20,000 steps; learning starts after
500 steps, the longest episode (the notebook's SB3 default of 100 stops SB3 2.x's HER, which samples
finished episodes only: "Unable to sample before the end of the first episode"). Then ``--episodes``
deterministic episodes of the default parking-v0 (walls included, as the notebook's own look at the
agent) from the seeds 1,000,000 + k: the success rate (``info["is_success"]`` at the episode's end),
the crash rate and the wall time of training. One torch thread by default (``--threads``), so that
both envs' runs compare on the same footing.
"""

from __future__ import annotations

import argparse
import json
import time

import gymnasium
from stable_baselines3 import SAC, HerReplayBuffer


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=20_000, help="env steps to train")
    parser.add_argument("--env", default="sarad/parking-v0", help="a sarad id, or highway-env's (import highway_env)")
    parser.add_argument("--episodes", type=int, default=20, help="deterministic evaluation episodes afterwards")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--threads", type=int, default=1, help="torch threads (torch.set_num_threads)")
    args = parser.parse_args()
    if args.steps < 1 or args.episodes < 0 or args.threads < 1:
        parser.error("--steps and --threads must be >= 1, --episodes >= 0")
    import torch

    torch.set_num_threads(args.threads)
    if args.env.startswith("sarad/"):
        import sarad  # noqa: F401  (registers the sarad/... ids)
    else:
        import highway_env  # noqa: F401  (registers highway-env's ids)

    env = gymnasium.make(args.env, config={"add_walls": False})
    # SB3's HerReplayBuffer samples finished episodes only: learning starts after the longest one
    config = env.unwrapped.config
    longest_episode = int(config["duration"] * config["policy_frequency"])
    model = SAC("MultiInputPolicy", env, replay_buffer_class=HerReplayBuffer, learning_starts=longest_episode,
                replay_buffer_kwargs={"n_sampled_goal": 4, "goal_selection_strategy": "future"},
                buffer_size=int(1e6), learning_rate=1e-3, gamma=0.95, batch_size=1024, tau=0.05,
                policy_kwargs={"net_arch": [512, 512, 512]}, seed=args.seed, device="cpu")
    start = time.perf_counter()
    model.learn(total_timesteps=args.steps)
    train_seconds = time.perf_counter() - start

    env = gymnasium.make(args.env)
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
                      "episodes": args.episodes, "success_rate": successes / max(args.episodes, 1),
                      "crash_rate": crashes / max(args.episodes, 1), "eval_s": round(eval_seconds, 1)}))


if __name__ == "__main__":
    main()

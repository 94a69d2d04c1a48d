"""A batched loop over the threaded vector env: N envs stepped in one C++ call.

    python3 examples/python/vector_loop.py --envs 16 --steps 20000

Drives every env with the same simple rule on the batched observations (numpy only, no loop
over envs in Python) and reports the env steps per second and the collision rate.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from sarad.vector import HighwayVectorEnv

FASTER, IDLE, SLOWER = 3, 1, 4


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--envs", type=int, default=16)
    parser.add_argument("--threads", type=int, default=None, help="default: the CPUs available")
    parser.add_argument("--steps", type=int, default=20_000, help="env steps in all")
    args = parser.parse_args()

    envs = HighwayVectorEnv("sarad/highway-v0", args.envs, threads=args.threads)
    obs, _ = envs.reset(seed=0)
    episodes = crashes = 0
    start = time.perf_counter()
    for _ in range(max(1, args.steps // args.envs)):
        # rows: the ego, then the nearest vehicles relative to it; columns: presence, x, y, vx, vy
        others = obs[:, 1:, :]
        same_lane_ahead = (others[:, :, 0] > 0) & (np.abs(others[:, :, 2]) < 0.1) & (others[:, :, 1] > 0)
        gap = np.where(same_lane_ahead, others[:, :, 1], np.inf).min(axis=1)
        actions = np.where(gap < 0.1, SLOWER, np.where(gap > 0.3, FASTER, IDLE))
        obs, rewards, terminated, truncated, infos = envs.step(actions)
        done = terminated | truncated
        episodes += int(done.sum())
        crashes += int((terminated & infos["crashed"]).sum())
    seconds = time.perf_counter() - start
    steps = max(1, args.steps // args.envs) * args.envs
    print(f"{steps} env steps in {seconds:.2f} s: {steps / seconds:.0f} env steps/s on {envs.threads} threads")
    print(f"{episodes} episodes ended, {crashes} in a collision")


if __name__ == "__main__":
    main()

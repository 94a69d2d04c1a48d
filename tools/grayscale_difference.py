"""sarad's GrayscaleObservation beside highway-env's, pixel by pixel.

Steps sarad's env and highway-env's (pygame draws its frames) from the same seed with the same
actions (IDLE 40 % of the time, else uniform; the simulations are exact, so the states are equal)
and compares the newest frame of each observation: the mean absolute difference in grey levels
and the fraction of pixels differing by more than LEVEL. Prints one line per road; the figures
are those of the README and docs/simulator.md.

    PYTHONPATH=build-h/python:../shared/third_party/python /usr/bin/python3 tools/grayscale_difference.py \\
        [--seeds 0,1,2] [--steps 20] [--roads highway-v0,merge-v0]

highway-env draws nothing when SDL_VIDEODRIVER is "dummy" (EnvViewer.enabled); this tool and the
test that uses it (tests/python/test_grayscale.py) set "offscreen".
"""

from __future__ import annotations

import argparse
import os
import random

import numpy as np

# highway-env's documented example (observation.py), at its observation_shape of 128 x 64
OBSERVATION = {
    "type": "GrayscaleObservation",
    "observation_shape": (128, 64),
    "stack_size": 4,
    "weights": [0.2989, 0.5870, 0.1140],
}
ROADS = ("highway-v0", "merge-v0", "roundabout-v0", "intersection-v0")
LEVEL = 16  # [grey levels] palette colours differ by 30 or more, so a pixel past it is another colour


def frame_differences(env_id: str, observation: dict, seed: int, steps: int) -> list[np.ndarray]:
    """|sarad - highway-env| (int16, W x H) of the newest frame after reset and after each step,
    until the episode ends or `steps` steps pass."""
    import gymnasium

    import sarad

    os.environ["SDL_VIDEODRIVER"] = "offscreen"
    config = {"observation": observation}
    ours, theirs = sarad.make(env_id, config=config), gymnasium.make(env_id, config=config)
    assert ours.observation_space == theirs.observation_space, env_id
    got, _ = ours.reset(seed=seed)
    want, _ = theirs.reset(seed=seed)
    out = [np.abs(got[-1].astype(np.int16) - want[-1].astype(np.int16))]
    rng = random.Random(seed)
    for _ in range(steps):
        action = 1 if rng.random() < 0.4 else rng.randrange(ours.action_space.n)
        got_step, want_step = ours.step(action), theirs.step(action)
        assert got_step[2:4] == want_step[2:4], f"{env_id} seed {seed}: the episodes diverged"
        out.append(np.abs(got_step[0][-1].astype(np.int16) - want_step[0][-1].astype(np.int16)))
        if got_step[2] or got_step[3]:
            break
    ours.close()
    theirs.close()
    return out


def summary(differences: list[np.ndarray]) -> tuple[float, float, float]:
    """Mean absolute difference, fraction of pixels differing by more than LEVEL, and the largest
    per-frame such fraction."""
    stacked = np.stack(differences)
    per_frame = (stacked > LEVEL).mean(axis=(1, 2))
    return float(stacked.mean()), float(per_frame.mean()), float(per_frame.max())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", default="0,1,2")
    parser.add_argument("--steps", type=int, default=20)
    parser.add_argument("--roads", default=",".join(ROADS))
    args = parser.parse_args()
    seeds = [int(s) for s in args.seeds.split(",")]
    print(f"{'road':<18} frames  mean |diff|  pixels > {LEVEL}  worst frame")
    for road in args.roads.split(","):
        diffs = [d for seed in seeds for d in frame_differences(road, OBSERVATION, seed, args.steps)]
        mean, fraction, worst = summary(diffs)
        print(f"{road:<18} {len(diffs):6d}  {mean:11.2f}  {100 * fraction:10.2f} %  {100 * worst:9.2f} %")


if __name__ == "__main__":
    main()

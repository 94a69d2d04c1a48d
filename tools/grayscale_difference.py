"""sarad's GrayscaleObservation beside highway-env's, pixel by pixel.

Steps sarad's env and highway-env's (pygame draws its frames) from the same seed with the same
actions (IDLE 40 % of the time, else uniform; the simulations are exact, so the states are equal)
and compares the newest frame of each observation: the mean absolute difference in grey levels
and the share of pixels differing by more than LEVEL. Beside sarad's own frames, two deliberately
wrong ones show what a real regression costs: the frames flipped across y (a wrong orientation)
and drawn at a scaling 10 % too large. Prints one line per road and variant; the figures are those
of the README and docs/render.md.

    PYTHONPATH=build-lp/python:/work/shared/third_party/python /usr/bin/python3 tools/grayscale_difference.py \\
        [--seeds 0,1,2] [--steps 20] [--roads highway-v0,merge-v0]

highway-env draws nothing when SDL_VIDEODRIVER is "dummy" (EnvViewer.enabled); this tool and the
test that uses it (tests/python/test_grayscale.py) set "offscreen".
"""

from __future__ import annotations

import argparse
import os
import random

import numpy as np

# highway-env's documented example (observation.py), at an observation_shape of 128 x 64
OBSERVATION = {
    "type": "GrayscaleObservation",
    "observation_shape": (128, 64),
    "stack_size": 4,
    "weights": [0.2989, 0.5870, 0.1140],
}
ROADS = ("highway-v0", "merge-v0", "roundabout-v0", "intersection-v0")
LEVEL = 8  # [grey levels] out of 255
SCALING_ERROR = 1.1  # the wrong-scaling variant's factor on the env's scaling


def paired_frames(env_id: str, seed: int, steps: int) -> tuple[list[np.ndarray], dict[str, list[np.ndarray]]]:
    """highway-env's newest frames (W x H uint8) after reset and after each step, until the
    episode ends or `steps` steps pass, and sarad's on the same states: "sarad", and the
    regressions "flipped" (across y) and "scaled" (SCALING_ERROR times the env's scaling)."""
    import gymnasium
    import highway_env  # noqa: F401  (registers its ids)

    import sarad

    os.environ["SDL_VIDEODRIVER"] = "offscreen"
    config = {"observation": OBSERVATION}
    theirs = gymnasium.make(env_id, config=config)
    ours = sarad.make(env_id, config=config)
    scaling = SCALING_ERROR * theirs.unwrapped.config["scaling"]
    scaled = sarad.make(env_id, config={"observation": {**OBSERVATION, "scaling": scaling}})
    assert ours.observation_space == theirs.observation_space, env_id
    want = [theirs.reset(seed=seed)[0][-1]]
    got = [ours.reset(seed=seed)[0][-1]]
    got_scaled = [scaled.reset(seed=seed)[0][-1]]
    rng = random.Random(seed)
    for _ in range(steps):
        action = 1 if rng.random() < 0.4 else rng.randrange(ours.action_space.n)
        want_step, got_step = theirs.step(action), ours.step(action)
        assert got_step[2:4] == want_step[2:4], f"{env_id} seed {seed}: the episodes diverged"
        want.append(want_step[0][-1])
        got.append(got_step[0][-1])
        got_scaled.append(scaled.step(action)[0][-1])
        if got_step[2] or got_step[3]:
            break
    for env in (theirs, ours, scaled):
        env.close()
    return want, {"sarad": got, "flipped": [np.flip(f, axis=1) for f in got], "scaled": got_scaled}


def summary(ours: list[np.ndarray], theirs: list[np.ndarray]) -> tuple[float, float, float]:
    """Mean absolute difference [grey levels], share of pixels differing by more than LEVEL, and
    the largest share in one frame."""
    d = np.abs(np.stack(ours).astype(np.int16) - np.stack(theirs).astype(np.int16))
    per_frame = (d > LEVEL).mean(axis=(1, 2))
    return float(d.mean()), float(per_frame.mean()), float(per_frame.max())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", default="0,1,2")
    parser.add_argument("--steps", type=int, default=20)
    parser.add_argument("--roads", default=",".join(ROADS))
    args = parser.parse_args()
    seeds = [int(s) for s in args.seeds.split(",")]
    print(f"{'road':<16} {'frames':>6}  {'variant':<8} {'mean |diff|':>11}  {f'pixels > {LEVEL}':>12}  {'worst frame':>11}")
    for road in args.roads.split(","):
        theirs: list[np.ndarray] = []
        ours: dict[str, list[np.ndarray]] = {}
        for seed in seeds:
            want, got = paired_frames(road, seed, args.steps)
            theirs += want
            for name, frames in got.items():
                ours.setdefault(name, []).extend(frames)
        for name, frames in ours.items():
            mean, share, worst = summary(frames, theirs)
            print(f"{road:<16} {len(theirs):6d}  {name:<8} {mean:11.2f}  {100 * share:10.2f} %  {100 * worst:9.2f} %")


if __name__ == "__main__":
    main()

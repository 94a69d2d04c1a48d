"""Live differential test: sarad against highway-env 1.12.1 itself, in the same process."""

from __future__ import annotations

import random

import gymnasium
import numpy as np
import pytest

import sarad
from conftest import require
from live import cases

FEATURES = ["presence", "x", "y", "vx", "vy", "heading", "cos_h", "sin_h", "long_off", "lat_off", "ang_off"]
CASES = cases(24)


def random_case(rng: random.Random) -> tuple[str, dict, int]:
    """(preset, config, seed) drawn over the options the issue names."""
    preset = rng.choice(["highway-v0", "highway-fast-v0"])
    observation = {
        "type": "Kinematics",
        "vehicles_count": rng.randint(2, 10),  # 1: see the README (highway-env breaks its space)
        "features": rng.sample(FEATURES, rng.randint(1, len(FEATURES))),
        "absolute": rng.random() < 0.5,
        "normalize": rng.random() < 0.7,
        "clip": rng.random() < 0.7,
        "see_behind": rng.random() < 0.5,
        "order": "sorted",
    }
    config = {
        "lanes_count": rng.randint(2, 5),
        "vehicles_count": rng.randint(5, 30),
        "vehicles_density": round(rng.uniform(0.5, 2.0), 3),
        "observation": observation,
        "collision_reward": rng.choice([-1, -0.5, -2]),
        "right_lane_reward": rng.choice([0.1, 0, 0.3]),
        "high_speed_reward": rng.choice([0.4, 0.2, 1.0]),
        "reward_speed_range": rng.choice([[20, 30], [15, 35]]),
        "normalize_reward": rng.random() < 0.8,
        "duration": rng.choice([10, 20, 40]),
    }
    return preset, config, rng.randrange(10_000)


@pytest.mark.parametrize("case", range(CASES))
def test_every_step_equals_highway_env(case):
    require("highway_env")
    rng = random.Random(case)
    preset, config, seed = random_case(rng)
    ours = sarad.make(preset, config=config)
    theirs = gymnasium.make(preset, config=config)
    obs, _ = ours.reset(seed=seed)
    expected, _ = theirs.reset(seed=seed)
    np.testing.assert_allclose(obs, expected, atol=1e-6, rtol=0)
    for step in range(1000):
        action = rng.randrange(5)
        got = ours.step(action)
        want = theirs.step(action)
        where = f"case {case} ({preset}, seed {seed}) step {step}"
        np.testing.assert_allclose(got[0], want[0], atol=1e-6, rtol=0, err_msg=where)
        assert got[1] == pytest.approx(want[1], abs=1e-6), where
        assert got[2:4] == want[2:4], where
        assert got[4]["speed"] == pytest.approx(want[4]["speed"], abs=1e-6), where
        assert got[4]["crashed"] == want[4]["crashed"], where
        if got[2] or got[3]:
            break
    else:
        pytest.fail("the episode never ended")

"""GrayscaleObservation beside highway-env's (pygame draws its frames): the space, the frame stack,
the per-pixel difference of the frames on the same states (tools/grayscale_difference.py), pickles
carrying the stack, and bad options (and one stack per agent) refused."""

from __future__ import annotations

import pathlib
import pickle
import sys

import gymnasium
import numpy as np
import pytest

import sarad
from conftest import require

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "tools"))
import grayscale_difference  # noqa: E402

OBSERVATION = grayscale_difference.OBSERVATION

# The difference measured on these roads and seeds (tools/grayscale_difference.py --seeds 0,1
# --steps 20; mean |difference| in grey levels, share of pixels differing by more than LEVEL):
# highway-v0 0.11 and 0.18 %, merge-v0 0.10 and 0.16 %, roundabout-v0 1.28 and 1.59 % (its curved
# markings). The bounds are 2.5 to 3 times those (roundabout-v0's 1.6 times); the two regressions the tool draws, a frame
# flipped across y and a scaling 10 % off, measure 10 to 14 and 8 to 12 % on every road, and the
# renderer's rules before it followed pygame's pixel rounding measured 2.5 and 2.8 % on highway-v0
# (3.2 and 3.4 % on roundabout-v0).
# road: (mean |difference| bound, share of pixels > LEVEL bound)
BOUNDS = {
    "highway-v0": (0.3, 0.005),
    "merge-v0": (0.3, 0.005),
    "roundabout-v0": (2.0, 0.025),
}
SEEDS = (0, 1)


@pytest.fixture(autouse=True)
def _pygame_draws(monkeypatch):
    require("highway_env")
    require("pygame")
    monkeypatch.setenv("SDL_VIDEODRIVER", "offscreen")  # "dummy" turns highway-env's viewer off


def test_the_space_and_dtype_are_highway_envs():
    ours = sarad.make("highway-v0", config={"observation": OBSERVATION})
    theirs = gymnasium.make("highway-v0", config={"observation": OBSERVATION})
    assert ours.observation_space == theirs.observation_space
    assert ours.observation_space == gymnasium.spaces.Box(0, 255, (4, 128, 64), np.uint8)
    obs, _ = ours.reset(seed=0)
    assert obs.dtype == np.uint8 and obs.shape == (4, 128, 64)
    assert ours.observation_space.contains(obs)


def test_the_stack_shifts_as_highway_envs():
    ours = sarad.make("highway-v0", config={"observation": OBSERVATION})
    theirs = gymnasium.make("highway-v0", config={"observation": OBSERVATION})
    got, _ = ours.reset(seed=2)
    want, _ = theirs.reset(seed=2)

    def blank(stack: np.ndarray) -> list[bool]:
        return [not frame.any() for frame in stack]

    assert blank(got) == blank(want) == [True, True, True, False], "three zero frames, the first frame last"
    for step in range(4):
        previous, previous_theirs = got, want
        got, want = ours.step(3)[0], theirs.step(3)[0]
        np.testing.assert_array_equal(got[:3], previous[1:], err_msg=f"step {step}")
        np.testing.assert_array_equal(want[:3], previous_theirs[1:], err_msg=f"highway-env, step {step}")
        assert not np.array_equal(got[3], previous[3]), f"step {step}: the newest frame is new"
        zeros = max(0, 2 - step)
        assert blank(got) == blank(want) == [True] * zeros + [False] * (4 - zeros), f"step {step}"
    got, _ = ours.reset(seed=2)
    assert not got[:3].any(), "a reset starts a fresh stack"


@pytest.mark.parametrize("road", sorted(BOUNDS))
def test_the_frames_stay_close_to_highway_envs(road):
    mean_bound, share_bound = BOUNDS[road]
    theirs: list[np.ndarray] = []
    ours: dict[str, list[np.ndarray]] = {}
    for seed in SEEDS:
        want, got = grayscale_difference.paired_frames(road, seed, 20)
        theirs += want
        for name, frames in got.items():
            ours.setdefault(name, []).extend(frames)
    mean, share, _ = grayscale_difference.summary(ours["sarad"], theirs)
    level = grayscale_difference.LEVEL
    assert mean <= mean_bound, f"{road}: mean |difference| {mean:.3f} grey levels"
    assert share <= share_bound, f"{road}: {100 * share:.3f} % of the pixels differ by > {level}"
    for wrong in ("flipped", "scaled"):  # the bounds catch a real regression, by a wide margin
        mean, share, _ = grayscale_difference.summary(ours[wrong], theirs)
        assert mean > 2 * mean_bound and share > 2 * share_bound, f"{road}, {wrong}: {mean:.2f}, {100 * share:.2f} %"


def test_pickles_and_states_carry_the_stack():
    env = sarad.make("highway-v0", config={"observation": OBSERVATION})
    env.reset(seed=4)
    for _ in range(2):
        env.step(3)
    copy = pickle.loads(pickle.dumps(env))
    restored = sarad.make("highway-v0", config={"observation": OBSERVATION})
    restored.reset(seed=9)
    restored.unwrapped.set_state(env.unwrapped.get_state())
    want = env.step(0)[0]
    for other in (copy, restored):
        np.testing.assert_array_equal(other.step(0)[0], want)


@pytest.mark.parametrize(
    "change, key",
    [
        ({"observation_shape": None}, "observation.observation_shape"),
        ({"observation_shape": [128]}, "observation.observation_shape"),
        ({"stack_size": 0}, "observation.stack_size"),
        ({"weights": [0.3, 0.6]}, "observation.weights"),
        ({"scaling": 0}, "observation.scaling"),
        ({"centering_position": [0.5]}, "observation.centering_position"),
        ({"vehicles_count": 5}, "observation.vehicles_count: unknown key"),
    ],
)
def test_bad_options_are_refused(change, key):
    observation = {**OBSERVATION, **change}
    if change.get("observation_shape", 0) is None:
        del observation["observation_shape"]
    with pytest.raises(ValueError, match=key):
        sarad.make("highway-v0", config={"observation": observation})


def test_one_stack_per_agent_is_refused():
    """Under MultiAgentObservation each agent would need its own frame stack: refused, nothing built."""
    config = {"observation": {"type": "MultiAgentObservation", "observation_config": OBSERVATION}}
    with pytest.raises(ValueError, match='"GrayscaleObservation" under MultiAgentObservation'):
        sarad.make("intersection-multi-agent-v0", config=config)
    env = sarad.make("intersection-v0", config={"observation": OBSERVATION})  # one ego's view works
    obs, _ = env.reset(seed=0)
    assert obs.shape == (OBSERVATION["stack_size"], *OBSERVATION["observation_shape"]) and obs.dtype == np.uint8

"""The Gymnasium env: its API, the checkers, state round trips, and bad input."""

from __future__ import annotations

import copy
import os
import pickle
import random
import struct
import subprocess
import sys
import warnings

import gymnasium
from gymnasium.utils.env_checker import check_env
import numpy as np
import pytest

import sarad
from conftest import require

IDS = list(sarad.ENV_IDS)


def run(env, actions, seed):
    """Observations, rewards and flags of `actions` from reset(seed) (stops at the episode's end)."""
    obs, _ = env.reset(seed=seed)
    out = [obs]
    for a in actions:
        obs, reward, terminated, truncated, info = env.step(a)
        out.append((obs, reward, terminated, truncated, info["speed"], info["crashed"]))
        if terminated or truncated:
            break
    return out


# The checker's advice on an unbounded observation space, which highway-env's own space draws too:
# an unclipped observation's (exit's), OccupancyGrid's, Box(-inf, inf) clipped or not (the racetracks'),
# KinematicsGoal's (parking's, never clipped) and AttributesObservation's (lane-keeping's).
UNBOUNDED_ADVICE = ("observation space minimum value is -infinity", "observation space maximum value is infinity")


UNBOUNDED_FEATURES = ("heading", "long_off", "lat_off")  # Kinematics columns nothing bounds (sim::feature_range)


def is_unbounded_advice(env, message: str) -> bool:
    observation = env.unwrapped.config["observation"]
    unbounded = (observation["type"] in ("OccupancyGrid", "KinematicsGoal", "AttributesObservation")
                 or not observation.get("clip", True)
                 or any(f in UNBOUNDED_FEATURES for f in observation.get("features", ())))
    return unbounded and any(advice in message for advice in UNBOUNDED_ADVICE)


@pytest.mark.parametrize("env_id", IDS)
def test_gymnasium_env_checker_passes_without_warnings(env_id):
    rendered = "rgb_array" in sarad.ENV_IDS[env_id].metadata["render_modes"]
    env = gymnasium.make(env_id, render_mode="rgb_array" if rendered else None)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    assert [str(w.message) for w in caught if not is_unbounded_advice(env, str(w.message))] == []


# SB3's advice for any 2-D observation, highway-env's Kinematics included: it is about
# the policy network (flatten, or a custom policy), not about the env.
SB3_SHAPE_ADVICE = "has an unconventional shape (neither an image, nor a 1D vector)"
# and for the TimeToCollision grid (speeds x lanes x time, as highway-env's): SB3 takes any
# 3-D Box for an image and advises on CNN policies (uint8, [0, 255], 36 x 36 at least).
SB3_IMAGE_ADVICE = ("is an image but its `dtype`", "is an image but the upper and lower bounds",
                    "minimal resolution for an image")


def is_policy_advice(message: str) -> bool:
    return SB3_SHAPE_ADVICE in message or any(advice in message for advice in SB3_IMAGE_ADVICE)


# SB3 takes no Tuple spaces, which the multi-agent ids have (highway-env's own MultiAgentObservation and
# MultiAgentAction): its checker says so, as highway-env users see it, and checks the rest.
SB3_TUPLE_STATEMENTS = ("The observation space is a Tuple, this is currently not supported by Stable Baselines3",
                        "This type of action space is currently not supported by Stable Baselines 3")


@pytest.mark.parametrize("env_id", IDS)
def test_stable_baselines3_env_checker_passes_without_warnings(env_id):
    checker = require("stable_baselines3.common.env_checker")
    env = gymnasium.make(env_id)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        checker.check_env(env.unwrapped, warn=True)
    messages = [str(w.message) for w in caught]
    tuples = isinstance(env.observation_space, gymnasium.spaces.Tuple)
    for statement in SB3_TUPLE_STATEMENTS:
        assert any(statement in m for m in messages) == tuples, statement
    assert [m for m in messages if not is_policy_advice(m) and not is_unbounded_advice(env, m)
            and not any(statement in m for statement in SB3_TUPLE_STATEMENTS)] == []


@pytest.mark.parametrize("env_id", sarad.MULTI_AGENT_IDS)
def test_stable_baselines3_env_checker_passes_on_the_single_agent_view(env_id):
    """What SB3 can check of a multi-agent id (above, it refuses the Tuple spaces): the same env with one ego
    and its agents' own observation and action configs in place of MultiAgentObservation and MultiAgentAction."""
    checker = require("stable_baselines3.common.env_checker")
    config = sarad.make(env_id).unwrapped.config
    single = {"controlled_vehicles": 1, "observation": config["observation"]["observation_config"],
              "action": config["action"]["action_config"]}
    env = gymnasium.make(env_id, config=single)
    assert isinstance(env.observation_space, gymnasium.spaces.Box)
    assert isinstance(env.action_space, gymnasium.spaces.Discrete)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        checker.check_env(env.unwrapped, warn=True)
    assert [str(w.message) for w in caught if not is_policy_advice(str(w.message))] == []


def test_observation_bounds_hold_and_are_finite_where_the_config_bounds_them():
    env = sarad.make("highway-v0", config={"observation": {"type": "Kinematics", "features": [
        "presence", "x", "y", "vx", "vy", "heading", "cos_h", "sin_h", "long_off", "lat_off", "ang_off"]}})
    space = env.observation_space
    assert np.isfinite(space.low[:, [0, 1, 2, 3, 4, 6, 7, 10]]).all()
    assert np.isinf(space.high[:, [5, 8, 9]]).all()
    obs, _ = env.reset(seed=0)
    for _ in range(40):
        assert space.contains(obs)
        obs, _, terminated, truncated, _ = env.step(env.action_space.sample())
        if terminated or truncated:
            obs, _ = env.reset()
    unclipped = sarad.make("highway-v0", config={"observation": {"type": "Kinematics", "clip": False}})
    assert np.isinf(unclipped.observation_space.high[:, 1:]).all()


def test_the_module_syntax_imports_the_package():
    # Gymnasium 1.x has no plugin entry points; "module:id" imports the module first.
    env = gymnasium.make("sarad:sarad/highway-fast-v0")
    assert env.unwrapped.config["simulation_frequency"] == 5


def test_spaces_and_info_follow_highway_env():
    env = sarad.make("highway-v0", config={"observation": {"type": "Kinematics", "vehicles_count": 7,
                                                             "features": ["presence", "x", "y", "cos_h"]}})
    assert env.observation_space.shape == (7, 4)
    assert env.observation_space.dtype == np.float32
    assert env.action_space == gymnasium.spaces.Discrete(5)
    obs, info = env.reset(seed=1)
    assert obs.shape == (7, 4) and obs.dtype == np.float32
    obs, reward, terminated, truncated, info = env.step(3)
    assert set(info) == {"speed", "crashed", "action", "rewards"}
    assert info["action"] == 3
    assert set(info["rewards"]) == {"collision_reward", "right_lane_reward", "high_speed_reward", "on_road_reward"}
    assert isinstance(reward, float) and 0 <= reward <= 1


def test_configure_and_reset_options_take_effect_at_reset():
    env = sarad.make("highway-v0").unwrapped
    assert env.config["lanes_count"] == 4
    env.configure({"lanes_count": 2})
    env.reset(seed=0)
    assert env.config["lanes_count"] == 2
    assert "a road with 2 lanes" in env.scene_text()
    env.reset(seed=0, options={"config": {"vehicles_count": 3, "duration": 5}})
    assert env.config["vehicles_count"] == 3
    steps = 0
    while True:
        steps += 1
        if any(env.step(1)[2:4]):
            break
    assert steps <= 5
    env.config["lanes_count"] = 5  # editing the dict, as highway-env users do
    env.reset(seed=0)
    assert env.config["lanes_count"] == 5
    assert sorted(env.get_available_actions()) == sorted(set(env.get_available_actions()))


def test_unsupported_types_name_what_is_supported():
    with pytest.raises(ValueError, match=r'only "Kinematics", "TimeToCollision", "OccupancyGrid", "LidarObservation", '
                                         r'"GrayscaleObservation", "ExitObservation" \(exit\), "KinematicsGoal" \(parking\), '
                                         r'"AttributesObservation" \(lane-keeping\) and '
                                         r'"MultiAgentObservation" \(of one of them\) are supported'):
        sarad.make("highway-v0", config={"observation": {"type": "TupleObservation"}})
    with pytest.raises(ValueError, match='only "DiscreteMetaAction", "ContinuousAction", "DiscreteAction" and "MultiAgentAction"'):
        sarad.make("highway-v0", config={"action": {"type": "TupleAction"}})
    with pytest.raises(ValueError, match='action.type: "MultiAgentAction": sarad runs several agents on intersection only'):
        sarad.make("highway-v0", config={"action": {"type": "MultiAgentAction"}})


def test_render_returns_an_rgb_frame_of_the_configured_size():
    env = sarad.make("highway-v0", render_mode="rgb_array", config={"screen_width": 320, "screen_height": 90})
    env.reset(seed=2)
    frame = env.render()
    assert frame.shape == (90, 320, 3) and frame.dtype == np.uint8
    # the road's grey, the ego's green and white markings are all present
    colours = {tuple(c) for c in frame.reshape(-1, 3)}
    assert len(colours) >= 4


@pytest.mark.parametrize("env_id", IDS)
def test_every_road_renders_in_its_own_screen_size(env_id):
    env = gymnasium.make(env_id, render_mode="rgb_array")
    env.reset(seed=0)
    config, crashed = env.unwrapped.config, False
    # IDLE, or no steering and no acceleration for a ContinuousAction env
    idle = np.zeros(env.action_space.shape, np.float32) if isinstance(env.action_space, gymnasium.spaces.Box) else 1
    for _ in range(3):
        frame = env.render()
        assert frame.shape == (config["screen_height"], config["screen_width"], 3)
        assert (frame == 255).all(axis=2).sum() > 100, "white lane markings"
        # a plain Vehicle ego (ContinuousAction's) in highway-env's default yellow
        plain = isinstance(env.action_space, gymnasium.spaces.Box)
        ego = (255, 100, 100) if crashed else (200, 200, 0) if plain else (50, 200, 0)
        assert (frame == ego).all(axis=2).sum() > 40, "the ego, green or yellow (red once crashed)"
        # IDLE of every agent with MultiAgentAction (the MultiAgentWrapper's terminated is a tuple per agent)
        if isinstance(env.action_space, gymnasium.spaces.Tuple):
            idle = (1,) * len(env.action_space)
        _, _, terminated, truncated, info = env.step(idle)
        if np.any(terminated) or truncated:
            break
        crashed = info.get("crashed", False)  # lane-keeping's info is {}: it has nothing to crash into


def test_scene_text_is_the_versioned_text_of_the_llm_expert():
    env = sarad.make("sarad-v0")
    env.reset(seed=4)
    text = env.unwrapped.scene_text()
    assert text.startswith("You are driving on a road with 4 lanes")
    assert "Available actions:" in text and "Action_id: 1" in text


def test_a_restored_state_continues_exactly():
    env = sarad.make("highway-v0").unwrapped
    env.reset(seed=11)
    for a in [3, 3, 0]:
        env.step(a)
    state = env.get_state()
    actions = [1, 2, 4, 3, 1, 0, 1, 1]
    expected = [env.step(a) for a in actions]
    for restored in (env, pickle.loads(pickle.dumps(env))):
        restored.set_state(state)
        for a, e in zip(actions, expected):
            got = restored.step(a)
            np.testing.assert_array_equal(got[0], e[0])
            assert got[1:4] == e[1:4] and got[4] == e[4]
    clone = copy.deepcopy(env)
    np.testing.assert_array_equal(clone.step(1)[0], env.step(1)[0])
    # the generator is part of the state: the next unseeded episodes agree too
    np.testing.assert_array_equal(clone.reset()[0], env.reset()[0])


def test_step_before_reset_and_bad_actions_raise():
    env = sarad.make("highway-v0").unwrapped
    with pytest.raises(gymnasium.error.ResetNeeded):
        env.step(1)
    env.reset(seed=0)
    for bad in (5, -1, 1 << 40):
        with pytest.raises(ValueError, match="is not one of 0..4"):
            env.step(bad)
    with pytest.raises(ValueError, match="integer 0..4"):
        env.step("left")
    with pytest.raises(gymnasium.error.Error, match="greater or equal to zero"):
        env.reset(seed=-3)


def test_unknown_ids_keys_and_wrong_types_raise_with_the_cli_message():
    with pytest.raises(gymnasium.error.NameNotFound):
        sarad.make("highway-v9")
    with pytest.raises(ValueError, match="lanes_countt: unknown key.*lanes_count"):
        sarad.make("highway-v0", config={"lanes_countt": 3})
    with pytest.raises(ValueError, match="vehicles_count: expected an integer"):
        sarad.make("highway-v0", config={"vehicles_count": "many"})
    with pytest.raises(ValueError, match="not expressible as JSON"):
        sarad.make("highway-v0", config={"duration": object()})


def test_corrupt_state_bytes_raise_value_error():
    env = sarad.make("highway-v0").unwrapped
    env.reset(seed=5)
    state = bytearray(env.get_state())
    rng = random.Random(0)
    for _ in range(300):
        corrupt = bytearray(state)
        for _ in range(rng.randint(1, 8)):
            corrupt[rng.randrange(len(corrupt))] = rng.randrange(256)
        try:
            env.set_state(bytes(corrupt))
        except ValueError as e:
            assert "corrupt state bytes" in str(e)
            continue
        env.step(rng.randrange(5))  # what was accepted is a state a step can take
    for length in (0, 10, len(state) // 2, len(state) - 1):
        with pytest.raises(ValueError, match="corrupt state bytes"):
            env.set_state(bytes(state[:length]))
    with pytest.raises(ValueError, match="corrupt state bytes"):
        env.set_state(bytes(rng.randrange(256) for _ in range(200)))
    with pytest.raises(ValueError, match="not a sarad env state"):
        env.set_state(state.replace(b"sarad-env-state-v1", b"sarad-env-state-v9"))


def test_a_state_restores_into_an_env_of_its_own_id_only():
    """A parking state (a dict observation) in a highway env, or the reverse, is refused by name."""
    parking, highway = sarad.make("parking-v0").unwrapped, sarad.make("highway-v0").unwrapped
    parking.reset(seed=1)
    highway.reset(seed=1)
    with pytest.raises(ValueError, match="the state is of preset parking-v0, this env's is highway-v0"):
        highway.set_state(parking.get_state())
    with pytest.raises(ValueError, match="the state is of preset highway-v0, this env's is parking-v0"):
        parking.set_state(highway.get_state())
    highway.set_state(highway.get_state())  # its own id's state restores


def test_a_state_with_impossible_values_is_refused_with_the_vehicle_and_field():
    env = sarad.make("highway-v0").unwrapped
    env.reset(seed=5)
    state = env.get_state()
    ego_speed = struct.pack("<d", 25.0)  # the ego's first speed; its x and y differ from 25
    assert ego_speed in state
    for value, message in ((1e308, r"vehicle 0 speed 1e\+308 m/s is outside highway-env's vehicle limits \[-40, 40\]"),
                           (float("nan"), "vehicle 0 speed is not a finite number")):
        with pytest.raises(ValueError, match=message):
            env.set_state(state.replace(ego_speed, struct.pack("<d", value), 1))
    env.set_state(state)  # the state itself is fine
    env.step(1)


def test_random_configs_and_actions_never_crash_the_interpreter():
    rng = random.Random(1)
    values = [None, True, -1, 0, 1, 3, 2.5, 1e9, -1e9, float("nan"), "x", [], [1, 2], {"a": 1}, {"type": "Kinematics"}]
    keys = list(sarad.HighwayEnv.default_config()) + ["nonsense"]
    for _ in range(300):
        config = {rng.choice(keys): rng.choice(values) for _ in range(rng.randint(1, 3))}
        try:
            env = sarad.make("highway-fast-v0", config=config)
            env.reset(seed=rng.randrange(1000))
        except (ValueError, TypeError):
            continue
        for _ in range(5):
            try:
                env.step(rng.choice([0, 1, 2, 3, 4, 9, -2]))
            except ValueError:
                pass


def test_the_extension_loads_without_libtorch():
    # a fresh interpreter: other tests of this process import torch through SB3
    script = ("import sarad; print('\\n'.join(line.split()[-1] for line in open('/proc/self/maps') if '.so' in line))")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in sys.path if p)}
    libraries = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True,
                               env=env).stdout.split()
    assert any("sarad/_core" in path for path in libraries)
    assert not [path for path in libraries if "libtorch" in path or "libc10" in path]


def test_help_documents_the_public_names():
    for obj in (sarad.HighwayEnv, sarad.HighwayEnv.reset, sarad.HighwayEnv.step, sarad.make):
        assert obj.__doc__ and len(obj.__doc__.strip()) > 20

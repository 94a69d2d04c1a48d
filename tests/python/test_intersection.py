"""intersection-v0, intersection-v1, intersection-v2 and intersection-multi-agent-v0/-v1/-v2: sarad against
highway-env 1.12.1's IntersectionEnv, ContinuousIntersectionEnv (random continuous actions),
ConnectedLaneIntersectionEnv, MultiAgentIntersectionEnv (-v1 and -v2 under its MultiAgentWrapper) and
ConnectedLaneMultiAgentIntersectionEnv themselves, live, plus their API and config
(test_env.py runs Gymnasium's and SB3's env checkers on every id, test_every_id.py snapshots and make_vec).
SARAD_LIVE_SCALE multiplies the episodes per id (live.cases)."""

from __future__ import annotations

import random

import gymnasium
import numpy as np
import pytest

import sarad
from conftest import require
from live import assert_step_refused, cases, drawn_episode_alongside, episode_alongside

CASES = cases(6)
TERMS = ["collision_reward", "high_speed_reward", "arrived_reward", "on_road_reward"]
IDS = ["intersection-v0", "intersection-v2"]
MULTI_AGENT_CASES = cases(3)
MULTI_AGENT_IDS = ["intersection-multi-agent-v0", "intersection-multi-agent-v1", "intersection-multi-agent-v2"]


@pytest.fixture(autouse=True)
def idm_class_constants_restored():
    """IntersectionEnv sets DISTANCE_WANTED, COMFORT_ACC_MAX and COMFORT_ACC_MIN on highway-env's
    IDMVehicle class for the rest of the process; put them back for whatever runs next."""
    behavior = require("highway_env.vehicle.behavior")
    saved = {k: getattr(behavior.IDMVehicle, k) for k in ("DISTANCE_WANTED", "COMFORT_ACC_MAX", "COMFORT_ACC_MIN")}
    yield
    for key, value in saved.items():
        setattr(behavior.IDMVehicle, key, value)


def random_config(rng: random.Random) -> dict:
    """The default config, or one with IntersectionEnv's own keys drawn anew."""
    if rng.random() < 0.25:
        return {}
    config = {
        "destination": rng.choice(["o1", "o2", "o3", None, ""]),
        "initial_vehicle_count": rng.choice([0, 1, 5, 10, 14]),
        "spawn_probability": rng.choice([0, 0.3, 0.6, 1]),
        "collision_reward": rng.choice([-5, -1]),
        "high_speed_reward": rng.choice([1, 0.5]),
        "arrived_reward": rng.choice([1, 2]),
        "reward_speed_range": rng.choice([[7.0, 9.0], [4.0, 8.0]]),
        "normalize_reward": rng.choice([True, False]),
        "offroad_terminal": rng.choice([True, False]),
        "duration": rng.choice([13, 20]),
    }
    if rng.random() < 0.3:
        config["action"] = {"type": "DiscreteMetaAction", "longitudinal": True, "lateral": False,
                            "target_speeds": rng.choice([[0, 4.5, 9], [0, 3, 6, 9]])}
    if rng.random() < 0.2:
        config["simulation_frequency"] = rng.choice([10, 15])
    if rng.random() < 0.3:
        config["observation"] = {
            "type": "Kinematics",
            "absolute": rng.choice([True, False]),
            "vehicles_count": rng.choice([5, 15]),
            "features": ["presence", "x", "y", "vx", "vy", "cos_h", "sin_h"],
            "features_range": {"x": [-100, 100], "y": [-100, 100], "vx": [-20, 20], "vy": [-20, 20]},
            "see_behind": rng.choice([True, False]),
        }
    return config


def random_continuous_config(rng: random.Random) -> dict:
    """random_config's keys with intersection-v1's action and observation: its own (the default), or a
    ContinuousAction or DiscreteAction drawn anew (a BicycleVehicle or a kinematic ego), or another Kinematics."""
    config = {k: v for k, v in random_config(rng).items() if k not in ("action", "observation")}
    config["offroad_terminal"] = rng.random() < 0.1  # true: the ego, leaving its lane in a step or two, ends it
    if rng.random() < 0.5:
        action: dict = {"type": rng.choice(["ContinuousAction", "ContinuousAction", "DiscreteAction"]),
                        "dynamical": rng.random() < 0.7}
        if rng.random() < 0.5:
            action["longitudinal"], action["lateral"] = rng.choice([(True, False), (False, True), (True, True)])
        if rng.random() < 0.4:
            action["steering_range"] = rng.choice([[-np.pi / 3, np.pi / 3], [-0.3, 0.3], [-0.05, 0.1]])
        if rng.random() < 0.4:
            action["acceleration_range"] = rng.choice([[-3, 3], [-1, 4]])
        if action["type"] == "ContinuousAction" and rng.random() < 0.3:
            action["speed_range"] = rng.choice([[0, 9], [2, 12]])
        if action["type"] == "DiscreteAction" and rng.random() < 0.5:
            action["actions_per_axis"] = rng.choice([2, 5])
        config["action"] = action
    if rng.random() < 0.3:
        config["observation"] = {
            "type": "Kinematics",
            "absolute": rng.choice([True, False]),
            "vehicles_count": rng.choice([5, 15]),
            "features": rng.choice([["presence", "x", "y", "vx", "vy", "long_off", "lat_off", "ang_off"],
                                    ["presence", "x", "y", "heading", "cos_h", "sin_h"]]),
            "features_range": {"x": [-100, 100], "y": [-100, 100], "vx": [-20, 20], "vy": [-20, 20]},
            "see_behind": rng.choice([True, False]),
        }
    return config


def random_multi_agent_config(rng: random.Random) -> dict:
    """random_config with 1 to 4 or 6 egos, its observation and action inside MultiAgentObservation and MultiAgentAction."""
    config = random_config(rng)
    if rng.random() < 0.5:
        config["controlled_vehicles"] = rng.choice([1, 2, 3, 4, 6])  # 6: two egos share a corner
    if "observation" in config:
        config["observation"] = {"type": "MultiAgentObservation", "observation_config": config["observation"]}
    if "action" in config:
        config["action"] = {"type": "MultiAgentAction", "action_config": config["action"]}
    return config


@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize("case", range(CASES))
def test_every_step_equals_highway_env(env_id, case):
    rng = random.Random(2600 + case)
    config, seed = random_config(rng), rng.randrange(10_000)
    if not episode_alongside(env_id, config, seed, rng, 100, TERMS, compare_spaces=False):
        pytest.fail("the episode never ended")


@pytest.mark.parametrize("case", range(CASES))
def test_every_continuous_step_equals_highway_env(case):
    """intersection-v1: random float32 actions (or DiscreteAction ids) to the episode's end; the ego
    mostly leaves its lane, meets the regulation's predictions and arrives off its lane."""
    rng = random.Random(2800 + case)
    config, seed = random_continuous_config(rng), rng.randrange(10_000)
    if not drawn_episode_alongside("intersection-v1", config, seed, rng.randrange(10_000), 100, TERMS,
                                   compare_spaces=False):
        pytest.fail("the episode never ended")


@pytest.mark.parametrize("env_id", MULTI_AGENT_IDS)
@pytest.mark.parametrize("case", range(MULTI_AGENT_CASES))
def test_every_multi_agent_step_equals_highway_env(env_id, case):
    """Tuples of observations and actions (random per agent), the wrapper's tuple rewards and terminated."""
    rng = random.Random(2700 + 100 * MULTI_AGENT_IDS.index(env_id) + case)
    config, seed = random_multi_agent_config(rng), rng.randrange(10_000)
    if not episode_alongside(env_id, config, seed, rng, 100, TERMS, compare_spaces=False):
        pytest.fail("the episode never ended")


def test_multi_agent_spaces_steps_and_bad_tuples():
    highway_env = require("highway_env")
    theirs = highway_env.envs.MultiAgentIntersectionEnv.default_config()
    for env_id in MULTI_AGENT_IDS:
        env = sarad.make(env_id)
        assert env.action_space == gymnasium.spaces.Tuple([gymnasium.spaces.Discrete(3)] * 2)
        assert isinstance(env.observation_space, gymnasium.spaces.Tuple) and len(env.observation_space) == 2
        assert all(space.shape == (15, 7) and space.dtype == np.float32 for space in env.observation_space)
        config = env.unwrapped.config
        assert config["controlled_vehicles"] == 2
        assert config["observation"]["type"] == "MultiAgentObservation"
        assert config["action"] == {"type": "MultiAgentAction", "action_config": {
            "type": "DiscreteMetaAction", "target_speeds": [0, 4.5, 9], "lateral": False}}
        skip = ("observation", "action", "neighbour_vehicles_connected_lanes")
        assert {k: v for k, v in theirs.items() if k in config and k not in skip} == {
            k: v for k, v in config.items() if k not in skip}
        assert config["neighbour_vehicles_connected_lanes"] == (env_id == "intersection-multi-agent-v2")
        obs, info = env.reset(seed=0)
        assert isinstance(obs, tuple) and len(obs) == 2 and env.observation_space.contains(obs)
        assert obs[0][0, 1:3].tolist() != obs[1][0, 1:3].tolist(), "each agent's own row first"
        assert isinstance(info["action"], tuple) and len(info["agents_rewards"]) == 2
        state = env.unwrapped.get_state()
        for bad, message in [(1, "a tuple of 2 actions"), ((1,), "a tuple of 2 actions"), ((1, 1, 1), "a tuple of 2"),
                             ((1, 3), "action of agent 1: 3 is not one of 0..2"), ((1, "x"), "action of agent 1")]:
            with pytest.raises(ValueError, match=message):
                env.step(bad)
            assert env.unwrapped.get_state() == state, f"{bad!r} stepped"
        obs, reward, terminated, truncated, info = env.step((2, 0))
        wrapped = env_id != "intersection-multi-agent-v0"
        assert reward == (info["agents_rewards"] if wrapped else pytest.approx(sum(info["agents_rewards"]) / 2))
        assert terminated == info["agents_terminated"] if wrapped else isinstance(terminated, bool)
        assert info["action"] == (2, 0) and isinstance(truncated, bool)
        # highway-env's: an itertools.product of the agents' lists (here a list of its tuples); agent 0 at the top
        # speed (FASTER unavailable), agent 1 braking from the middle one
        assert env.unwrapped.get_available_actions() == [(1, 1), (1, 2), (1, 0), (0, 1), (0, 2), (0, 0)]
    with pytest.raises(ValueError, match="controlled_vehicles: must be in \\[1, 16\\], got 17"):
        sarad.make("intersection-multi-agent-v0", config={"controlled_vehicles": 17})
    with pytest.raises(ValueError, match="observation.observation_config: required"):
        sarad.make("intersection-multi-agent-v0", config={"observation": {"type": "MultiAgentObservation"}})
    with pytest.raises(ValueError, match="action.features: not read by MultiAgentAction"):
        sarad.make("intersection-multi-agent-v0", config={"action": {"type": "MultiAgentAction", "features": [],
                                                                      "action_config": {"type": "DiscreteMetaAction"}}})
    with pytest.raises(ValueError, match="observation.observation_config.vehicle_count: unknown key"):
        sarad.make("intersection-multi-agent-v0", config={"observation": {
            "type": "MultiAgentObservation", "observation_config": {"type": "Kinematics", "vehicle_count": 3}}})
    with pytest.raises(ValueError, match="takes a tuple of 2 actions"):
        env.unwrapped._core.step(1)  # the core refuses a single id too


def test_reset_info_has_the_agent_keys():
    env = sarad.make("intersection-v0")
    _, info = env.reset(seed=0)
    assert list(info) == ["speed", "crashed", "action", "rewards", "agents_rewards", "agents_terminated"]
    assert list(info["rewards"]) == TERMS
    assert info["speed"] == 10.0 and info["agents_rewards"] == (1.0,) and info["agents_terminated"] == (False,)
    assert env.action_space == gymnasium.spaces.Discrete(3)


def test_intersection_v1_is_continuous_intersection_env():
    """The spaces, default config and reset info of highway-env's ContinuousIntersectionEnv."""
    env = sarad.make("intersection-v1")
    _, info = env.reset(seed=0)
    assert env.action_space == gymnasium.spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
    assert env.observation_space.shape == (5, 8)
    assert list(info) == ["speed", "crashed", "action", "rewards", "agents_rewards", "agents_terminated"]
    with pytest.raises(NotImplementedError):
        env.unwrapped.get_available_actions()
    config = sarad.IntersectionV1Env.default_config()
    assert config["action"] == {"type": "ContinuousAction", "acceleration_range": [-5.0, 5.0],
                                "steering_range": [-np.pi / 3, np.pi / 3], "longitudinal": True, "lateral": True,
                                "dynamical": True, "clip": True, "speed_range": None, "target_speeds": [0, 4.5, 9]}
    v0 = sarad.IntersectionEnv.default_config()
    assert {k: v for k, v in config.items() if k not in ("action", "observation")} == {
        k: v for k, v in v0.items() if k not in ("action", "observation")}
    highway_env = require("highway_env")
    theirs = highway_env.envs.ContinuousIntersectionEnv.default_config()
    assert {k: theirs["observation"][k] for k in ("vehicles_count", "features", "features_range", "absolute")} == {
        k: config["observation"][k] for k in ("vehicles_count", "features", "features_range", "absolute")}
    assert {k: v for k, v in theirs["action"].items()} == {k: config["action"][k] for k in theirs["action"]}


@pytest.mark.parametrize("action, message", [
    (np.array([np.nan, 0.0], dtype=np.float32), "action[0] is NaN"),
    ([0.5, 1.5], "action[1] 1.5 is outside [-1, 1]"),
    ([-1.0000001, 0.0], "action[0] -1.0000001 is outside [-1, 1]"),
    ([0.5], "must have shape (2,)"),
    (1, "must have shape (2,)"),
])
def test_a_bad_continuous_action_is_refused_and_nothing_steps(action, message):
    env = sarad.make("intersection-v1")
    env.reset(seed=0)
    env.step([0.2, -0.1])
    assert_step_refused(env, action, message)


@pytest.mark.parametrize("config, message", [
    ({"controlled_vehicles": 2}, "sarad runs one continuous ego on the intersection, got controlled_vehicles 2"),
    ({"action": {"type": "MultiAgentAction", "action_config": {"type": "ContinuousAction"}}},
     "MultiAgentAction's agents act by DiscreteMetaAction here"),
    ({"action": {"type": "ContinuousAction", "dynamical": True}, "observation": {"type": "TimeToCollision"}},
     "TimeToCollision"),
])
def test_what_intersection_v1_does_not_run_is_refused(config, message):
    with pytest.raises(ValueError) as error:
        sarad.make("intersection-v1", config=config)
    assert message in str(error.value) and "\n" not in str(error.value)


def test_default_config_holds_the_keys_intersection_env_reads():
    config = sarad.IntersectionEnv.default_config()
    for key, value in {"destination": "o1", "controlled_vehicles": 1, "initial_vehicle_count": 10,
                       "spawn_probability": 0.6, "duration": 13, "collision_reward": -5, "high_speed_reward": 1,
                       "arrived_reward": 1, "reward_speed_range": [7.0, 9.0], "normalize_reward": False,
                       "offroad_terminal": False, "screen_width": 600, "screen_height": 600,
                       "centering_position": [0.5, 0.6]}.items():
        assert config[key] == value, key
    assert config["action"] == {"type": "DiscreteMetaAction", "target_speeds": [0, 4.5, 9], "lateral": False}
    assert config["observation"]["absolute"] is True
    assert "vehicles_count" not in config and "lanes_count" not in config
    highway_env = require("highway_env")
    theirs = highway_env.envs.IntersectionEnv.default_config()
    assert set(config) <= set(theirs)
    assert {k: v for k, v in theirs.items() if k in config and k not in ("observation", "action")} == {
        k: v for k, v in config.items() if k not in ("observation", "action")}
    assert sarad.IntersectionV2Env.default_config() == {**config, "neighbour_vehicles_connected_lanes": True}


@pytest.mark.parametrize("key, value, message", [
    ("destination", "o7", "destination: must be one of"),
    ("initial_vehicle_count", -1, "initial_vehicle_count: must be in \\[0, 10000\\], got -1"),
    ("spawn_probability", "often", "spawn_probability: expected a number"),
    ("controlled_vehicles", 17, "controlled_vehicles: must be in \\[1, 16\\], got 17"),
    ("vehicles_count", 3, "vehicles_count: not read by intersection-v0"),
    ("lane_change_reward", 0, "lane_change_reward: not read by intersection-v0"),
    ("simulation_frequency", 1, "simulation_frequency 1: intersection's regulation"),
])
def test_bad_values_are_one_line_errors_naming_the_key(key, value, message):
    with pytest.raises(ValueError, match=message) as error:
        sarad.make("intersection-v0", config={key: value})
    assert "\n" not in str(error.value)


def test_intersection_keys_are_not_read_elsewhere_and_bad_actions_fail():
    with pytest.raises(ValueError, match="arrived_reward: not read by highway-v0"):
        sarad.make("highway-v0", config={"arrived_reward": 1})
    env = sarad.make("intersection-v0")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action 3 is not one of 0..2 \\(SLOWER, IDLE, FASTER\\)"):
        env.step(3)
    with pytest.raises(gymnasium.error.NameNotFound, match="did you mean 'sarad/intersection-v0'"):
        sarad.make("intersecton-v0")


def test_renders_the_crossing():
    env = sarad.make("intersection-v0", render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (600, 600, 3) and frame.dtype == np.uint8
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 3  # road, lane marks and vehicles, not a blank

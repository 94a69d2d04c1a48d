"""The Gymnasium env: highway-env's HighwayEnv over sarad's C++ simulator."""

from __future__ import annotations

import copy
import itertools
import json
from collections import OrderedDict
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from sarad import _core

#: Action ids of highway-env's DiscreteMetaAction.
ACTIONS_ALL = {0: "LANE_LEFT", 1: "IDLE", 2: "LANE_RIGHT", 3: "FASTER", 4: "SLOWER"}


class HighwayEnv(gymnasium.Env):
    """highway-env's ``highway-v0``, step for step, on sarad's C++ simulator.

    The same scenes, dynamics, observations (Kinematics) and rewards as highway-env 1.12.1 for
    the same seed and actions, within 1e-6. The config uses highway-env's key names and
    semantics: ``HighwayEnv(config={...})``, ``env.unwrapped.configure({...})`` followed by
    ``reset()``, or ``reset(options={"config": {...}})``; editing ``env.unwrapped.config`` and
    calling ``reset()`` works too. A sub-config (``"observation"``, ``"action"``) replaces the
    whole sub-config, as in highway-env.

    Supported: the Kinematics observation (``vehicles_count``, ``features``, ``absolute``,
    ``normalize``, ``clip``, ``see_behind``, ``order="sorted"``), the TimeToCollision
    observation (``horizon``), the OccupancyGrid observation (``features`` with ``on_road``,
    ``features_range``, ``grid_size``, ``grid_step``, ``align_to_vehicle_axes``, ``clip``,
    ``as_image``; ``absolute`` only False), the LidarObservation (``cells``, ``maximum_range``,
    ``normalize``), the GrayscaleObservation (``observation_shape``, ``stack_size``, ``weights``,
    ``scaling``, ``centering_position``: a ``Box(0, 255, (stack_size, W, H), uint8)`` of frames drawn
    by sarad's renderer in highway-env's look, not pixel-exact; the stack rides in ``get_state()``),
    and the actions DiscreteMetaAction (``target_speeds``),
    ContinuousAction (a ``Box(-1, 1, (2,) or (1,), float32)``: ``acceleration_range``,
    ``steering_range``, ``speed_range``, ``longitudinal``, ``lateral``, ``clip``) and DiscreteAction
    (its quantised form, ``actions_per_axis``), on every road where highway-env runs them
    (docs/spec/continuous-actions.md); other types raise ``ValueError`` naming what is supported,
    and so does an action outside the action space (a NaN, a value outside [-1, 1], another shape),
    with nothing stepped.

    ``info`` carries highway-env's keys: ``speed``, ``crashed``, ``action`` and ``rewards``
    (a dict of the reward terms). ``render()`` with ``render_mode="rgb_array"`` returns an
    (H, W, 3) uint8 frame of ``screen_height`` x ``screen_width`` pixels.

    Beyond highway-env: ``get_available_actions()``, ``scene_text()`` (what sarad's LLM expert
    is shown), ``get_state()`` / ``set_state(bytes)`` (the complete state; pickle and
    ``copy.deepcopy`` go through them).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 15}
    #: The simulator preset this class starts from.
    PRESET = "highway-v0"
    #: Whether sarad's threaded vector env (sarad.vector.HighwayVectorEnv: one array of the envs'
    #: observations, which ``_observation`` turns into the class's type, and AbstractEnv's info) steps
    #: this id; else its make_vec is Gymnasium's SyncVectorEnv of single envs.
    THREADED_VECTOR_ENV = True

    def __init__(self, config: dict | None = None, render_mode: str | None = None) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode {render_mode!r} is not supported; render modes: "
                f"{self.metadata['render_modes']} or None"
            )
        self.render_mode = render_mode
        self.config = self.default_config()
        self.configure(config)
        self._build()
        self._needs_reset = True

    @classmethod
    def default_config(cls) -> dict:
        """The preset's full config, with highway-env's key names."""
        return json.loads(_core.preset_config_json(cls.PRESET))

    def configure(self, config: dict | None) -> None:
        """Updates the config (top-level keys replace); takes effect at the next ``reset()``."""
        if config:
            if not isinstance(config, dict):
                raise TypeError(f"config must be a dict, got {type(config).__name__}")
            self.config.update(copy.deepcopy(config))

    def _build(self) -> None:
        try:
            text = json.dumps(self.config)
        except (TypeError, ValueError) as e:
            raise ValueError(f"config: not expressible as JSON ({e})") from None
        self._core = _core.Env(self.PRESET, text)
        self._adopt_core_config()

    def _adopt_core_config(self) -> None:
        """The config, spaces and metadata of the simulator just built or restored."""
        self.config = json.loads(self._core.config_json())
        self._built_config = copy.deepcopy(self.config)
        low, high = self._core.observation_bounds()
        # MultiAgentObservation, MultiAgentAction: highway-env's Tuple of every agent's space
        self._observation_agents = self._core.observation_agents() if self._multi_agent("observation") else 0
        self._action_agents = self._core.action_agents() if self._multi_agent("action") else 0
        agent_observation = spaces.Box(low=low, high=high, dtype=low.dtype)
        self.observation_space = (spaces.Tuple([agent_observation] * self._observation_agents)
                                  if self._observation_agents else agent_observation)
        # DiscreteMetaAction's ids (ACTIONS_ALL, or 3 of them without longitudinal or lateral actions),
        # DiscreteAction's, or ContinuousAction.space()
        discrete = self._core.discrete_actions()
        if discrete:
            agent_action = spaces.Discrete(discrete)
        else:
            agent_action = spaces.Box(-1.0, 1.0, shape=(self._core.continuous_size(),), dtype=np.float32)
        self.action_space = spaces.Tuple([agent_action] * self._action_agents) if self._action_agents else agent_action
        # highway-env's update_metadata: two frames a policy step
        self.metadata = {**type(self).metadata, "render_fps": 2 * self.config["policy_frequency"]}

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[np.ndarray, dict]:
        """A new episode: the scene highway-env draws for ``reset(seed=seed)``.

        Without a seed the env's own generator continues. ``options={"config": {...}}``
        configures first.
        """
        super().reset(seed=seed)
        if options and "config" in options:
            self.configure(options["config"])
        if self.config != self._built_config:
            self._build()
        obs = self._observation(self._core.reset(seed))
        self._needs_reset = False
        # highway-env reports a sampled action (and its reward terms) at reset
        sample = self.action_space.sample()
        if self._action_agents:  # the first agent's action is the one the terms read (none does on intersection)
            info = self._core.reset_info(int(sample[0]))
            info["action"] = sample
        elif isinstance(self.action_space, spaces.Box):
            info = self._core.reset_info_continuous(sample.astype(np.float64).tolist(), sample)
        else:
            info = self._core.reset_info(int(sample))
        return obs, info

    def _observation(self, obs: np.ndarray) -> Any:
        """The observation as highway-env's type has it, from the simulator's array (one env's, or
        a vector env's batch of them)."""
        return obs

    def step(self, action: int) -> tuple[np.ndarray, float, bool, bool, dict]:
        """Runs one policy step (``policy_frequency``) of highway-env's dynamics."""
        if self._needs_reset:
            raise gymnasium.error.ResetNeeded("Cannot call env.step() before calling env.reset()")
        if self._action_agents:
            return self._step_agents(action)
        if isinstance(self.action_space, spaces.Box):
            size = self.action_space.shape[0]
            try:
                values = np.asarray(action, dtype=np.float64)
            except (TypeError, ValueError):
                raise ValueError(f"action must be {size} numbers in [-1, 1], got {action!r}") from None
            if values.shape != (size,):
                raise ValueError(f"action must have shape ({size},), got {values.shape}: {action!r}")
            obs, reward, terminated, truncated, info = self._core.step_continuous(values.tolist())
            if info:  # highway-env's info holds the action as given (lane-keeping's step builds an empty one)
                info["action"] = action
            return self._observation(obs), reward, terminated, truncated, info
        try:
            index = int(action)
        except (TypeError, ValueError):
            raise ValueError(f"action must be an integer 0..{self.action_space.n - 1}, got {action!r}") from None
        obs, reward, terminated, truncated, info = self._core.step(index)
        return self._observation(obs), reward, terminated, truncated, info

    def _step_agents(self, action: Any) -> tuple:
        """MultiAgentAction: a tuple (or list) of one action per agent, each in its agent's space."""
        n = self._action_agents
        agent_space = self.action_space.spaces[0]
        if not isinstance(action, (tuple, list, np.ndarray)) or len(action) != n:
            raise ValueError(f"action must be a tuple of {n} actions, one per agent, got {action!r}")
        ids = []  # the agents' action_config is DiscreteMetaAction (the only one intersection takes)
        for k, a in enumerate(action):
            try:
                if isinstance(a, (bool, np.bool_)) or int(a) != a:
                    raise TypeError
                ids.append(int(a))
            except (TypeError, ValueError):
                raise ValueError(f"action of agent {k} must be an integer 0..{agent_space.n - 1}, got {a!r}") from None
        result = self._core.step_agents(ids)
        result[4]["action"] = action  # highway-env's info holds the action as given
        return result

    def render(self) -> np.ndarray | None:
        """An (H, W, 3) uint8 frame in highway-env's look (``render_mode="rgb_array"``)."""
        if self.render_mode is None:
            gymnasium.logger.warn("render() called without a render_mode; make the env with render_mode='rgb_array'")
            return None
        return self._core.render()

    def get_available_actions(self) -> list[int]:
        """The actions highway-env reports as available, in its order (DiscreteMetaAction only: the other
        action types raise NotImplementedError, as highway-env's do)."""
        action = self.config["action"]
        if self._action_agents:  # MultiAgentAction's: the product of every agent's, as tuples
            if action["action_config"]["type"] != "DiscreteMetaAction":
                raise NotImplementedError(f"{action['action_config']['type']} has no available actions")
            return list(itertools.product(*(self._core.agent_available_actions(k) for k in range(self._action_agents))))
        if action["type"] != "DiscreteMetaAction":
            raise NotImplementedError(f"{action['type']} has no available actions")
        return self._core.available_actions()

    def _multi_agent(self, kind: str) -> bool:
        """Whether the config's observation (or action) is highway-env's MultiAgentObservation (MultiAgentAction)."""
        return self.config[kind]["type"] == ("MultiAgentObservation" if kind == "observation" else "MultiAgentAction")

    def scene_text(self) -> str:
        """The versioned scene text sarad's LLM expert sees (for prompting your own LLM)."""
        return self._core.scene_text()

    def get_state(self) -> bytes:
        """The complete state (config, vehicles, generator): ``set_state`` continues exactly."""
        return self._core.get_state()

    def set_state(self, state: bytes) -> None:
        """Restores a ``get_state()``; raises ``ValueError`` on bytes that are not one."""
        if not isinstance(state, (bytes, bytearray)):
            raise TypeError(f"state must be bytes, got {type(state).__name__}")
        self._core.set_state(bytes(state))
        self._adopt_core_config()
        self._needs_reset = False

    def __getstate__(self) -> dict:
        return {"render_mode": self.render_mode, "needs_reset": self._needs_reset, "state": self.get_state()}

    def __setstate__(self, saved: dict) -> None:
        self.__init__(render_mode=saved["render_mode"])
        self.set_state(saved["state"])
        self._needs_reset = saved["needs_reset"]


class HighwayFastEnv(HighwayEnv):
    """highway-env's ``highway-fast-v0``: 5 Hz simulation, 3 lanes, 20 vehicles, 30 s, no NPC collisions."""

    PRESET = "highway-fast-v0"


class SaradEnv(HighwayEnv):
    """The SARAD paper's env: highway-v0 with 4 lanes, 10 cars, a 10 x [x, y, vx, vy] observation."""

    PRESET = "sarad"


class MergeEnv(HighwayEnv):
    """highway-env's ``merge-v0``: a two-lane highway joined by an access ramp, on the same engine.

    The config keys are MergeEnv's (``collision_reward``, ``right_lane_reward``,
    ``high_speed_reward``, ``reward_speed_range``, ``merging_speed_reward``,
    ``lane_change_reward`` and AbstractEnv's); a highway key such as ``lanes_count`` raises
    ``ValueError``. An episode ends only by termination (a crash, or the ego past x = 370 m).
    ``info["rewards"]`` holds MergeEnv's five terms. Not yet: ``scene_text()``.
    """

    PRESET = "merge-v0"


class TwoWayEnv(HighwayEnv):
    """highway-env's ``two-way-v0``: overtaking on a two-way road against oncoming traffic.

    The observation is highway-env's TimeToCollision grid, float32 (3, 3, horizon x
    policy_frequency) in [0, 1] (``{"type": "TimeToCollision", "horizon": 5}``; a Kinematics
    observation can be configured instead). The config keys are TwoWayEnv's
    (``high_speed_reward``, ``left_lane_reward``, ``collision_reward`` and
    ``left_lane_constraint``, which TwoWayEnv never reads, and AbstractEnv's); a highway key
    such as ``lanes_count`` raises ``ValueError``. An episode ends when the ego crashes and is
    truncated after 15 steps (the TimeLimit highway-env registers two-way-v0 with, built in).
    ``info["rewards"]`` holds TwoWayEnv's two terms. Not yet: ``scene_text()``.
    """

    PRESET = "two-way-v0"


class UTurnEnv(HighwayEnv):
    """highway-env's ``u-turn-v0``: a two-lane U-turn with slow vehicles blocking the turn.

    The observation is highway-env's TimeToCollision grid, float32 (3, 3, 16) in [0, 1]; the
    actions' target speeds are [8, 16, 24]. Every vehicle follows its route to node d. The
    config keys are UTurnEnv's (``collision_reward``, ``left_lane_reward``,
    ``high_speed_reward``, ``reward_speed_range``, ``normalize_reward``, ``duration``,
    ``offroad_terminal``, which UTurnEnv never reads, and AbstractEnv's). An episode ends when
    the ego crashes and is truncated at ``duration`` (10 s). ``info["rewards"]`` holds
    UTurnEnv's four terms. Not yet: ``scene_text()``.
    """

    PRESET = "u-turn-v0"


class RoundaboutEnv(HighwayEnv):
    """highway-env's ``roundabout-v0``: a two-lane roundabout with four entries, on the same engine.

    The config keys are RoundaboutEnv's (``incoming_vehicle_destination``, ``collision_reward``,
    ``high_speed_reward``, ``right_lane_reward``, ``lane_change_reward``, ``duration``,
    ``normalize_reward`` and AbstractEnv's); a highway key such as ``vehicles_count`` raises
    ``ValueError``. The observation is absolute Kinematics with ``features_range``; the actions
    target 0, 8 and 16 m/s. An episode ends by a crash or after ``duration`` seconds.
    ``info["rewards"]`` holds RoundaboutEnv's four terms. Not yet: ``scene_text()``.
    """

    PRESET = "roundabout-v0"


class MergeGenericEnv(MergeEnv):
    """highway-env's ``merge-generic-v0``: merge-v0's reward and end on a road of configurable size.

    Beyond MergeEnv's keys it reads ``lanes_count`` (2), ``vehicles_count`` (3, placed at random
    along the highway at least 15 m apart on a lane) and the sections' lengths
    ``before_merge_length`` (150), ``converge_merge_length`` (80), ``parallel_merge_length`` (80),
    each > 0, and ``after_merge_length`` (150, at least 90); a bad value raises ``ValueError``
    naming the key. An episode ends by a crash or once the ego is 90 m short of the road's end.
    """

    PRESET = "merge-generic-v0"


class RoundaboutGenericEnv(RoundaboutEnv):
    """highway-env's ``roundabout-generic-v0``: roundabout-v0's reward and end on a configurable ring.

    Beyond RoundaboutEnv's keys it reads ``roundabout_radius`` (20 m, > 0), ``roundabout_lanes``
    (2, at least 1) and ``vehicles_count`` (5, placed at random on seven spawn roads, routed to
    one of four exits, ``incoming_vehicle_destination`` if set); ``duration`` is 17 s.
    """

    PRESET = "roundabout-generic-v0"


class MergeV1Env(MergeEnv):
    """highway-env's ``merge-v1`` (ConnectedLaneMergeEnv): merge-v0 whose vehicles also find their
    front and rear vehicles on the next and previous roads (``neighbour_vehicles_connected_lanes``)."""

    PRESET = "merge-v1"


class UTurnV1Env(UTurnEnv):
    """highway-env's ``u-turn-v1`` (ConnectedLaneUTurnEnv): u-turn-v0 with the connected-lane
    neighbour search (``neighbour_vehicles_connected_lanes``)."""

    PRESET = "u-turn-v1"


class RoundaboutV1Env(RoundaboutEnv):
    """highway-env's ``roundabout-v1`` (ConnectedLaneRoundaboutEnv): roundabout-v0 with the
    connected-lane neighbour search (``neighbour_vehicles_connected_lanes``)."""

    PRESET = "roundabout-v1"


class ExitEnv(HighwayEnv):
    """highway-env's ``exit-v0``: a six-lane highway whose middle segment gains a seventh lane with an
    exit ramp, on the same engine.

    The observation is highway-env's ExitObservation: Kinematics of 15 vehicles x [presence, x, y,
    vx, vy, cos_h, sin_h], unclipped, the ego's x its position along the exit lane. The actions
    target 18, 24 and 30 m/s. The config keys are ExitEnv's (``lanes_count``, ``vehicles_count``,
    ``vehicles_density``, ``ego_spacing``, ``duration``, ``collision_reward``,
    ``high_speed_reward``, ``right_lane_reward``, ``goal_reward``, ``reward_speed_range``,
    ``normalize_reward``; ``initial_lane_id``, ``lane_change_reward`` and ``offroad_terminal``,
    which ExitEnv never reads, and AbstractEnv's). ``info`` adds ``is_success`` after a step
    (the ego targets the exit lane or the ramp). An episode ends by a crash or after
    ``duration`` seconds. Not yet: ``scene_text()``.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 5}
    PRESET = "exit-v0"


class ExitV1Env(ExitEnv):
    """highway-env's ``exit-v1`` (ConnectedLaneExitEnv): exit-v0 with the connected-lane neighbour
    search (``neighbour_vehicles_connected_lanes``)."""

    PRESET = "exit-v1"


class MergeGenericV1Env(MergeGenericEnv):
    """highway-env's ``merge-generic-v1`` (ConnectedLaneMergeGenericEnv): merge-generic-v0 with the
    connected-lane neighbour search (``neighbour_vehicles_connected_lanes``)."""

    PRESET = "merge-generic-v1"


class RoundaboutGenericV1Env(RoundaboutGenericEnv):
    """highway-env's ``roundabout-generic-v1`` (ConnectedLaneRoundaboutGenericEnv):
    roundabout-generic-v0 with the connected-lane neighbour search (``neighbour_vehicles_connected_lanes``)."""

    PRESET = "roundabout-generic-v1"


class IntersectionEnv(HighwayEnv):
    """highway-env's ``intersection-v0``: a four-way crossing of one-lane roads with right of way
    (RegulatedRoad), traffic spawned during the episode and cleared as it leaves, on the same engine.

    The observation is Kinematics of 15 vehicles x [presence, x, y, vx, vy, cos_h, sin_h], absolute.
    Three actions (DiscreteMetaAction without lateral actions): 0 SLOWER, 1 IDLE, 2 FASTER, towards
    0, 4.5 and 9 m/s. The config keys are IntersectionEnv's (``destination``, ``controlled_vehicles``
    (1), ``initial_vehicle_count``, ``spawn_probability``, ``duration``, ``collision_reward``,
    ``high_speed_reward``, ``arrived_reward``, ``reward_speed_range``, ``normalize_reward``,
    ``offroad_terminal``) and AbstractEnv's. ``info`` adds ``agents_rewards`` and
    ``agents_terminated`` (tuples, one entry per ego). An episode ends by a crash, by the ego's arrival
    25 m into an exit, or after ``duration`` seconds. Not yet: ``scene_text()``.
    """

    PRESET = "intersection-v0"


class IntersectionV2Env(IntersectionEnv):
    """highway-env's ``intersection-v2`` (ConnectedLaneIntersectionEnv): intersection-v0 with the
    connected-lane neighbour search (``neighbour_vehicles_connected_lanes``)."""

    PRESET = "intersection-v2"


class IntersectionV1Env(IntersectionEnv):
    """highway-env's ``intersection-v1`` (ContinuousIntersectionEnv): intersection-v0 driven by continuous
    control, on the same engine. The ego is a BicycleVehicle (a dynamical bicycle model: lateral slip and
    yaw rate) without a route, under a ContinuousAction of [acceleration, steering] (``Box(-1, 1, (2,))``
    onto [-5, 5] m/s^2 and [-pi/3, pi/3] rad, ``dynamical: true``); it arrives wherever it ends up 25 m into
    an exit. The observation is Kinematics of 5 vehicles x [presence, x, y, vx, vy, long_off, lat_off,
    ang_off], absolute. Reward, ends and ``info`` as intersection-v0 (the reward reads no action term). A
    kinematic ego (``dynamical: false``) and DiscreteAction can be configured; with one ego only."""

    PRESET = "intersection-v1"


class MultiAgentIntersectionEnv(IntersectionEnv):
    """highway-env's ``intersection-multi-agent-v0`` (MultiAgentIntersectionEnv): intersection-v0 with
    ``controlled_vehicles`` egos (2), ego k entering from corner k mod 4, each observing (a
    ``MultiAgentObservation``: a tuple of one Kinematics array per agent, its own row first) and acting
    (a ``MultiAgentAction``: a tuple of one action per agent, a ``Tuple`` of ``Discrete(3)``; a tuple of
    another length raises ``ValueError``, nothing stepped). Reward: the mean of the agents' rewards;
    terminated: any ego crashed or all arrived; ``info`` adds ``agents_rewards`` and ``agents_terminated``.
    ``get_available_actions()`` is the product of every agent's, as tuples. ``gymnasium.make_vec`` gives
    Gymnasium's ``SyncVectorEnv`` of these envs (sarad's threaded vector env steps one action per env).
    ``sarad/intersection-multi-agent-v1`` is this env under :class:`MultiAgentWrapper`, as highway-env
    registers it.
    """

    PRESET = "intersection-multi-agent-v0"
    THREADED_VECTOR_ENV = False


class ConnectedLaneMultiAgentIntersectionEnv(MultiAgentIntersectionEnv):
    """highway-env's ConnectedLaneMultiAgentIntersectionEnv: intersection-multi-agent-v0 with the
    connected-lane neighbour search; ``sarad/intersection-multi-agent-v2`` is it under
    :class:`MultiAgentWrapper`."""

    PRESET = "intersection-multi-agent-v2"


class MultiAgentWrapper(gymnasium.Wrapper, gymnasium.utils.RecordConstructorArgs):
    """highway-env's MultiAgentWrapper (envs/common/abstract.py), which gymnasium.make adds to
    ``intersection-multi-agent-v1`` and ``-v2``: ``step`` returns ``info["agents_rewards"]`` as the reward
    and ``info["agents_terminated"]`` as terminated (tuples, one entry per agent); truncated stays a bool.
    Like every registered wrapper it rules out ``make_vec(..., vectorization_mode="vector_entry_point")``."""

    def __init__(self, env: gymnasium.Env) -> None:
        gymnasium.Wrapper.__init__(self, env)
        gymnasium.utils.RecordConstructorArgs.__init__(self)

    def step(self, action: Any) -> tuple:
        obs, _, _, truncated, info = super().step(action)
        return obs, info["agents_rewards"], info["agents_terminated"], truncated, info


class GoalEnv(gymnasium.Env):
    """highway-env's GoalEnv interface (what SB3's HER needs): a dict observation of
    ``observation``, ``achieved_goal`` and ``desired_goal``, and ``compute_reward``."""

    def compute_reward(self, achieved_goal: np.ndarray, desired_goal: np.ndarray, info: Any) -> Any:
        """The reward of reaching ``achieved_goal`` when ``desired_goal`` was asked for."""
        raise NotImplementedError


class ParkingEnv(HighwayEnv, GoalEnv):
    """highway-env's ``parking-v0``: park in a goal spot of a walled lot, by continuous control.

    The action is ContinuousAction's [acceleration, steering] in [-1, 1] (highway-env's default;
    DiscreteAction too). The observation is highway-env's KinematicsGoal, a dict of three float64
    arrays of the features [x, y, vx, vy, cos_h, sin_h] over their ``scales`` [100, 100, 5, 5, 1, 1]:
    ``observation`` and ``achieved_goal`` (the ego's), ``desired_goal`` (the goal's, at rest).
    ``compute_reward(achieved_goal, desired_goal, info)`` is highway-env's,
    ``-(|achieved - desired| . reward_weights) ** 0.5``, on one goal or on batches (rows), so
    SB3's ``HerReplayBuffer`` works. The step's reward adds ``collision_reward`` (-5) on a
    crash (walls and parked vehicles are solid, the goal is not); ``info`` has ``speed``,
    ``crashed``, ``action`` and ``is_success`` (compute_reward above ``-success_goal_reward``), no
    ``rewards``. An episode ends by a crash or success and is truncated after ``duration``
    (100 s). The config keys are ParkingEnv's (``reward_weights``, ``success_goal_reward``,
    ``collision_reward``, ``steering_range``, which ParkingEnv never reads, ``duration``,
    ``controlled_vehicles`` (1 only), ``vehicles_count``, ``add_walls`` and AbstractEnv's).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}
    PRESET = "parking-v0"

    #: The rows of the simulator's observation, in order.
    GOAL_KEYS = ("observation", "achieved_goal", "desired_goal")

    def _adopt_core_config(self) -> None:
        super()._adopt_core_config()
        # a row of the simulator's bounds each, highway-env's Box(-inf, inf, (features,), float64)
        # (gymnasium's Dict sorts the keys)
        low, high = self._core.observation_bounds()
        self.observation_space = spaces.Dict({
            key: spaces.Box(low[row], high[row], dtype=low.dtype) for row, key in enumerate(self.GOAL_KEYS)
        })

    def _observation(self, obs: np.ndarray) -> dict[str, np.ndarray]:
        """The dict of the simulator's rows (..., 3, features): one env's, or a vector env's batch."""
        return {key: obs[..., row, :].copy() for row, key in enumerate(self.GOAL_KEYS)}

    def compute_reward(self, achieved_goal: np.ndarray, desired_goal: np.ndarray, info: Any, p: float = 0.5) -> Any:
        """-(sum_i w_i |achieved_i - desired_i|) ** p over the last axis (w: ``reward_weights``):
        a float for one goal, an array for a batch of rows; ``info`` is not read.

        The sum runs over i in order, as the simulator's step reward and highway-env's np.dot on one
        goal do, so a batch row's reward is bit for bit its goal's alone (SB3's env checker asks
        that; highway-env's np.dot on a batch may sum in another order, within 1e-15)."""
        terms = np.abs(np.asarray(achieved_goal) - np.asarray(desired_goal)) * np.asarray(
            self.config["reward_weights"], dtype=np.float64)
        total = terms[..., 0]
        for i in range(1, terms.shape[-1]):
            total = total + terms[..., i]
        return -np.power(total, p)


class ParkingActionRepeatEnv(ParkingEnv):
    """highway-env's ``parking-ActionRepeat-v0`` (ParkingEnvActionRepeat): parking-v0 with one
    action a second (``policy_frequency`` 1) for 20 s."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 2}
    PRESET = "parking-ActionRepeat-v0"


class ParkingParkedEnv(ParkingEnv):
    """highway-env's ``parking-parked-v0``: parking-v0 with 10 parked vehicles in drawn free spots
    (``vehicles_count``)."""

    PRESET = "parking-parked-v0"


class RacetrackEnv(HighwayEnv):
    """highway-env's ``racetrack-v0``: a two-lane closed track of straights and arcs (10 m/s), on the
    same engine; continuous steering, the speed held.

    The observation is an OccupancyGrid of [presence, on_road] over 12 x 12 cells of 3 m round the ego,
    in its axes. The action is ContinuousAction with the steering axis only (``lateral``). The reward
    is ``lane_centering_reward / (1 + lane_centering_cost r^2) + action_reward |action|`` (r the ego's
    lateral offset on its lane) mapped from [``collision_reward``, 1] onto [0, 1], times on_road. The
    config keys are RacetrackEnv's (``other_vehicles``, ``controlled_vehicles`` (1), ``duration``,
    ``collision_reward``, ``lane_centering_cost``, ``lane_centering_reward``, ``action_reward``,
    ``terminate_off_road``; ``speed_limit``, which only the large track reads) and AbstractEnv's.
    An episode ends by a crash, by leaving the road (``terminate_off_road``), or after ``duration``
    seconds. Not yet: ``scene_text()``.
    """

    PRESET = "racetrack-v0"


class RacetrackV1Env(RacetrackEnv):
    """highway-env's ``racetrack-v1`` (ConnectedLaneRacetrackEnv): racetrack-v0 with the connected-lane
    neighbour search (``neighbour_vehicles_connected_lanes``)."""

    PRESET = "racetrack-v1"


class RacetrackLargeEnv(RacetrackEnv):
    """highway-env's ``racetrack-large-v0`` (RacetrackEnvLarge): a longer three-lane track whose lanes
    all have the config's ``speed_limit``; otherwise racetrack-v0 (the ego still starts on one of the
    first two lanes)."""

    PRESET = "racetrack-large-v0"


class RacetrackLargeV1Env(RacetrackLargeEnv):
    """highway-env's ``racetrack-large-v1`` (ConnectedLaneRacetrackEnvLarge): racetrack-large-v0 with
    the connected-lane neighbour search."""

    PRESET = "racetrack-large-v1"


class RacetrackOvalEnv(RacetrackEnv):
    """highway-env's ``racetrack-oval-v0`` (RacetrackEnvOval): an oval of ``no_lanes`` lanes whose two long
    straights are ``length`` + 1 m, with optional obstacles (``block_lane``: the middle lane,
    ``force_decision``: the first and third lanes); otherwise racetrack-v0. ``length`` 0 and
    ``no_lanes`` 0, which highway-env draws from an unseeded generator, are refused."""

    PRESET = "racetrack-oval-v0"


class RacetrackOvalV1Env(RacetrackOvalEnv):
    """highway-env's ``racetrack-oval-v1`` (ConnectedLaneRacetrackEnvOval): racetrack-oval-v0 with the
    connected-lane neighbour search."""

    PRESET = "racetrack-oval-v1"


class LaneKeepingEnv(HighwayEnv):
    """highway-env's ``lane-keeping-v0``: steering a dynamical bicycle model (BicycleVehicle: lateral slip
    and yaw rate) along a sine lane, alone, on the same engine.

    The observation is highway-env's AttributesObservation: an ``OrderedDict`` of float64 (4, 1) arrays
    in the order of ``observation["attributes"]`` (``state``: y, heading, lateral speed, yaw rate;
    ``derivative``: their rates; ``reference_state``: the reference lane's y and heading), ``state``
    and ``derivative`` with uniform noise of ``state_noise`` and ``derivative_noise`` (>= 0) drawn
    from the env's generator at every observation. The action is a ContinuousAction of the steering
    alone (``Box(-1, 1, (1,))`` onto [-pi/3, pi/3]) with ``dynamical: true``; a DiscreteAction or
    both axes can be configured, but not a kinematic ego (highway-env raises there). The reward is
    1 - (lat / 10)^2 on the reference lane; episodes are never terminated and are truncated after 200
    steps (the TimeLimit highway-env registers the id with, built in). The config keys are
    AbstractEnv's and ``state_noise``, ``derivative_noise``; any other raises ``ValueError``. A step's
    info is ``{}`` and reset's has no ``rewards``, as in highway-env. Its ``gymnasium.make_vec`` is
    Gymnasium's SyncVectorEnv (sarad's threaded vector env batches float32 arrays and AbstractEnv's
    info). Not yet: ``scene_text()``.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 20}
    PRESET = "lane-keeping-v0"
    THREADED_VECTOR_ENV = False

    def _adopt_core_config(self) -> None:
        super()._adopt_core_config()
        observation = self.config["observation"]
        if observation["type"] == "AttributesObservation":
            self.observation_space = spaces.Dict(
                {name: spaces.Box(-np.inf, np.inf, shape=(4, 1), dtype=np.float64) for name in observation["attributes"]}
            )

    def _observation(self, values: np.ndarray) -> Any:
        observation = self._built_config["observation"]
        if observation["type"] != "AttributesObservation":
            return values
        return OrderedDict((name, values[k]) for k, name in enumerate(observation["attributes"]))

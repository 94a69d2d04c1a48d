"""sarad for Python: highway-env's highway driving, step for step and thousands of times faster.

Importing the package registers thirty-two Gymnasium ids::

    sarad/highway-v0        highway-env's highway-v0
    sarad/highway-fast-v0   highway-env's highway-fast-v0
    sarad/sarad-v0          the SARAD paper's env (4 lanes, 10 cars, 10 x [x, y, vx, vy])
    sarad/merge-v0          highway-env's merge-v0 (the highway with an access ramp)
    sarad/two-way-v0        highway-env's two-way-v0 (overtaking against oncoming traffic)
    sarad/u-turn-v0         highway-env's u-turn-v0 (a U-turn past slow vehicles)
    sarad/roundabout-v0     highway-env's roundabout-v0 (a two-lane roundabout with four entries)
    sarad/exit-v0           highway-env's exit-v0 (a highway with an exit lane and ramp)
    sarad/merge-generic-v0  highway-env's merge-generic-v0 (merge-v0 with lanes, traffic and lengths configurable)
    sarad/roundabout-generic-v0  highway-env's roundabout-generic-v0 (radius, lanes and traffic configurable)
    sarad/intersection-v0   highway-env's intersection-v0 (a four-way crossing with right of way)
    sarad/intersection-v1   highway-env's intersection-v1 (the crossing under continuous control of a bicycle model)
    sarad/intersection-multi-agent-v0  intersection-v0 with two egos: tuples of observations and actions
    sarad/intersection-multi-agent-v1, sarad/intersection-multi-agent-v2
                            the same registered with the MultiAgentWrapper as highway-env's are (tuple
                            rewards and terminated; -v2 with the connected-lane neighbour search)
    sarad/racetrack-v0      highway-env's racetrack-v0 (continuous steering round a two-lane track)
    sarad/racetrack-large-v0  highway-env's racetrack-large-v0 (a longer three-lane track)
    sarad/racetrack-oval-v0   highway-env's racetrack-oval-v0 (an oval of configurable lanes and length)
    sarad/lane-keeping-v0   highway-env's lane-keeping-v0 (steering a bicycle model along a sine lane)
    sarad/parking-v0        highway-env's parking-v0 (a GoalEnv: park in a goal spot, continuous control)
    sarad/parking-ActionRepeat-v0  parking-v0 with one action a second for 20 s
    sarad/parking-parked-v0 parking-v0 with 10 parked vehicles
    sarad/merge-v1, sarad/u-turn-v1, sarad/roundabout-v1, sarad/exit-v1,
    sarad/merge-generic-v1, sarad/roundabout-generic-v1, sarad/intersection-v2,
    sarad/racetrack-v1, sarad/racetrack-large-v1, sarad/racetrack-oval-v1
                            their -v0 with the connected-lane neighbour search

``gymnasium.make("sarad/highway-v0", config={...}, render_mode="rgb_array")`` then works as
``gymnasium.make("highway-v0", ...)`` does; without the import, Gymnasium 1.x's module syntax
``gymnasium.make("sarad:sarad/highway-v0")`` imports it first.

Modules: :mod:`sarad.env` (the env), :mod:`sarad.vector` (a threaded vector env),
:mod:`sarad.expert` (the rule expert), :mod:`sarad.safety` (the collision shield).
"""

from __future__ import annotations

import difflib
import functools
from typing import Any

import gymnasium

from sarad.env import (
    ConnectedLaneMultiAgentIntersectionEnv, ExitEnv, ExitV1Env, GoalEnv, HighwayEnv, HighwayFastEnv, IntersectionEnv,
    IntersectionV1Env, IntersectionV2Env, LaneKeepingEnv, MergeEnv, MergeGenericEnv, MergeGenericV1Env, MergeV1Env,
    MultiAgentIntersectionEnv, MultiAgentWrapper, ParkingActionRepeatEnv, ParkingEnv, ParkingParkedEnv,
    RacetrackEnv, RacetrackLargeEnv, RacetrackLargeV1Env, RacetrackOvalEnv, RacetrackOvalV1Env, RacetrackV1Env,
    RoundaboutEnv, RoundaboutGenericEnv, RoundaboutGenericV1Env, RoundaboutV1Env, SaradEnv, TwoWayEnv, UTurnEnv,
    UTurnV1Env,
)

__version__ = "0.1.0"

#: The env ids this package registers, with their env classes.
ENV_IDS: dict[str, type[HighwayEnv]] = {
    "sarad/highway-v0": HighwayEnv,
    "sarad/highway-fast-v0": HighwayFastEnv,
    "sarad/sarad-v0": SaradEnv,
    "sarad/merge-v0": MergeEnv,
    "sarad/two-way-v0": TwoWayEnv,
    "sarad/u-turn-v0": UTurnEnv,
    "sarad/roundabout-v0": RoundaboutEnv,
    "sarad/merge-v1": MergeV1Env,
    "sarad/u-turn-v1": UTurnV1Env,
    "sarad/roundabout-v1": RoundaboutV1Env,
    "sarad/exit-v0": ExitEnv,
    "sarad/exit-v1": ExitV1Env,
    "sarad/merge-generic-v0": MergeGenericEnv,
    "sarad/roundabout-generic-v0": RoundaboutGenericEnv,
    "sarad/merge-generic-v1": MergeGenericV1Env,
    "sarad/roundabout-generic-v1": RoundaboutGenericV1Env,
    "sarad/intersection-v0": IntersectionEnv,
    "sarad/intersection-v1": IntersectionV1Env,
    "sarad/intersection-v2": IntersectionV2Env,
    "sarad/intersection-multi-agent-v0": MultiAgentIntersectionEnv,
    "sarad/intersection-multi-agent-v1": MultiAgentIntersectionEnv,
    "sarad/intersection-multi-agent-v2": ConnectedLaneMultiAgentIntersectionEnv,
    "sarad/racetrack-v0": RacetrackEnv,
    "sarad/racetrack-v1": RacetrackV1Env,
    "sarad/racetrack-large-v0": RacetrackLargeEnv,
    "sarad/racetrack-large-v1": RacetrackLargeV1Env,
    "sarad/racetrack-oval-v0": RacetrackOvalEnv,
    "sarad/racetrack-oval-v1": RacetrackOvalV1Env,
    "sarad/lane-keeping-v0": LaneKeepingEnv,
    "sarad/parking-v0": ParkingEnv,
    "sarad/parking-ActionRepeat-v0": ParkingActionRepeatEnv,
    "sarad/parking-parked-v0": ParkingParkedEnv,
}

#: The ids whose default config has MultiAgentObservation and MultiAgentAction (Tuple spaces).
MULTI_AGENT_IDS = ("sarad/intersection-multi-agent-v0", "sarad/intersection-multi-agent-v1",
                   "sarad/intersection-multi-agent-v2")
#: Those registered with highway-env's MultiAgentWrapper (additional_wrappers), as highway-env registers them.
MULTI_AGENT_WRAPPER_IDS = MULTI_AGENT_IDS[1:]


def _register() -> None:
    from sarad.vector import HighwayVectorEnv, sync_vector_env

    for env_id, env_class in ENV_IDS.items():
        if env_id in gymnasium.registry:
            continue
        vector = HighwayVectorEnv if env_class.THREADED_VECTOR_ENV else sync_vector_env
        wrappers = (MultiAgentWrapper.wrapper_spec(),) if env_id in MULTI_AGENT_WRAPPER_IDS else ()
        gymnasium.register(
            id=env_id,
            entry_point=f"{env_class.__module__}:{env_class.__name__}",
            additional_wrappers=wrappers,
            vector_entry_point=functools.partial(vector, env_id),
        )


def make(env_id: str, **kwargs: Any) -> gymnasium.Env:
    """``gymnasium.make`` for the sarad ids ("sarad/highway-v0" or just "highway-v0").

    Takes the same keyword arguments (``config``, ``render_mode``, ...). Raises
    ``gymnasium.error.NameNotFound`` for an id sarad does not provide.
    """
    full_id = env_id if env_id.startswith("sarad/") else f"sarad/{env_id}"
    if full_id not in ENV_IDS:
        nearest = difflib.get_close_matches(full_id, ENV_IDS, n=1)
        hint = f" (did you mean {nearest[0]!r}?)" if nearest else ""
        raise gymnasium.error.NameNotFound(f"sarad has no env {env_id!r}{hint}; ids: {', '.join(ENV_IDS)}")
    return gymnasium.make(full_id, **kwargs)


_register()

__all__ = [
    "ConnectedLaneMultiAgentIntersectionEnv", "ENV_IDS", "ExitEnv", "ExitV1Env", "GoalEnv", "HighwayEnv", "HighwayFastEnv",
    "LaneKeepingEnv", "MULTI_AGENT_IDS", "MULTI_AGENT_WRAPPER_IDS", "MergeEnv", "MergeGenericEnv", "MergeGenericV1Env",
    "MergeV1Env", "MultiAgentIntersectionEnv", "MultiAgentWrapper", "ParkingActionRepeatEnv", "ParkingEnv",
    "ParkingParkedEnv", "RacetrackEnv", "RacetrackLargeEnv", "RacetrackLargeV1Env", "RacetrackOvalEnv", "RacetrackOvalV1Env",
    "RacetrackV1Env", "RoundaboutEnv", "RoundaboutGenericEnv", "RoundaboutGenericV1Env", "RoundaboutV1Env", "SaradEnv",
    "TwoWayEnv", "UTurnEnv", "UTurnV1Env", "make", "__version__",
]

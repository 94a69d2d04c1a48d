#!/usr/bin/python3
"""Record reference trajectories from highway-env 1.12.1 for the network scenarios of issue 26.

Run with Debian's python3 and the vendored packages, one id per process (intersection
mutates IDMVehicle class attributes, so ids must not share a process):

    PYTHONPATH=/work/shared/third_party/python PYTHONDONTWRITEBYTECODE=1 SDL_VIDEODRIVER=dummy \
        /usr/bin/python3 tools/record_highway_env.py merge-v0 [--seed 0] [--out tests/data/highway-env] \
        [--config '{"other_vehicles_type": "highway_env.vehicle.behavior.LinearVehicle"}' --tag linear]

Writes <out>/scn_<id>_seed<N>.jsonl (with --config: gym.make(id, config=CONFIG), written to
<out>/scn_<id>_<TAG>_seed<N>.jsonl; format: tests/data/highway-env/README.md, section
"Network scenarios") and prints one JSON line with the timing of highway-env on this id.

Deterministic: reset(seed=N); the policy's actions come from numpy.random.default_rng(N + 1000):
per agent per step (agents in order) IDLE if `random() < 0.5`, else `integers(n)`; the episode runs until terminated or
truncated (the gym.make wrappers included, so two-way-v0 stops at its TimeLimit of 15), capped at
the env's own duration in policy steps (or MAX_STEPS when the env has no time limit), or at --max-steps.
Floats are written with repr (round-trip exact); observations are the float32 values.

With --config JSON --tag TAG (both or neither), the env is made with that config (gym.make(id, config=...)),
which may name another action type: a ContinuousAction's actions are then
rng.uniform(-1, 1, size).astype(float32) per step (random continuous actions), a DiscreteAction's
rng.integers(n); the file is <out>/scn_<id>_<TAG>_seed<N>.jsonl and its header holds the config given.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")


def _has_avx512() -> bool:
    try:
        with open("/proc/cpuinfo") as f:
            return " avx512f " in f.read().replace("\n", " ")
    except OSError:
        return False


# As tests/python/conftest.py: on an AVX-512 machine numpy's SVML transcendental functions and OpenBLAS's
# AVX-512 dot differ from glibc's libm in the last bit, which the recordings (and sarad) must not see.
if _has_avx512():
    os.environ.setdefault("NPY_DISABLE_CPU_FEATURES", "AVX512F AVX512CD AVX512_SKX AVX512_CLX AVX512_CNL AVX512_ICL")
    os.environ.setdefault("OPENBLAS_CORETYPE", "Haswell")

import numpy as np  # noqa: E402

import gymnasium as gym  # noqa: E402
import highway_env  # noqa: E402,F401  (registers the ids)
from highway_env.vehicle.controller import ControlledVehicle, MDPVehicle  # noqa: E402
from highway_env.vehicle.behavior import IDMVehicle, LinearVehicle  # noqa: E402
from highway_env.vehicle.dynamics import BicycleVehicle  # noqa: E402

IDS = [
    "highway-v0",
    "merge-v0", "merge-v1", "merge-generic-v0", "merge-generic-v1",
    "roundabout-v0", "roundabout-v1", "roundabout-generic-v0", "roundabout-generic-v1",
    "intersection-v0", "intersection-v1", "intersection-v2",
    "intersection-multi-agent-v0", "intersection-multi-agent-v1", "intersection-multi-agent-v2",
    "exit-v0", "exit-v1", "two-way-v0", "u-turn-v0", "u-turn-v1",
    "lane-keeping-v0",
    "racetrack-v0", "racetrack-v1", "racetrack-large-v0", "racetrack-large-v1",
    "racetrack-oval-v0", "racetrack-oval-v1",
    "parking-v0", "parking-ActionRepeat-v0", "parking-parked-v0",
]
MAX_STEPS = 100  # safety cap for envs without truncation (merge, two-way's own env)

VEH_FIELDS = [
    "id", "kind", "x", "y", "vx", "vy", "heading", "speed", "lane", "target_lane",
    "target_speed", "crashed", "route", "timer", "delta", "speed_index", "is_yielding",
    "enable_lane_change", "linear_parameters",
]


def js(x):
    """Make a value JSON-serialisable without losing precision."""
    if isinstance(x, dict):
        return {str(k): js(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [js(v) for v in x]
    if isinstance(x, np.ndarray):
        if x.dtype == np.float32:
            return js(x.astype(np.float64).tolist())
        return js(x.tolist())
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        f = float(x)
        if math.isnan(f) or math.isinf(f):
            return repr(f)
        return f
    if isinstance(x, type):
        return x.__module__ + "." + x.__qualname__
    if callable(x) and hasattr(x, "func"):  # functools.partial
        return repr(x)
    return x


def lane_id(index):
    if index is None:
        return None
    f, t, i = index
    return [f, t, None if i is None else int(i)]


class Ids:
    def __init__(self):
        self.ids = {}

    def __call__(self, v):
        key = id(v)
        if key not in self.ids:
            self.ids[key] = (len(self.ids), v)  # keep v alive so id() is not reused
        return self.ids[key][0]


def veh_row(v, ids):
    row = [
        ids(v),
        type(v).__name__,
        float(v.position[0]),
        float(v.position[1]),
        float(v.velocity[0]),
        float(v.velocity[1]),
        float(v.heading),
        float(v.speed),
        lane_id(v.lane_index),
        lane_id(getattr(v, "target_lane_index", None)),
        js(getattr(v, "target_speed", None)),
        bool(v.crashed),
        [lane_id(r) for r in v.route] if getattr(v, "route", None) else getattr(v, "route", None),
        js(getattr(v, "timer", None)),
        js(v.DELTA) if isinstance(v, IDMVehicle) else None,
        js(getattr(v, "speed_index", None)) if isinstance(v, MDPVehicle) else None,
        bool(getattr(v, "is_yielding", False)),
        js(getattr(v, "enable_lane_change", None)),
        # LinearVehicle and its subclasses: ACCELERATION_PARAMETERS then STEERING_PARAMETERS
        js([float(x) for x in v.ACCELERATION_PARAMETERS] + [float(x) for x in v.STEERING_PARAMETERS])
        if isinstance(v, LinearVehicle) else None,
    ]
    return row


def bicycle_rows(road):
    """BicycleVehicle's own state beyond veh_row (lane-keeping-v0): per such vehicle in road order,
    [lateral_speed, yaw_rate, action steering, action acceleration]."""
    return [[float(v.lateral_speed), float(v.yaw_rate), float(v.action["steering"]),
             float(v.action["acceleration"])] for v in road.vehicles if isinstance(v, BicycleVehicle)]


def reference_lane(u):
    """LaneKeepingEnv's reference lane (`u.lane`, the lane of its reward and reference_state), else None."""
    lane = getattr(u, "lane", None)
    if lane is None:
        return None
    return [lane_id(i) for i in u.road.network.lanes_dict() if u.road.network.get_lane(i) is lane][0]


def obj_rows(road, ids):
    return [
        [ids(o), type(o).__name__, float(o.position[0]), float(o.position[1]), float(o.heading),
         bool(o.crashed), bool(o.hit)]
        for o in road.objects
    ]


def available(u):
    try:
        a = u.get_available_actions()
        return js([list(x) if isinstance(x, tuple) else x for x in a])
    except Exception as e:  # noqa: BLE001
        return repr(e)


def env_duration(u):
    return u.config.get("duration")


IDLE = 1  # "IDLE" is action 1 in DiscreteMetaAction's full, longitudinal and lateral sets


def one(rng, n):
    """IDLE with probability 1/2 (one rng.random() draw), else rng.integers(n)."""
    if rng.random() < 0.5:
        return IDLE
    return int(rng.integers(n))


def policy(rng, space, config_given=False):
    if isinstance(space, gym.spaces.Tuple):
        return tuple(one(rng, s.n) for s in space.spaces)
    if isinstance(space, gym.spaces.Box):  # ContinuousAction (the racetracks' default too): uniform in [-1, 1], float32
        return rng.uniform(-1.0, 1.0, space.shape).astype(np.float32)
    if config_given:  # any other action type given by --config (DiscreteAction): uniform ids
        return int(rng.integers(space.n))
    return one(rng, space.n)


def record(env_id, seed, out_dir, speed_seconds, config=None, tag=None, max_steps=None):
    env = gym.make(env_id, config=config) if config else gym.make(env_id)
    u = env.unwrapped
    t0 = time.perf_counter()
    obs, info = env.reset(seed=seed)
    t_reset = time.perf_counter() - t0
    ids = Ids()
    # intersection: step() clears and spawns vehicles after the observation was taken; keep the rows as
    # they were at observation time too ("veh_obs"), by wrapping the instance's _clear_vehicles.
    pre = {}
    if hasattr(u, "_clear_vehicles"):
        clear = u._clear_vehicles

        def clear_and_keep():
            pre["veh"] = [veh_row(v, ids) for v in u.road.vehicles]
            clear()

        u._clear_vehicles = clear_and_keep
    rng = np.random.default_rng(seed + 1000)
    dur = env_duration(u)
    pf = u.config["policy_frequency"]
    cap = int(round(dur * pf)) if dur is not None else MAX_STEPS
    if env.spec.max_episode_steps:
        cap = min(cap, env.spec.max_episode_steps) if dur is not None else env.spec.max_episode_steps
    if max_steps is not None:
        cap = min(cap, max_steps)
    header = {
        "kind": "header",
        "env": env_id,
        "env_class": type(u).__module__ + "." + type(u).__qualname__,
        "wrappers": str(env),
        "max_episode_steps": env.spec.max_episode_steps,
        "additional_wrappers": [w.name for w in (env.spec.additional_wrappers or ())],
        "seed": seed,
        "action_rng": f"numpy.random.default_rng({seed + 1000}); " + (
            "per step: uniform(-1, 1, size).astype(float32)" if isinstance(env.action_space, gym.spaces.Box)
            else "per step: integers(n)" if config is not None
            else "per agent per step: IDLE (1) if random() < 0.5 else integers(n)"),
        "config_given": config,
        "step_cap": cap,
        "highway_env": "1.12.1",
        "gymnasium": gym.__version__,
        "numpy": np.__version__,
        "config": js(u.config),
        "action_space": str(env.action_space),
        "observation_space": str(env.observation_space),
        "action_names": js(getattr(u.action_type, "actions", None)
                           or getattr(getattr(u.action_type, "agents_action_types", [None])[0], "actions", None)),
        "veh_fields": VEH_FIELDS,
        "obj_fields": ["id", "kind", "x", "y", "heading", "crashed", "hit"],
        "network": js(u.road.network.to_config()),
        "nondeterministic": ["reset.info.action (action_space.sample() of a freshly built, unseeded space)",
                             "reset.info.rewards.lane_change_reward and reset.info.agents_rewards where they "
                             "depend on that action"],
    }
    lines = [header]
    lines.append({
        "kind": "reset", "t": 0,
        "info": js(info),
        "available_actions": available(u),
        "veh": [veh_row(v, ids) for v in u.road.vehicles],
        "obj": obj_rows(u.road, ids),
        "obs": js(obs),
    })
    if hasattr(u, "lanes"):  # LaneKeepingEnv
        lines[-1]["bicycle"] = bicycle_rows(u.road)
        lines[-1]["reference_lane"] = reference_lane(u)
    t_steps = 0.0
    n = 0
    terminated = truncated = False
    while n < cap:
        a = policy(rng, env.action_space, config is not None)
        t0 = time.perf_counter()
        obs, reward, terminated, truncated, info = env.step(a)
        t_steps += time.perf_counter() - t0
        n += 1
        lines.append({
            "kind": "step", "t": n,
            "action": js(a),
            "reward": js(reward),
            "terminated": js(terminated),
            "truncated": js(truncated),
            "rewards": js(info.get("rewards")),
            "info": js(info),
            "time": js(u.time),
            "available_actions": available(u),
            "veh": [veh_row(v, ids) for v in u.road.vehicles],
            "obj": obj_rows(u.road, ids),
            "obs": js(obs),
        })
        if pre:
            lines[-1]["veh_obs"] = pre.pop("veh")
        if hasattr(u, "lanes"):  # LaneKeepingEnv
            lines[-1]["bicycle"] = bicycle_rows(u.road)
            lines[-1]["reference_lane"] = reference_lane(u)
        # MultiAgentWrapper replaces terminated by the per-agent tuple; the episode ends on the
        # env's own aggregate rule (any crashed or all arrived), as for the unwrapped env.
        ended = u._is_terminated() if isinstance(terminated, (tuple, list)) else bool(terminated)
        if ended or truncated:
            break
    end = "terminated" if (u._is_terminated()) else ("truncated" if truncated else "cap")
    lines.append({"kind": "end", "steps": n, "reason": end})
    path = os.path.join(out_dir, f"scn_{env_id}_{tag}_seed{seed}.jsonl" if tag else f"scn_{env_id}_seed{seed}.jsonl")
    with open(path, "w") as f:
        for line in lines:
            f.write(json.dumps(line, allow_nan=False) + "\n")
    size = os.path.getsize(path)

    # Speed: random actions, one env, reset on episode end, for about speed_seconds.
    rng2 = np.random.default_rng(seed + 2000)
    env.reset(seed=seed + 1)
    steps = resets = 0
    t_step = t_res = 0.0
    wall0 = time.perf_counter()
    while speed_seconds > 0 and (time.perf_counter() - wall0 < speed_seconds or steps < 20):
        a = policy(rng2, env.action_space, config is not None)
        t0 = time.perf_counter()
        _, _, te, tr, _ = env.step(a)
        t_step += time.perf_counter() - t0
        steps += 1
        ended = (u._is_terminated() if isinstance(te, (tuple, list)) else bool(te)) or bool(tr)
        if ended:
            t0 = time.perf_counter()
            env.reset()
            t_res += time.perf_counter() - t0
            resets += 1
    wall = time.perf_counter() - wall0
    env.close()
    return {
        "env": env_id, "seed": seed, "file": os.path.basename(path), "bytes": size,
        "steps": n, "end": end, "record_step_s": t_steps, "reset_s": t_reset,
        "speed_steps": steps, "speed_resets": resets, "speed_wall_s": wall,
        "steps_per_s_excl_reset": steps / t_step if t_step else None,
        "steps_per_s_incl_reset": steps / wall if wall else None,
        "reset_ms": 1000 * t_res / resets if resets else None,
    }


def main():
    p = argparse.ArgumentParser()
    p.add_argument("env", choices=IDS + ["all"])
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default=os.path.join(os.path.dirname(__file__), "..", "tests", "data", "highway-env"))
    p.add_argument("--speed-seconds", type=float, default=10.0)
    p.add_argument("--config", type=json.loads, help="a JSON object of config keys for gym.make (needs --tag)")
    p.add_argument("--tag", help="the file name's tag for a --config recording")
    p.add_argument("--max-steps", type=int, help="cap the recorded episode at this many policy steps")
    args = p.parse_args()
    if bool(args.config) != bool(args.tag):
        sys.exit("--config and --tag go together")
    if args.env == "all":
        sys.exit("run one id per process (intersection changes IDMVehicle class attributes)")
    res = record(args.env, args.seed, args.out, args.speed_seconds, args.config, args.tag, args.max_steps)
    print(json.dumps(res))


if __name__ == "__main__":
    main()

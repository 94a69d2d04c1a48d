"""Speed of the sarad Python package, against the CLI and highway-env in the same run.

    PYTHONPATH=build/python:../shared/third_party/python /usr/bin/python3 bench/python_bench.py

Prints one JSON line per measurement:
  single   env.step of gymnasium.make("sarad/highway-v0"), random actions, reset on done, beside
           `sarad bench sim` on the same config and highway-env's own gymnasium.make("highway-v0")
  vector   HighwayVectorEnv(num_envs=16, threads=2) beside `sarad bench sim --envs 16 --threads 2`
  sb3      Stable-Baselines3 DQN with the paper's hyper-parameters, learn() env steps/s on
           sarad/highway-v0 and on highway-env's highway-v0 (both with the config above)
  sb3_ppo  Stable-Baselines3 PPO with configs/ppo.toml's hyper-parameters, learn() env steps/s
           on 16 sarad/highway-v0 envs and on one highway-env highway-v0 (the same 2,048-row
           rollouts), beside `sarad bench train --config configs/ppo.toml` (the sarad preset)

With --roads it measures every id instead and prints one Markdown table: each id's default
config, one env, random actions from its action space, resets included, from C++ (`sarad bench
sim --env ID`), from Python (gymnasium.make("sarad/ID")) and highway-env's gymnasium.make(ID),
with the multiples (issue 26's targets: 1,000x from C++, 500x from Python).

With --grayscale it measures GrayscaleObservation instead (tools/grayscale_difference.py's
128 x 64 x 4 stack, highway-v0's default config otherwise): env.step per second of sarad/highway-v0
and of highway-env's highway-v0 (pygame drawing offscreen), one JSON line; the rates are per
second of the process's CPU time, so that other jobs on the machine do not skew the ratio.

Options: --sarad BINARY (default build/sarad), --seconds (per measurement), --sb3-steps,
--sb3-ppo-steps, --skip-highway-env (its SB3 runs take minutes), --roads [ID ...] (all ids when
none is given), --grayscale.
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import subprocess
import sys
import time

import gymnasium
import numpy as np

import sarad
from sarad.vector import HighwayVectorEnv

# The config `sarad bench sim` uses: highway-v0 with 10 vehicles, 10 x [x, y, vx, vy].
CONFIG = {"lanes_count": 4, "vehicles_count": 10, "duration": 40,
          "observation": {"type": "Kinematics", "vehicles_count": 10, "features": ["x", "y", "vx", "vy"]}}


def bench_rate(binary: str, *args: str) -> float:
    """steps_per_s of the last JSON line of `sarad bench ARGS...`."""
    out = subprocess.run([binary, "bench", *args], check=True, capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])["steps_per_s"]


def cli_rate(binary: str, *args: str) -> float:
    return bench_rate(binary, "sim", "--env", "highway-v0", "--config", json.dumps(CONFIG), *args)


def single_rate(env: gymnasium.Env, seconds: float, batch: int = 1000, clock=time.perf_counter) -> float:
    """env.step per second of `clock` over about `seconds`, random actions from the env's action
    space (seeded), reset on termination (every agent's, under the MultiAgentWrapper) or truncation;
    checked every `batch` steps."""
    env.action_space.seed(0)
    env.reset(seed=0)
    steps, start = 0, clock()
    while clock() - start < seconds:
        for _ in range(batch):
            _, _, terminated, truncated, _ = env.step(env.action_space.sample())
            # the MultiAgentWrapper's terminated is a tuple per agent: reset once all are done
            if (all(terminated) if isinstance(terminated, tuple) else terminated) or truncated:
                env.reset()
        steps += batch
    return steps / (clock() - start)


def grayscale_line(seconds: float) -> dict:
    """--grayscale's measurement (CPU time; see the module's docstring)."""
    sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "tools"))
    import highway_env  # noqa: F401
    from grayscale_difference import OBSERVATION

    os.environ["SDL_VIDEODRIVER"] = "offscreen"  # "dummy" turns highway-env's viewer off
    config = {"observation": OBSERVATION}
    ours = single_rate(gymnasium.make("sarad/highway-v0", config=config), seconds, batch=100, clock=time.process_time)
    theirs = single_rate(gymnasium.make("highway-v0", config=config), seconds, batch=5, clock=time.process_time)
    return {"bench": "python_grayscale", "env": "highway-v0", "observation_shape": OBSERVATION["observation_shape"],
            "stack_size": OBSERVATION["stack_size"], "steps_per_cpu_s": ours, "highway_env_steps_per_cpu_s": theirs,
            "speedup_over_highway_env": ours / theirs}


def roads_table(binary: str, ids: list[str], seconds: float, with_highway_env: bool) -> str:
    """The Markdown table of --roads, one row per id (its default config)."""
    rows = ["| id | C++ steps/s | Python steps/s | highway-env steps/s | C++ / highway-env | Python / highway-env |",
            "|---|---|---|---|---|---|"]
    for env_id in ids:
        python = single_rate(gymnasium.make(f"sarad/{env_id}"), seconds)
        cpp = bench_rate(binary, "sim", "--env", env_id, "--steps", str(max(int(python * seconds * 2), 10_000)))
        theirs = float("nan")
        if with_highway_env:
            import highway_env  # noqa: F401

            theirs = single_rate(gymnasium.make(env_id), seconds, batch=10)
        rows.append(f"| `{env_id}` | {cpp:,.0f} | {python:,.0f} | {theirs:,.1f} | {cpp / theirs:,.0f}x | "
                    f"{python / theirs:,.0f}x |")
        print(json.dumps({"bench": "road", "env": env_id, "cpp_steps_per_s": cpp, "python_steps_per_s": python,
                          "highway_env_steps_per_s": theirs}), file=sys.stderr, flush=True)
    return "\n".join(rows)


def vector_rate(num_envs: int, threads: int, seconds: float) -> float:
    envs = HighwayVectorEnv("sarad/highway-v0", num_envs, config=CONFIG, threads=threads)
    envs.reset(seed=0)
    rng = np.random.default_rng(0)
    calls, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        for _ in range(100):
            envs.step(rng.integers(0, 5, size=num_envs))
        calls += 100
    return calls * num_envs / (time.perf_counter() - start)


def sb3_rate(env_id: str, steps: int) -> float:
    from stable_baselines3 import DQN

    env = gymnasium.make(env_id, config=CONFIG)
    model = DQN("MlpPolicy", env, policy_kwargs={"net_arch": [256, 256]}, learning_rate=1e-4, batch_size=32,
                buffer_size=15_000, learning_starts=200, gamma=0.9, train_freq=1, gradient_steps=1,
                target_update_interval=50, seed=0, device="cpu")
    start = time.perf_counter()
    model.learn(total_timesteps=steps)
    return steps / (time.perf_counter() - start)


def sb3_ppo_rate(env_id: str, n_envs: int, steps: int) -> float:
    """SB3's PPO with configs/ppo.toml's hyper-parameters: rollouts of 2,048 rows (n_steps per env
    = 2,048 / n_envs), 4 epochs of 512-row minibatches, lr 5e-4 falling linearly. SB3 has no
    shared trunk, so its policy and value networks are two tanh [64, 64] MLPs."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env

    envs = make_vec_env(env_id, n_envs=n_envs, seed=0, env_kwargs={"config": CONFIG})
    model = PPO("MlpPolicy", envs, n_steps=2048 // n_envs, batch_size=512, n_epochs=4, gamma=0.9, gae_lambda=0.95,
                clip_range=0.2, ent_coef=0.01, vf_coef=0.5, max_grad_norm=0.5,
                learning_rate=lambda remaining: 5e-4 * remaining, policy_kwargs={"net_arch": [64, 64]},
                seed=0, device="cpu")
    start = time.perf_counter()
    model.learn(total_timesteps=steps)
    return model.num_timesteps / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    root = pathlib.Path(__file__).resolve().parents[1]
    parser.add_argument("--sarad", default=str(root / "build" / "sarad"))
    parser.add_argument("--seconds", type=float, default=3.0)
    parser.add_argument("--sb3-steps", type=int, default=5000)
    parser.add_argument("--sb3-ppo-steps", type=int, default=20480)
    parser.add_argument("--skip-highway-env", action="store_true")
    parser.add_argument("--roads", nargs="*", metavar="ID", help="the per-id table (every id when none is given)")
    parser.add_argument("--grayscale", action="store_true", help="GrayscaleObservation's steps/s beside highway-env's")
    args = parser.parse_args()
    if args.grayscale:
        print(json.dumps(grayscale_line(args.seconds)), flush=True)
        return
    if args.roads is not None:
        ids = args.roads or [env_id.removeprefix("sarad/") for env_id in sarad.ENV_IDS if env_id != "sarad/sarad-v0"]
        unknown = [env_id for env_id in ids if f"sarad/{env_id}" not in sarad.ENV_IDS]
        if unknown:
            parser.error(f"--roads: sarad has no env {unknown[0]!r}; ids: {', '.join(sarad.ENV_IDS)}")
        print(roads_table(args.sarad, ids, args.seconds, not args.skip_highway_env), flush=True)
        return
    import torch

    torch.set_num_threads(1)  # one LibTorch thread per learner is fastest here (README)

    ours = single_rate(gymnasium.make("sarad/highway-v0", config=CONFIG), args.seconds)
    raw = single_rate(sarad.HighwayEnv(config=CONFIG), args.seconds)
    cli = cli_rate(args.sarad, "--steps", str(int(ours * args.seconds)))
    line = {"bench": "python_single", "env": "sarad/highway-v0", "vehicles_count": 10,
            "steps_per_s": ours, "unwrapped_steps_per_s": raw, "sarad_bench_sim_steps_per_s": cli,
            "share_of_cli": ours / cli, "binding_us_per_step": 1e6 / ours - 1e6 / cli}
    if not args.skip_highway_env:
        import highway_env  # noqa: F401

        theirs = single_rate(gymnasium.make("highway-v0", config=CONFIG), args.seconds)
        line.update({"highway_env_steps_per_s": theirs, "speedup_over_highway_env": ours / theirs})
    print(json.dumps(line), flush=True)

    vec = vector_rate(16, 2, args.seconds)
    cli_vec = cli_rate(args.sarad, "--envs", "16", "--threads", "2", "--steps", str(int(vec * args.seconds)))
    print(json.dumps({"bench": "python_vector", "env": "sarad/highway-v0", "num_envs": 16, "threads": 2,
                      "steps_per_s": vec, "sarad_bench_sim_steps_per_s": cli_vec, "share_of_cli": vec / cli_vec}),
          flush=True)

    sb3 = {"bench": "python_sb3_dqn", "steps": args.sb3_steps, "sarad_steps_per_s": sb3_rate("sarad/highway-v0", args.sb3_steps)}
    if not args.skip_highway_env:
        sb3["highway_env_steps_per_s"] = sb3_rate("highway-v0", args.sb3_steps)
        sb3["speedup"] = sb3["sarad_steps_per_s"] / sb3["highway_env_steps_per_s"]
    print(json.dumps(sb3), flush=True)

    ppo = {"bench": "python_sb3_ppo", "steps": args.sb3_ppo_steps,
           "sarad_16_envs_steps_per_s": sb3_ppo_rate("sarad/highway-v0", 16, args.sb3_ppo_steps),
           "sarad_bench_train_sarad_preset_steps_per_s": bench_rate(args.sarad, "train", "--config", str(root / "configs" / "ppo.toml"), "--steps", "200000")}
    if not args.skip_highway_env:
        ppo["highway_env_1_env_steps_per_s"] = sb3_ppo_rate("highway-v0", 1, 2048)
    print(json.dumps(ppo), flush=True)


if __name__ == "__main__":
    sys.exit(main())

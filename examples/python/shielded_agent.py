"""Any agent behind the sarad shield: here a random one, screened by a fitted predictor.

    sarad collect --env sarad --policy mixed --per-class 2000 --out data
    sarad fit-predictor --kind gbdt-lr --data data --out gbdt-lr.bin
    python3 examples/python/shielded_agent.py gbdt-lr.bin --episodes 20

Runs the agent with and without the shield on the same seeds and prints the collision rates
and the shield's interventions. The predictor may also be a run directory (its [shield]).
"""

from __future__ import annotations

import argparse

import numpy as np

import sarad
from sarad.safety import Shield, ShieldWrapper


def run(env, episodes: int, seed: int, rng: np.random.Generator) -> tuple[float, float]:
    """(collision rate, mean total reward) of a uniform random agent."""
    crashes, totals = 0, []
    for episode in range(episodes):
        env.reset(seed=seed + episode)
        total, done = 0.0, False
        while not done:
            _, reward, terminated, truncated, info = env.step(int(rng.integers(5)))
            total += reward
            done = terminated or truncated
        crashes += info["crashed"]
        totals.append(total)
    return crashes / episodes, float(np.mean(totals))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("predictor", help="a predictor file (sarad fit-predictor) or a run directory")
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("--threshold", type=float, default=None, help="default: the file's 0.5 or the run's")
    parser.add_argument("--seed", type=int, default=1_000_000)
    args = parser.parse_args()

    shield = Shield.load(args.predictor, threshold=args.threshold)
    alone = run(sarad.make("sarad-v0"), args.episodes, args.seed, np.random.default_rng(0))
    shielded = run(ShieldWrapper(sarad.make("sarad-v0"), shield), args.episodes, args.seed, np.random.default_rng(0))
    print(f"random agent alone:       collisions {100 * alone[0]:.0f} %, total reward {alone[1]:.2f}")
    print(f"random agent + shield:    collisions {100 * shielded[0]:.0f} %, total reward {shielded[1]:.2f}")
    stats = shield.stats
    print(f"shield: {stats['interventions']} interventions in {stats['screened']} screened actions "
          f"(emergency braking {stats['emergency_braking']}, lane keeping {stats['lane_keeping']}, "
          f"lowest risk {stats['lowest_risk']})")


if __name__ == "__main__":
    main()

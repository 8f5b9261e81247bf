#!/usr/bin/env python3
"""The speed of amnav.gym's VectorEnv: random actions from a seeded generator in 4,096
environments (``copy=False``: the environment's own arrays, written in place), steps per second
as Gymnasium's own `benchmark_vector_step` counts them, beside the built-in controller's
decisions per second on the same worlds and backend (`amnav.run`, one trial of 4,096 seeds):
the two in turn, three rounds, and the median of each. Run with the Python that has the package
installed:

    target/python-env/bin/python scripts/bench-gym.py [--backend cpu|gpu] [--seconds S]
        [--action-type discrete|wheels|graded]
"""

import argparse

import gymnasium
import numpy as np
from gymnasium.utils.performance import benchmark_vector_step

import amnav
import amnav.gym

ENVS = 4096
MAX_DECISIONS = 2000
ROUNDS = 3


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--backend", default="cpu", choices=["cpu", "gpu"])
    parser.add_argument("--gpu-api", default="auto")
    parser.add_argument("--action-type", default="discrete", choices=["discrete", "wheels", "graded"])
    parser.add_argument("--seconds", type=float, default=2.0, help="each round's VectorEnv measurement")
    args = parser.parse_args()
    cases = [
        ("dense12", dict(world="dense12"), [amnav.World.shipped("dense12")]),
        ("forest*1000", dict(world="forest", worlds=(0, 1000)), None),
    ]
    print(f"amnav.gym: {ENVS} environments, random actions, episodes of at most {MAX_DECISIONS} decisions, "
          f"backend {args.backend}, {args.action_type} actions; the built-in controller on the same worlds, one trial of {ENVS} seeds")
    print(f"{'worlds':<12} {'env steps/s':>12} {'built-in dec./s':>16} {'ratio':>7}")
    for name, kwargs, worlds in cases:
        envs = gymnasium.make_vec(
            "amnav/Nav-v0", num_envs=ENVS, backend=args.backend, gpu_api=args.gpu_api,
            max_decisions=MAX_DECISIONS, copy=False, action_type=args.action_type, **kwargs,
        )
        if worlds is None:
            # Every world with 4 seeds: 4,000 robots spread over the worlds, as the episodes are.
            worlds, seeds = amnav.Family.load("worlds/families/forest.toml").worlds(0, 1000), 4
        else:
            seeds = ENVS
        steps, built_in = [], []
        for _ in range(ROUNDS):
            steps.append(benchmark_vector_step(envs, target_duration=args.seconds, seed=0))
            run = amnav.run(worlds, seeds=seeds, trials=1, backend=args.backend, gpu_api=args.gpu_api,
                            progress=False, max_decisions=MAX_DECISIONS)
            built_in.append(run.decisions / run.seconds)
        rate, base = float(np.median(steps)), float(np.median(built_in))
        print(f"{name:<12} {rate / 1e6:>11.2f}M {base / 1e6:>15.2f}M {rate / base:>7.2f}")
        envs.close()

if __name__ == "__main__":
    main()

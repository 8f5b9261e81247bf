#!/usr/bin/env python3
"""stable-baselines3's PPO training on amnav: a fixed number of decisions of experience in the
forest's first 10 worlds, through amnav.sb3's native VecEnv (all environments one native call a
step) or, as SB3 takes any Gymnasium env, through its DummyVecEnv over one NavEnv a robot
(`make_vec_env`). Time it as a whole, the two in turn, with farm-bench:

    farm-bench -n 3 -- target/python-env/bin/python scripts/bench-sb3.py --vec native \\
        --vs 'target/python-env/bin/python scripts/bench-sb3.py --vec dummy'

Both learn the same number of decisions (--decisions) with the same PPO settings (64 steps
of each environment a rollout, 4 epochs, batches of 2,048); torch runs on one thread. It
prints the decisions per second of its own learn() call, set-up excluded.
"""

import argparse
import time

import torch
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env

from amnav.gym import NavEnv
from amnav.sb3 import NavVecEnv


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--vec", choices=["native", "dummy"], required=True)
    parser.add_argument("--envs", type=int, default=256)
    parser.add_argument("--decisions", type=int, default=262_144)
    args = parser.parse_args()
    torch.set_num_threads(1)
    kwargs = dict(world="forest", worlds=(0, 10), max_decisions=2000)
    if args.vec == "native":
        env = NavVecEnv(args.envs, **kwargs)
    else:
        env = make_vec_env(NavEnv, n_envs=args.envs, env_kwargs=kwargs, seed=0)
    model = PPO("MlpPolicy", env, n_steps=64, batch_size=2048, n_epochs=4, seed=0, device="cpu")
    began = time.perf_counter()
    model.learn(total_timesteps=args.decisions)
    seconds = time.perf_counter() - began
    print(f"{args.vec}: {args.envs} environments, {model.num_timesteps} decisions learned in {seconds:.1f} s: "
          f"{model.num_timesteps / seconds:,.0f} decisions/s")
    env.close()


if __name__ == "__main__":
    main()

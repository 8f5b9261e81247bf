#!/usr/bin/env python3
"""A deep learner beside the associative memory: stable-baselines3's PPO through amnav.sb3.

PPO with SB3's MlpPolicy (two layers of 64 for the policy and the value) over the whole
observation (the three sonar readings, the target's distance and bearing, the wheel speeds and
the situation bits; observations and rewards normalised by VecNormalize), with the four
actions of the model and the default rewards less the model's reward signal, trains on
training worlds 0..K of the forest family, every environment of one native session stepped at
once. At each budget of experience it is evaluated on held-out worlds 1000..1100 (actions
sampled from the policy, as it trained); beside it, the memory (the `default` preset) trained
on the same worlds by the curriculum, as in `q_learning.py`. It writes, under OUT (default
docs/agents):

- `ppo.csv`: success, SPL and the tail (the success of the worst 10% of held-out worlds)
  against the decisions of experience, for each K, of PPO and of the memory;
- `ppo.png`: success and tail against experience, and against K.

Usage (from the repository's root, with the package, stable-baselines3 and torch installed;
matplotlib for the figure):

    python python/examples/ppo.py [--quick] [--out DIR]

`--quick` shrinks everything to seconds (the test suite runs it so). Torch runs on one thread
with its deterministic algorithms, so a second run writes the same table.
"""

import argparse
import os

import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.logger import Logger
from stable_baselines3.common.vec_env import VecNormalize

import amnav
from amnav.sb3 import NavVecEnv
from common import FAMILY, REPO, memory, output_folder, tail, write_csv

#: The rewards PPO learns from: the default weights but the model's reward signal, which is
#: paid for every decision next to an obstacle (its target punishment waits while a sensor
#: fires), so that a policy hovering by a tree out-earns one that reaches the target.
REWARD_WEIGHTS = {"reward": 0.0}
HEADER = ["learner", "training_worlds", "experience_decisions", "success", "spl", "tail_success", "training_success"]


def evaluate(model, normalise: VecNormalize, held_out, envs: int, max_decisions: int):
    """One episode in each of `envs` environments of the held-out worlds (each episode's world
    drawn from its environment's seed), actions sampled from the policy: success rate, mean
    SPL and the tail."""
    env = VecNormalize(NavVecEnv(envs, world=FAMILY, worlds=held_out, max_decisions=max_decisions),
                       training=False, norm_reward=False)
    # The observations normalised as in training, with the statistics training had then.
    env.obs_rms = normalise.obs_rms.copy()
    env.seed(10_000)
    obs = env.reset()
    done = np.zeros(envs, dtype=bool)
    success, spl, world = np.zeros(envs), np.zeros(envs), np.zeros(envs, dtype=np.int64)
    # The actions are drawn from a generator of the evaluation's own, so that an evaluation
    # leaves the training that goes on after it as it would have been without it.
    with torch.random.fork_rng():
        torch.manual_seed(10_000)
        while not done.all():
            actions, _ = model.predict(obs, deterministic=False)
            obs, _, dones, infos = env.step(actions)
            for i in np.flatnonzero(dones & ~done):
                stats = infos[i]["episode_stats"]
                success[i], spl[i], world[i] = stats["success"], stats["spl"], stats["world"]
            done |= dones
    env.close()
    return success.mean(), spl.mean(), tail(world, success)


def ppo(train, budgets, held_out, args):
    """Trains one PPO agent on `train` worlds; (experience, success, SPL, tail, training
    success) at each budget."""
    env = VecNormalize(NavVecEnv(args.envs, world=FAMILY, worlds=train, max_decisions=args.max_decisions,
                                 reward_weights=REWARD_WEIGHTS))
    model = PPO("MlpPolicy", env, n_steps=args.n_steps, batch_size=args.batch_size, n_epochs=4,
                gamma=0.99, ent_coef=0.01, learning_rate=1e-4, seed=0, device="cpu")
    # A logger that writes nothing: SB3's own would make an empty folder in the system's
    # temporary folder on each learn().
    model.set_logger(Logger(folder=None, output_formats=[]))
    points = []
    for budget in budgets:
        if budget > model.num_timesteps:
            model.learn(total_timesteps=int(budget) - model.num_timesteps, reset_num_timesteps=False)
        # Its success in training: its last 100 training episodes' (SB3's buffer of them).
        trained = float(np.mean(model.ep_success_buffer)) if model.ep_success_buffer else 0.0
        points.append((model.num_timesteps, *evaluate(model, env, held_out, args.eval_envs, args.max_decisions), trained))
    env.close()
    return points


def main() -> None:
    parser = argparse.ArgumentParser(description="stable-baselines3's PPO through amnav.sb3 beside the memory")
    parser.add_argument("--quick", action="store_true", help="seconds, not minutes")
    parser.add_argument("--out", default=str(REPO / "docs" / "agents"))
    args = parser.parse_args()
    out = output_folder(parser, args.out)
    quick = args.quick
    torch.set_num_threads(1)
    torch.use_deterministic_algorithms(True)
    args.envs = 32 if quick else 256
    args.n_steps = 32 if quick else 64
    args.batch_size = 256 if quick else 4096
    # About 20 episodes a held-out world, as the memory's 20 seeds meet each once.
    args.eval_envs = 20 if quick else 2000
    args.seeds = 4 if quick else 20
    args.max_decisions = 1500 if quick else 8000
    counts = [1, 3] if quick else [1, 3, 10, 30]
    budgets = [1024, 4096] if quick else [16384, 1e5, 1e6, 4e6]
    held_out = (1000, 1010) if quick else (1000, 1100)
    family = amnav.Family.load(FAMILY)
    lengths = {w.index: w.shortest_path() or 0.0 for w in family.worlds(*held_out)}
    rows = []
    for k in counts:
        train = (0, k)
        for point in ppo(train, budgets, held_out, args):
            rows.append(("ppo", k, *point))
        experience, success, spl, worst, trained = memory(train, held_out, args.seeds, args.max_decisions, lengths)
        rows.append(("memory", k, round(experience), success, spl, worst, trained))
        print(f"K={k}: PPO {rows[-2][3]:.3f} success (tail {rows[-2][5]:.3f}) after {rows[-2][2]} decisions; "
              f"memory {success:.3f} (tail {worst:.3f}) after {experience:.0f} decisions per memory", flush=True)
    write_csv(out, "ppo.csv", HEADER,
              [[learner, k, e, *(f"{v:.4f}" for v in values)] for learner, k, e, *values in rows])
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: wrote the table only")
        return
    figure(plt, rows, counts, held_out, out)
    print(f"wrote {out / 'ppo.csv'} and {out / 'ppo.png'}")


def figure(plt, rows, counts, held_out, out) -> None:
    """Success (and tail, dashed) against experience; the last budget's against K."""
    fig, (left, right) = plt.subplots(1, 2, figsize=(10, 5.2))
    for n, k in enumerate(counts):
        colour = f"C{n}"
        pts = [(e, s, t) for l, kk, e, s, _, t, _ in rows if l == "ppo" and kk == k]
        left.plot([p[0] for p in pts], [p[1] for p in pts], "o-", color=colour, label=f"PPO, {k} training worlds")
        left.plot([p[0] for p in pts], [p[2] for p in pts], "o--", color=colour, alpha=0.5)
        mem = [(e, s) for l, kk, e, s, *_ in rows if l == "memory" and kk == k]
        left.scatter(*zip(*mem), marker="*", s=120, color=colour, label=f"memory, {k} training worlds")
    left.set_xscale("log")
    left.set_xlabel("decisions of experience (per learner)")
    left.set_ylabel(f"held-out success, worlds {held_out[0]}..{held_out[1]}")
    left.set_title("dashed: PPO's worst 10% of worlds", fontsize=9)
    left.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.18), ncol=2)
    for learner, marker, colour in [("ppo", "o", "C0"), ("memory", "*", "C3")]:
        last = {}
        for l, k, e, s, p, t, _ in rows:
            if l == learner:
                last[k] = (s, p, t)
        ks = sorted(last)
        for column, name, line in [(0, "success", "-"), (1, "SPL", "--"), (2, "worst 10% success", ":")]:
            right.plot(ks, [last[k][column] for k in ks], marker + line, color=colour, label=f"{learner}: {name}")
    right.set_xscale("log")
    right.set_xlabel("training worlds")
    right.set_ylabel("held-out success / SPL / tail")
    right.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.18), ncol=2)
    fig.tight_layout()
    fig.savefig(out / "ppo.png.tmp", dpi=110, format="png")
    os.replace(out / "ppo.png.tmp", out / "ppo.png")


if __name__ == "__main__":
    main()

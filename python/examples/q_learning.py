#!/usr/bin/env python3
"""An external learner beside the associative memory, through amnav.gym.

Tabular Q-learning over the situation bits (OL, OF, OR, NO, TL, TR: the 64 situations the
memory itself sees) and three bins of the target's bearing |RD|, trained with NumPy alone on training worlds 0..K of the forest family, then evaluated (epsilon-greedy, 5%)
on held-out worlds 1000..1100; beside it, the memory (the `default` preset)
trained on the same worlds by the curriculum `amnav run --train-worlds 0..K --worlds
1000..1100 --frozen`. It writes, under OUT (default docs/agents):

- `q_learning.csv`: success and SPL on the held-out worlds against the decisions of
  experience, for each K, of the Q-learner and of the memory;
- `q_learning.png`: the same as two plots: against experience, and against K.

Usage (from the repository's root, with the package installed; matplotlib for the figure):

    python python/examples/q_learning.py [--quick] [--out DIR]

`--quick` shrinks everything to seconds (the test suite runs it so).
"""

import argparse
import os

import numpy as np

import amnav
import amnav.gym
from amnav.gym import NavVectorEnv
from common import FAMILY, REPO, memory, output_folder, write_csv

EVAL_EPSILON = 0.05


#: Bins of |RD| (radians): the situation bits say on which side the target is, not how far.
RD_BINS = np.array([0.15, 0.6])
STATES = 64 * (len(RD_BINS) + 1)


def state_of(obs: np.ndarray) -> np.ndarray:
    """The situation bits (0..63) and the bin of |RD| as a state index 0..STATES-1."""
    bits = (obs[:, 7:13] > 0).astype(np.int64) @ (1 << np.arange(6))
    return bits + 64 * np.digitize(np.abs(obs[:, 4]), RD_BINS)


def evaluate(q: np.ndarray, held_out, envs: int, max_decisions: int, rng):
    """Episodes of `q`, epsilon-greedy with EVAL_EPSILON (a deterministic policy over aliased
    states loops forever where it is wrong once), in the held-out worlds: success rate and mean
    SPL, one episode per environment."""
    env = NavVectorEnv(envs, world=FAMILY, worlds=held_out, max_decisions=max_decisions,
                       autoreset_mode="disabled", retreat=False)
    obs, _ = env.reset(seed=10_000)
    done = np.zeros(envs, dtype=bool)
    success = np.zeros(envs)
    spl = np.zeros(envs)
    while not done.all():
        actions = np.argmax(q[state_of(obs)], axis=1)
        explore = rng.random(envs) < EVAL_EPSILON
        actions = np.where(explore, rng.integers(0, 4, envs), actions)
        obs, _, terminated, truncated, infos = env.step(actions)
        ended = (terminated | truncated) & ~done
        if ended.any():
            stats = infos["episode_stats"]
            success[ended] = stats["success"][ended]
            spl[ended] = stats["spl"][ended]
            done |= ended
    env.close()
    return success.mean(), spl.mean()


def q_learning(train, budgets, held_out, args, rng):
    """Trains one Q table on `train` worlds; (experience, success, SPL) at each budget."""
    env = NavVectorEnv(args.envs, world=FAMILY, worlds=train, max_decisions=args.max_decisions,
                       retreat=False)
    q = np.zeros((STATES, 4))
    obs, _ = env.reset(seed=0)
    state = state_of(obs)
    fresh = np.zeros(args.envs, dtype=bool)
    experience, points = 0, []
    for budget in budgets:
        while experience < budget:
            greedy = np.argmax(q[state], axis=1)
            explore = rng.random(args.envs) < args.epsilon
            actions = np.where(explore, rng.integers(0, 4, args.envs), greedy)
            obs, rewards, terminated, truncated, _ = env.step(actions)
            nxt = state_of(obs)
            learn = ~fresh
            target = rewards + args.gamma * (~terminated) * q[nxt].max(axis=1)
            s, a = state[learn], actions[learn]
            # One step per (state, action) of the mean TD error over the batch: many robots
            # share a state, and a step per robot would overshoot.
            td, seen = np.zeros_like(q), np.zeros_like(q)
            np.add.at(td, (s, a), target[learn] - q[s, a])
            np.add.at(seen, (s, a), 1.0)
            q += args.alpha * td / np.maximum(seen, 1.0)
            experience += int(learn.sum())
            fresh = terminated | truncated
            state = nxt
        points.append((experience, *evaluate(q, held_out, args.eval_envs, args.max_decisions, rng)))
    env.close()
    return points


def main() -> None:
    parser = argparse.ArgumentParser(description="Q-learning through amnav.gym beside the memory")
    parser.add_argument("--quick", action="store_true", help="seconds, not minutes")
    parser.add_argument("--out", default=str(REPO / "docs" / "agents"))
    args = parser.parse_args()
    # The folder holds the examples' own files (and the page about them), or nothing else.
    out = output_folder(parser, args.out)
    quick = args.quick
    args.envs = 64 if quick else 512
    args.eval_envs = 20 if quick else 200
    args.seeds = 4 if quick else 20
    args.max_decisions = 1500 if quick else 8000
    args.alpha, args.gamma, args.epsilon = 0.1, 0.98, 0.1
    counts = [1, 3] if quick else [1, 3, 10, 30]
    budgets = [2e3, 2e4] if quick else [1e4, 1e5, 1e6, 4e6]
    held_out = (1000, 1010) if quick else (1000, 1100)
    family = amnav.Family.load(FAMILY)
    lengths = {w.index: w.shortest_path() or 0.0 for w in family.worlds(*held_out)}
    rng = np.random.default_rng(0)
    rows = []
    for k in counts:
        train = (0, k)
        for experience, success, spl in q_learning(train, budgets, held_out, args, rng):
            rows.append(("q-learning", k, experience, success, spl))
        experience, success, spl, *_ = memory(train, held_out, args.seeds, args.max_decisions, lengths)
        rows.append(("memory", k, round(experience), success, spl))
        print(f"K={k}: Q-learning {rows[-2][3]:.3f} success after {rows[-2][2]} decisions; "
              f"memory {success:.3f} after {experience:.0f} decisions per memory")
    write_csv(out, "q_learning.csv", ["learner", "training_worlds", "experience_decisions", "success", "spl"],
              [[learner, k, e, f"{s:.4f}", f"{p:.4f}"] for learner, k, e, s, p in rows])
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: wrote the table only")
        return
    fig, (left, right) = plt.subplots(1, 2, figsize=(10, 5.2))
    for k in counts:
        pts = [(e, s) for l, kk, e, s, _ in rows if l == "q-learning" and kk == k]
        left.plot(*zip(*pts), marker="o", label=f"Q-learning, {k} training worlds")
        mem = [(e, s) for l, kk, e, s, _ in rows if l == "memory" and kk == k]
        left.scatter(*zip(*mem), marker="*", s=120, label=f"memory, {k} training worlds")
    left.set_xscale("log")
    left.set_xlabel("decisions of experience (per learner)")
    left.set_ylabel(f"success in held-out worlds {held_out[0]}..{held_out[1]}")
    left.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.18), ncol=2)
    for learner, style in [("q-learning", "o-"), ("memory", "*-")]:
        last = {}
        for l, k, e, s, p in rows:
            if l == learner:
                last[k] = (s, p)
        ks = sorted(last)
        right.plot(ks, [last[k][0] for k in ks], style, label=f"{learner}: success")
        right.plot(ks, [last[k][1] for k in ks], style, alpha=0.5, label=f"{learner}: SPL")
    right.set_xscale("log")
    right.set_xlabel("training worlds")
    right.set_ylabel("held-out success / SPL")
    right.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.18), ncol=2)
    fig.tight_layout()
    fig.savefig(out / "q_learning.png.tmp", dpi=110, format="png")
    os.replace(out / "q_learning.png.tmp", out / "q_learning.png")
    print(f"wrote {out / 'q_learning.csv'} and {out / 'q_learning.png'}")


if __name__ == "__main__":
    main()

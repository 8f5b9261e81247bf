#!/usr/bin/env python3
"""The cost of many worlds, as a user meets it: whole-process wall times of the `amnav` binary.

- `amnav world check FAMILY --worlds 0..10000` for every shipped family: drawing each world,
  proving it solvable and finding its exact shortest path (the best of `--repeat` runs);
- a run over 10,000 forest worlds of one seed each against one forest world with 10,000 seeds,
  one trial of at most 3,000 decisions on the CPU path: decisions per wall second of each, and
  their ratio (1.0 when preparing 10,000 worlds costs nothing beside the robots).

    scripts/bench-worlds.py [--bin target/release/amnav] [--repeat 3]

Compare two builds by giving each one's binary in one sitting: the machine's load moves both.
"""

import argparse
import os
import re
import subprocess
import sys
import tempfile
import time

FAMILIES = ["forest", "dense-forest", "rooms", "mixed"]
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def wall(cmd: list) -> tuple:
    t = time.perf_counter()
    done = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
    seconds = time.perf_counter() - t
    if done.returncode != 0:
        sys.exit(f"bench-worlds: {' '.join(cmd)} failed:\n{done.stderr}")
    return seconds, done.stdout


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--bin", default=os.environ.get("AMNAV_BIN", f"{ROOT}/target/release/amnav"))
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    print(f"amnav world check FAMILY --worlds 0..10000 (best of {args.repeat}), {args.bin}")
    for family in FAMILIES:
        cmd = [args.bin, "world", "check", f"worlds/families/{family}.toml", "--worlds", "0..10000"]
        best = min(wall(cmd)[0] for _ in range(args.repeat))
        print(f"  {family:<13} {best:7.3f} s")
    rates = {}
    with tempfile.TemporaryDirectory() as out:
        for name, worlds, seeds in [("10,000 worlds x 1 seed", "0..10000", "1"),
                                    ("1 world x 10,000 seeds", "0..1", "10000")]:
            cmd = [args.bin, "run", "--world", "worlds/families/forest.toml", "--worlds", worlds,
                   "--seeds", seeds, "--trials", "1", "--set", "max_decisions=3000",
                   "--backend", "cpu", "--out", f"{out}/{worlds}"]
            seconds, stdout = wall(cmd)
            decisions = int(re.search(r"^(\d+) decisions in", stdout, re.M).group(1))
            rates[name] = decisions / seconds
            print(f"  run, {name}: {decisions:,} decisions, wall {seconds:.2f} s, "
                  f"{decisions / seconds / 1e6:.2f} M decisions per wall second")
    many, one = rates.values()
    print(f"  many worlds at {many / one:.2f}x the one-world rate")


if __name__ == "__main__":
    main()

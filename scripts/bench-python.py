#!/usr/bin/env python3
"""The cost of calling amnav from Python: the demo batch (sparse6, the default preset, 1,000
seeds, 3 trials, on the CPU path) run by `amnav run` and by `amnav.run(...).save(...)`, each
five times, alternating. Prints the median wall times and their ratio. The binary is AMNAV_BIN
or target/release/amnav; run with the Python that has the package installed:

    target/python-env/bin/python scripts/bench-python.py
"""

import os
import pathlib
import statistics
import subprocess
import sys
import tempfile
import time

import amnav

REPO = pathlib.Path(__file__).resolve().parents[1]
BINARY = os.environ.get("AMNAV_BIN", str(REPO / "target" / "release" / "amnav"))
ROUNDS = 5


def main() -> None:
    cli, py, engine = [], [], []
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(ROUNDS):
            out = pathlib.Path(tmp) / f"cli{k}"
            started = time.perf_counter()
            subprocess.run(
                [BINARY, "run", "--world", "worlds/sparse6.toml", "--seeds", "1000", "--trials", "3",
                 "--backend", "cpu", "--out", str(out)],
                cwd=REPO, check=True, capture_output=True,
            )
            cli.append(time.perf_counter() - started)
            started = time.perf_counter()
            run = amnav.run(amnav.World.shipped("sparse6"), seeds=1000, trials=3, backend="cpu", progress=False)
            run.records  # the arrays are part of the cost
            run.save(pathlib.Path(tmp) / f"py{k}")
            py.append(time.perf_counter() - started)
            engine.append(run.seconds)
            assert (out / "trials.csv").read_bytes() == (pathlib.Path(tmp) / f"py{k}" / "trials.csv").read_bytes()
    a, b = statistics.median(cli), statistics.median(py)
    print(f"amnav bench (python): the demo batch, {ROUNDS} rounds, {os.cpu_count()} cores, {run.decisions} decisions")
    print(f"  amnav run (process, run + write):      median {a:.3f} s  (all: {', '.join(f'{t:.3f}' for t in cli)})")
    print(f"  amnav.run + .records + .save (Python): median {b:.3f} s  (all: {', '.join(f'{t:.3f}' for t in py)})")
    print(f"  the engine alone, in Python:           median {statistics.median(engine):.3f} s")
    print(f"  Python / CLI: {b / a:.3f}  ({(b / a - 1) * 100:+.1f}%)")
    sys.exit(0)


if __name__ == "__main__":
    main()

"""What the examples beside the memory share: the forest family they train and test in, the
memory trained by the curriculum on the same worlds, the tail of a success table, and the
output folder they write together."""

import csv
import os
import pathlib
import subprocess
import tempfile

import numpy as np

REPO = pathlib.Path(__file__).resolve().parents[2]
FAMILY = str(REPO / "worlds" / "families" / "forest.toml")
BINARY = os.environ.get("AMNAV_BIN", str(REPO / "target" / "release" / "amnav"))
#: What the examples write, and the page beside them in docs/agents.
OWN_FILES = {"q_learning.csv", "q_learning.png", "ppo.csv", "ppo.png", "README.md"}
#: The worst share of held-out worlds whose success is the tail.
TAIL = 0.1


def output_folder(parser, path: str) -> pathlib.Path:
    """The folder an example writes: one holding the examples' own files or nothing else."""
    out = pathlib.Path(path)
    foreign = sorted(p.name for p in out.iterdir() if p.name not in OWN_FILES) if out.is_dir() else []
    if foreign:
        parser.exit(2, f"{parser.prog}: --out {out} holds files this example did not write ({', '.join(foreign)}); give another folder\n")
    out.mkdir(parents=True, exist_ok=True)
    return out


def tail(worlds: np.ndarray, success: np.ndarray) -> float:
    """Success on the worst TAIL of the worlds seen: each world's success rate over its
    episodes, the lowest of them (at least one world) averaged."""
    seen = np.unique(worlds)
    rates = np.sort([success[worlds == w].mean() for w in seen])
    return float(rates[: max(1, int(round(TAIL * len(seen))))].mean())


def memory(train, held_out, seeds: int, max_decisions: int, lengths):
    """The memory trained by the curriculum: (decisions of experience per memory, success,
    SPL, tail) in the held-out worlds, each world met once by each of `seeds` memories, and
    its success in its training trials."""
    with tempfile.TemporaryDirectory() as tmp:
        out = pathlib.Path(tmp) / "curriculum"
        subprocess.run(
            [BINARY, "run", "--world", FAMILY, "--train-worlds", f"{train[0]}..{train[1]}",
             "--worlds", f"{held_out[0]}..{held_out[1]}", "--frozen", "--seeds", str(seeds),
             "--set", f"max_decisions={max_decisions}", "--backend", "cpu", "--out", str(out)],
            check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        )
        with open(out / "trials.csv", newline="") as f:
            rows = list(csv.DictReader(f))
    training = [r for r in rows if r["phase"] == "train"]
    trained = sum(int(r["decisions"]) for r in training) / seeds
    training_success = float(np.mean([r["outcome"] == "reached" for r in training]))
    held = [r for r in rows if r["phase"] != "train"]
    reached = np.array([r["outcome"] == "reached" for r in held], dtype=np.float64)
    spl = [lengths[int(r["world"])] / max(lengths[int(r["world"])], float(r["path_length_m"])) if ok else 0.0
           for r, ok in zip(held, reached)]
    worlds = np.array([int(r["world"]) for r in held])
    return trained, float(reached.mean()), float(np.mean(spl)), tail(worlds, reached), training_success


def write_csv(out: pathlib.Path, name: str, header, rows) -> None:
    """A table, whole or not at all: written beside, then renamed."""
    part = out / (name + ".tmp")
    with open(part, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        w.writerows(rows)
    os.replace(part, out / name)

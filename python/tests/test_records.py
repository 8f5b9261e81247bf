"""`amnav.run` against `amnav run`: the same batch gives the same trials.csv, value for value
and byte for byte, on every thread count and backend; the arrays are the engine's buffers."""

import filecmp
import json

import numpy as np
import pandas as pd
import pytest

import amnav

BATCH = dict(seeds=60, trials=2, backend="cpu", progress=False)

RECORD_DTYPES = {
    "world": "int64",
    "instance": "int64",
    "seed": "int64",
    "trial": "int64",
    "outcome": "<U7",
    "decisions": "int64",
    "obstacle_punishments": "int64",
    "target_punishments": "int64",
    "stall_punishments": "int64",
    "rewards": "int64",
    "collisions": "int64",
    "retreats": "int64",
    "path_length_m": "float64",
    "final_distance_m": "float64",
    "first_punishment_decision": "float64",
    "memory_code": "uint32",
}


@pytest.fixture(scope="module")
def sparse6():
    return amnav.run(amnav.World.shipped("sparse6"), trace=2, **BATCH)


def assert_same(a, b):
    assert list(a) == list(b)
    for key in a:
        assert a[key].dtype == b[key].dtype, key
        assert np.array_equal(a[key], b[key], equal_nan=a[key].dtype.kind == "f"), key


def test_records_equal_the_clis_trials_csv(sparse6, cli, tmp_path):
    cli("run", "--world", "worlds/sparse6.toml", "--seeds", 60, "--trials", 2, "--backend", "cpu",
        "--trace", 2, "--out", tmp_path / "cli")
    theirs = pd.read_csv(tmp_path / "cli" / "trials.csv")
    mine = sparse6.to_pandas()
    assert list(mine.columns) == list(theirs.columns)
    assert len(mine) == 120
    for column in theirs.columns:
        if theirs[column].dtype.kind == "O":
            assert list(mine[column]) == list(theirs[column]), column
        else:
            assert np.array_equal(mine[column].to_numpy(), theirs[column].to_numpy(), equal_nan=True), column
    # The same folder, byte for byte, but for the timings and the world's source.
    sparse6.save(tmp_path / "py")
    for name in ["trials.csv", "world.toml", "traces/instance_000000.csv", "traces/instance_000001.csv"]:
        assert filecmp.cmp(tmp_path / "cli" / name, tmp_path / "py" / name, shallow=False), name
    a = json.loads((tmp_path / "cli" / "summary.json").read_text())
    b = json.loads((tmp_path / "py" / "summary.json").read_text())
    assert a["trials"] == b["trials"] == sparse6.summary["trials"]
    assert a["parameters"] == b["parameters"]
    assert a["decisions"] == b["decisions"] == sparse6.decisions


def test_dtypes(sparse6):
    assert {k: v.dtype for k, v in sparse6.records.items()} == {k: np.dtype(t) for k, t in RECORD_DTYPES.items()}
    assert set(sparse6.records["outcome"]) <= {"reached", "timeout"}
    assert np.array_equal(sparse6.records["trial"][:4], [1, 2, 1, 2])
    trace = sparse6.traces[0]
    assert sorted(sparse6.traces) == [0, 1]
    assert trace["decision"].dtype == np.int64 and trace["x_m"].dtype == np.float64
    # The situation each action was recalled for: bit 0 (the bias) always set.
    assert trace["situation"].dtype == np.int64 and np.all(trace["situation"] & 1 == 1)
    assert trace["trial"].max() == 2
    # The trace of trial 1 has as many decisions as the record says.
    first = sparse6.records["decisions"][0]
    assert (trace["trial"] == 1).sum() == first


def test_records_do_not_copy(sparse6):
    for key, array in sparse6.records.items():
        assert not array.flags.owndata, key
        base = array.base
        while isinstance(base, np.ndarray):  # the text column is a view of its code points
            base = base.base
        assert type(base).__name__ == "PySliceContainer", key
    # The same arrays each time: built once.
    assert sparse6.records["decisions"] is sparse6.records["decisions"]


def test_seeds_as_a_sequence(sparse6):
    picked = amnav.run("sparse6", **{**BATCH, "seeds": [5, 7, 11]})
    assert list(picked.records["seed"]) == [5, 5, 7, 7, 11, 11]
    rows = sparse6.records["seed"]
    for key in ["decisions", "memory_code", "path_length_m"]:
        expected = np.concatenate([sparse6.records[key][rows == s] for s in [5, 7, 11]])
        assert np.array_equal(picked.records[key], expected), key


def test_determinism_across_threads(sparse6):
    for threads in [1, 2, 3]:
        again = amnav.run(amnav.World.shipped("sparse6"), trace=2, threads=threads, **BATCH)
        assert again.backend == {"name": "cpu", "threads": threads}
        assert_same(again.records, sparse6.records)
        for i in sparse6.traces:
            assert_same(again.traces[i], sparse6.traces[i])


def test_determinism_across_backends(sparse6, gpu):
    on_gpu = amnav.run(amnav.World.shipped("sparse6"), trace=2, **{**BATCH, "backend": "gpu"})
    assert on_gpu.backend["adapter"] == gpu["adapter"]
    assert_same(on_gpu.records, sparse6.records)
    for i in sparse6.traces:
        assert_same(on_gpu.traces[i], sparse6.traces[i])


def test_parameters_and_presets_as_the_cli_sets_them(cli, tmp_path):
    run = amnav.run("dense12", preset="paper", seeds=20, trials=1, backend="cpu", progress=False,
                    max_decisions=4000, punish_distance=0.1, obstacle_priority=False)
    cli("run", "--world", "worlds/dense12.toml", "--preset", "paper", "--seeds", 20, "--trials", 1,
        "--backend", "cpu", "--set", "max_decisions=4000", "--set", "punish_distance=0.1",
        "--set", "obstacle_priority=false",
        "--out", tmp_path / "cli")
    run.save(tmp_path / "py")
    assert filecmp.cmp(tmp_path / "cli" / "trials.csv", tmp_path / "py" / "trials.csv", shallow=False)
    assert run.summary["parameters"]["max_decisions"] == 4000
    assert run.records["decisions"].max() <= 4000


def test_family_worlds(cli, repo, tmp_path, monkeypatch):
    # The world files name the family's file as it was given: the same path as the CLI's.
    monkeypatch.chdir(repo)
    family = amnav.Family.load("worlds/families/forest.toml")
    worlds = family.worlds(3, 6)
    assert [w.index for w in worlds] == [3, 4, 5]
    assert family.world(4).text == worlds[1].text
    run = amnav.run(worlds, seeds=8, trials=1, backend="cpu", progress=False)
    assert list(np.unique(run.records["world"])) == [3, 4, 5]
    cli("run", "--world", "worlds/families/forest.toml", "--worlds", "3..6", "--seeds", 8, "--trials", 1,
        "--backend", "cpu", "--out", tmp_path / "cli")
    run.save(tmp_path / "py")
    for name in ["trials.csv", "family.toml", "world.toml"]:
        assert filecmp.cmp(tmp_path / "cli" / name, tmp_path / "py" / name, shallow=False), name


def test_a_rendered_folder_equals_the_clis_byte_for_byte(cli, tmp_path):
    # The same pictures at the same default size: every file but the timings in summary.json.
    assert amnav.DEFAULT_IMAGE_SIZE == 1600
    run = amnav.run("sparse6", seeds=12, trials=2, backend="cpu", progress=False, render=True,
                    max_decisions=3000)
    run.save(tmp_path / "py")
    cli("run", "--world", "sparse6", "--seeds", 12, "--trials", 2, "--backend", "cpu", "--render",
        "--set", "max_decisions=3000", "--out", tmp_path / "cli")
    files = sorted(p.relative_to(tmp_path / "cli") for p in (tmp_path / "cli").rglob("*") if p.is_file())
    assert sorted(p.relative_to(tmp_path / "py") for p in (tmp_path / "py").rglob("*") if p.is_file()) == files
    pictures = [f for f in files if f.suffix == ".png"]
    assert len(pictures) >= 5, pictures
    for name in files:
        if name.name in ("summary.json", "manifest.json", ".amnav.lock"):
            continue
        assert filecmp.cmp(tmp_path / "cli" / name, tmp_path / "py" / name, shallow=False), name
    a = json.loads((tmp_path / "cli" / "summary.json").read_text())
    b = json.loads((tmp_path / "py" / "summary.json").read_text())
    for timing in ("seconds", "decisions_per_second"):
        a.pop(timing), b.pop(timing)
    assert a == b


def test_a_curriculum_from_python_equals_the_clis(cli, repo, tmp_path, monkeypatch):
    # The family is named by the same path, so that its folder's files are the same bytes.
    monkeypatch.chdir(repo)
    done = amnav.curriculum("worlds/families/forest.toml", train_worlds=range(0, 4), worlds=(10, 13),
                            seeds=6, trials=2, backend="cpu", progress=False, max_decisions=3000)
    done.save(tmp_path / "py")
    cli("run", "--world", "worlds/families/forest.toml", "--train-worlds", "0..4", "--worlds", "10..13",
        "--seeds", 6, "--trials", 2, "--backend", "cpu", "--set", "max_decisions=3000", "--out", tmp_path / "cli")
    for name in ["trials.csv", "family.toml"]:
        assert filecmp.cmp(tmp_path / "cli" / name, tmp_path / "py" / name, shallow=False), name
    a = json.loads((tmp_path / "cli" / "manifest.json").read_text())
    b = json.loads((tmp_path / "py" / "manifest.json").read_text())
    assert a["definition"] == b["definition"]
    # Its table is the command line's, between the header line and the timing line.
    printed = cli("run", "--world", "worlds/families/forest.toml", "--train-worlds", "0..4", "--worlds",
                  "10..13", "--seeds", 6, "--trials", 2, "--backend", "cpu", "--set", "max_decisions=3000",
                  "--out", tmp_path / "cli").stdout.splitlines()
    assert done.table.splitlines() == printed[1:-1]
    assert (tmp_path / "py" / "trials.csv").read_text().count("\neval,") == 3 * 6 * 2


def test_records_of_robots_and_of_a_family_equal_their_trials_csv(tmp_path):
    # The records are made from the engine's records directly, not from the file's text: the
    # same columns and values as the trials.csv the run saves, with a robot's columns, and
    # with a family's world indices.
    for name, run in [
        ("robots", amnav.run("crossing", robots=4, seeds=6, trials=2, backend="cpu", progress=False)),
        ("family", amnav.run("forest", worlds=(3, 9), seeds=2, trials=1, backend="cpu", progress=False)),
    ]:
        run.save(tmp_path / name)
        theirs = pd.read_csv(tmp_path / name / "trials.csv")
        mine = run.to_pandas()
        assert list(mine.columns) == list(theirs.columns), name
        for column in theirs.columns:
            if theirs[column].dtype.kind == "O":
                assert list(mine[column]) == list(theirs[column]), (name, column)
            else:
                assert np.array_equal(mine[column].to_numpy(), theirs[column].to_numpy(), equal_nan=True), (name, column)
    assert list(np.unique(run.records["world"])) == [3, 4, 5, 6, 7, 8]

"""Sweeps on a cluster. The guide's Slurm job array, taken from docs/cluster.md, runs on a live
one-node Slurm (scripts/slurm-local) with one task killed and requeued; `amnav.sweep` runs on
a process pool, a Dask cluster and submitit on that Slurm. Each gives the bytes of one
machine's sweep.

Without Slurm the Slurm tests skip, saying why; AMNAV_REQUIRE_SLURM=1 (as in CI) makes them
fail instead."""

import concurrent.futures
import multiprocessing
import os
import pathlib
import re
import shutil
import subprocess
import time

import pytest

import amnav

REPO = pathlib.Path(__file__).resolve().parents[2]
BINARY = pathlib.Path(os.environ.get("AMNAV_BIN", REPO / "target" / "release" / "amnav")).resolve()
OUTPUTS = ("cells.csv", "trials.csv")

#: A small sweep for the executors: 4 cells of 24 seeds, 2 trials.
SMALL = dict(world="sparse6", grid={"eta": [0.1, 0.2], "sensor_range": [0.2, 0.4]}, seeds=24, trials=2)


#: The page the scripts are taken from.
PAGE = REPO / "docs" / "cluster.md"


def page_block(language: str, needle: str) -> str:
    """The one ```language block of docs/cluster.md that holds `needle`."""
    text = PAGE.read_text()
    blocks = [b for b in re.findall(rf"```{language}\n(.*?)```", text, re.S) if needle in b]
    assert len(blocks) == 1, f"{PAGE} has {len(blocks)} {language} blocks with {needle!r}"
    return blocks[0]


def same_bytes(a: pathlib.Path, b: pathlib.Path) -> None:
    for name in OUTPUTS:
        assert (a / name).read_bytes() == (b / name).read_bytes(), f"{a / name} differs from {b / name}"


def slurm_state(job: str) -> str:
    return subprocess.run(
        ["squeue", "-h", "-t", "all", "-j", job, "-o", "%T"], capture_output=True, text=True, check=True
    ).stdout.strip()


def submitted(output: str) -> str:
    found = re.search(r"(\d+)\s*$", output.strip())
    assert found, f"sbatch printed no job id: {output!r}"
    return found.group(1)


def test_job_array_on_slurm_with_a_task_killed_and_requeued(slurm, tmp_path, capsys):
    work = tmp_path / "work"
    (work / "sweeps").mkdir(parents=True)
    shutil.copy(REPO / "sweeps" / "sensitivity.toml", work / "sweeps")
    # The one-machine sweep, by the script's command line without --shard.
    one = subprocess.run(
        [str(BINARY), "sweep", "sweeps/sensitivity.toml", "--out", "one-machine"],
        cwd=work, capture_output=True, text=True,
    )
    assert one.returncode == 0, one.stderr

    # `amnav` on the jobs' PATH is the release binary; task 1's first run holds once its part
    # is recorded, for the test to kill it there (amnav's test hook).
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    wrapper = bin_dir / "amnav"
    wrapper.write_text(
        "#!/bin/sh\n"
        f'if [ "$SLURM_ARRAY_TASK_ID" = 1 ] && mkdir "{tmp_path}/held" 2>/dev/null; then\n'
        "    export AMNAV_TEST_HOLD=part:1\n"
        "fi\n"
        f'exec "{BINARY}" "$@"\n'
    )
    wrapper.chmod(0o755)
    env = dict(os.environ, PATH=f"{bin_dir}:{os.environ['PATH']}")

    script = work / "sweep-array.sh"
    script.write_text(page_block("bash", "#SBATCH --array"))
    # The script asks for 8 cores a task; this node has fewer, and the command line wins.
    array = subprocess.run(
        ["sbatch", "--parsable", "--cpus-per-task=1", str(script)],
        cwd=work, env=env, capture_output=True, text=True, check=True,
    ).stdout.strip().split(";")[0]
    merge_command = page_block("bash", "sbatch --dependency=afterok").replace("<array job id>", array)
    merge = submitted(
        subprocess.run(["bash", "-c", merge_command], cwd=work, env=env, capture_output=True, text=True,
                       check=True).stdout
    )

    log = []

    def snapshot(when: str) -> None:
        table = subprocess.run(
            ["squeue", "-t", "all", "-j", f"{array},{merge}", "-o", "%.10i %.8j %.10T %R"],
            capture_output=True, text=True, check=True,
        ).stdout
        if not log or log[-1][1] != table:
            log.append((when, table))

    task1 = work / f"slurm-{array}_1.out"
    started = time.monotonic()

    def wait(what, done, limit=600):
        while not done():
            snapshot(f"{time.monotonic() - started:5.1f} s")
            assert time.monotonic() - started < limit, f"{what} within {limit} s:\n" + "\n".join(t for _, t in log)
            time.sleep(0.5)

    wait("task 1 holds", lambda: task1.exists() and "holding at part 1" in task1.read_text())
    assert slurm_state(merge) == "PENDING"
    # Requeued while it runs: Slurm kills it and queues it again; its shard resumes.
    subprocess.run(["scontrol", "requeue", f"{array}_1"], check=True)
    wait("task 1 requeued", lambda: slurm_state(f"{array}_1") == "PENDING")
    subprocess.run(["scontrol", "update", f"jobid={array}_1", "StartTime=now"], check=True)
    wait("the merge", lambda: slurm_state(merge) in ("COMPLETED", "FAILED", "CANCELLED", "TIMEOUT"))
    snapshot(f"{time.monotonic() - started:5.1f} s")
    with capsys.disabled():
        print(f"\nsqueue for the array {array} and the merge {merge}:")
        for when, table in log:
            print(f"-- at {when}\n{table}", end="")
    assert slurm_state(merge) == "COMPLETED", (work / f"slurm-{merge}.out").read_text()
    tasks = [slurm_state(f"{array}_{i}") for i in range(4)]
    assert tasks == ["COMPLETED"] * 4, tasks
    # The requeued task found its cells recorded and only assembled them.
    resumed = task1.read_text()
    assert "0 parts, 0 GPU dispatches, 4 cells done before" in resumed, resumed
    same_bytes(work / "sweeps-out" / "sensitivity", work / "one-machine")


def test_kubernetes_job_runs_the_slurm_command():
    yaml = pytest.importorskip("yaml")
    job = yaml.safe_load(page_block("yaml", "kind: Job"))
    assert (job["apiVersion"], job["kind"]) == ("batch/v1", "Job")
    spec = job["spec"]
    assert spec["completionMode"] == "Indexed"
    assert spec["completions"] == spec["parallelism"] == 4
    pod = spec["template"]["spec"]
    assert pod["restartPolicy"] in ("Never", "OnFailure")
    [container] = pod["containers"]
    assert container["command"] == ["sh", "-c"]
    [command] = container["args"]
    mounts = {m["name"]: m["mountPath"] for m in container["volumeMounts"]}
    assert container["workingDir"] == mounts["data"] == "/data"
    assert [v["name"] for v in pod["volumes"]] == ["data"]
    # The Slurm array's command, with Kubernetes' index for Slurm's (and no core count).
    slurm_command = page_block("bash", "#SBATCH --array").split("\n#SBATCH --cpus-per-task=8\n")[1]
    slurm_command = " ".join(slurm_command.replace("\\\n", " ").split())
    slurm_command = slurm_command.replace(' --threads "${SLURM_CPUS_PER_TASK}"', "")
    assert command == slurm_command.replace("SLURM_ARRAY_TASK_ID", "JOB_COMPLETION_INDEX")
    merge = re.search(r"'(amnav merge [^']*)'", page_block("bash", "sbatch --dependency=afterok")).group(1)
    text = PAGE.read_text()
    assert f"and once it completes, `{merge}` in `/data`" in text


@pytest.fixture(scope="module")
def small_one_machine(tmp_path_factory):
    """The small sweep on one machine."""
    out = tmp_path_factory.mktemp("one-machine")
    result = amnav.sweep(out=out, progress=False, **SMALL)
    assert result.finished and result.cells == 4
    return out


def spawned_pool(workers: int = 2) -> concurrent.futures.ProcessPoolExecutor:
    return concurrent.futures.ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"))


def test_sweep_on_a_process_pool(small_one_machine, tmp_path):
    with spawned_pool() as pool:
        result = amnav.sweep(out=tmp_path / "pool", executor=pool, **SMALL)
    assert (result.finished, result.cells, result.skipped) == (True, 4, 0)
    assert sorted(p.name for p in (tmp_path / "pool").glob("shard-*")) == [f"shard-{i}-of-4" for i in range(4)]
    same_bytes(tmp_path / "pool", small_one_machine)
    assert list(result.to_pandas()["eta"]) == [0.1] * 4 + [0.2] * 4
    # Again: every part resumes finished, and the merge writes the same bytes.
    with spawned_pool() as pool:
        again = amnav.sweep(out=tmp_path / "pool", executor=pool, parts=4, **SMALL)
    assert (again.skipped, again.decisions) == (4, 0)
    same_bytes(tmp_path / "pool", small_one_machine)


def test_an_executors_parts_carry_every_option(tmp_path):
    # robots= is an axis of the cells: each part runs it, as the one-machine sweep does.
    robots = dict(world="sparse6", grid={"eta": [0.1, 0.2]}, seeds=4, trials=1, robots=2)
    one = amnav.sweep(out=tmp_path / "one", progress=False, **robots)
    with concurrent.futures.ThreadPoolExecutor(2) as pool:
        parts = amnav.sweep(out=tmp_path / "parts", executor=pool, **robots)
    assert (parts.finished, parts.cells) == (True, 2)
    same_bytes(tmp_path / "parts", tmp_path / "one")
    assert set(one.to_pandas()["robots"]) == {2}


def test_sweep_on_a_dask_cluster(small_one_machine, tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            result = amnav.sweep(out=tmp_path / "dask", executor=client.get_executor(), parts=3, **SMALL)
    assert (result.finished, result.cells) == (True, 4)
    same_bytes(tmp_path / "dask", small_one_machine)


def test_sweep_with_submitit_on_slurm(slurm, small_one_machine, tmp_path):
    submitit = pytest.importorskip("submitit")
    executor = submitit.SlurmExecutor(folder=tmp_path / "submitit")
    executor.update_parameters(partition="amnav", cpus_per_task=1, time=10)
    result = amnav.sweep(out=tmp_path / "slurm", executor=executor, **SMALL)
    assert (result.finished, result.cells) == (True, 4)
    same_bytes(tmp_path / "slurm", small_one_machine)


def _raises(task, part, parts):
    raise OSError(f"the disk of part {part} is gone")


def _dies(task, part, parts):
    os._exit(9)


class FailingPart:
    """Submits `failure` instead of part `part`, everything else to `inner`."""

    def __init__(self, inner, part, failure):
        self.inner, self.part, self.failure = inner, part, failure

    def submit(self, fn, task, part, parts):
        return self.inner.submit(self.failure if part == self.part else fn, task, part, parts)


@pytest.mark.parametrize("failure", [_raises, _dies], ids=["raises", "dies"])
def test_a_failed_part_names_itself_and_a_rerun_finishes(failure, small_one_machine, tmp_path):
    out = tmp_path / "failing"
    with spawned_pool(1) as pool:
        with pytest.raises(amnav.SweepPartError) as raised:
            amnav.sweep(out=out, executor=FailingPart(pool, 2, failure), **SMALL)
    error = raised.value
    assert (error.part, error.parts) == (2, 4)
    assert f"sweep into {out}: part 2 of 4 (shard 2/4) failed" in str(error)
    if failure is _raises:
        assert error.failed == [2]
        assert "OSError: the disk of part 2 is gone" in str(error)
        assert isinstance(error.__cause__, OSError)
    else:
        # The pool is broken: the parts that had not ended fail with it.
        assert error.failed[0] == 2 and "BrokenProcessPool" in str(error)
    assert not (out / "cells.csv").exists()
    with spawned_pool() as pool:
        result = amnav.sweep(out=out, executor=pool, **SMALL)
    assert result.finished and result.skipped == 4 - len(error.failed)
    same_bytes(out, small_one_machine)


def test_executor_arguments_are_checked(tmp_path):
    with pytest.raises(ValueError, match="shard=: not with executor="):
        amnav.sweep(out=tmp_path / "x", executor=concurrent.futures.ThreadPoolExecutor(1), shard="0/2", **SMALL)
    with pytest.raises(ValueError, match="parts=: 0 is not a whole number of at least 1"):
        amnav.sweep(out=tmp_path / "x", executor=concurrent.futures.ThreadPoolExecutor(1), parts=0, **SMALL)
    with pytest.raises(ValueError, match="parts=: only with executor="):
        amnav.sweep(out=tmp_path / "x", parts=2, **SMALL)
    assert not (tmp_path / "x").exists()

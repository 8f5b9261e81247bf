"""The second hostile probe, from Python: its bugs N3 (a stream as a world), N4 (forked
children) and N5 (two identical sweeps at once), its weak spots of the Gymnasium env, the
Python API and the executors, the kill-and-resume harness over the executor path, and
scripts/slurm-local's stop. Each test reproduces what the probe found and fails without its
fix."""

import concurrent.futures
import json
import multiprocessing
import os
import pathlib
import pickle
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import amnav
import amnav.gym as gym

REPO = pathlib.Path(__file__).resolve().parents[2]
LIMIT = "more than the 1048576 bytes an input file may hold"
#: A small sweep: 4 cells of 24 seeds, 2 trials (as test_cluster's).
SMALL = dict(world="sparse6", grid={"eta": [0.1, 0.2], "sensor_range": [0.2, 0.4]}, seeds=24, trials=2)


def python(code: str, timeout: float = 120) -> subprocess.CompletedProcess:
    """`code` in a fresh interpreter (the package as installed), killed past `timeout`."""
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=timeout, cwd=REPO)


def same_bytes(a: pathlib.Path, b: pathlib.Path) -> None:
    for name in ("cells.csv", "trials.csv"):
        assert (a / name).read_bytes() == (b / name).read_bytes(), name


# -- N3: a stream is read to the limit, and never blocks ------------------------------------


@pytest.mark.parametrize("stream", ["/dev/zero", "/dev/urandom"])
def test_n3_a_device_as_a_world_is_refused_at_the_limit(stream):
    started = time.monotonic()
    with pytest.raises(ValueError, match=LIMIT):
        gym.NavVectorEnv(2, world=stream)
    with pytest.raises(ValueError, match=LIMIT):
        amnav.World.load(stream)
    assert time.monotonic() - started < 10


def test_n3_a_fifo_nobody_writes_to_is_empty_and_a_silent_one_stops_on_ctrl_c(tmp_path, ctrl_c):
    fifo = tmp_path / "world.toml"
    os.mkfifo(fifo)
    with pytest.raises(ValueError, match="the stream held nothing"):
        amnav.World.load(fifo)
    # A writer that never writes: the load waits for it, and Ctrl-C ends the wait.
    writer = os.open(fifo, os.O_RDWR)
    started = time.monotonic()
    try:
        with ctrl_c(0.5), pytest.raises(KeyboardInterrupt):
            gym.NavVectorEnv(2, world=str(fifo))
    finally:
        os.close(writer)
    assert time.monotonic() - started < 5


# -- N4: a forked child works ---------------------------------------------------------------

FORK_AFTER_ENV = """
import multiprocessing as mp, amnav.gym as g
e = g.NavVectorEnv(1, world='sparse6')
def child():
    envs = g.NavVectorEnv(2, world='dense12')
    envs.reset(seed=1)
    envs.step([0, 1])
p = mp.get_context('fork').Process(target=child)
p.start(); p.join(30)
print(p.is_alive(), p.exitcode)
"""

FORK_AFTER_SWEEP = """
import multiprocessing as mp, sys, amnav, amnav.gym as g
small = dict(world='sparse6', grid={'eta': [0.1, 0.2]}, seeds=8, trials=1)
amnav.sweep(out=sys.argv[1] + '/parent', progress=False, **small)
def child():
    g.NavVectorEnv(2, world='dense12').reset(seed=0)
    amnav.sweep(out=sys.argv[1] + '/child', progress=False, **small)
p = mp.get_context('fork').Process(target=child)
p.start(); p.join(60)
print(p.is_alive(), p.exitcode)
"""


def test_n4_a_forked_child_builds_envs_after_its_parents_env():
    done = python(FORK_AFTER_ENV)
    assert done.stdout.split() == ["False", "0"], done.stderr


def test_n4_a_forked_child_sweeps_after_its_parents_sweep(tmp_path):
    done = subprocess.run(
        [sys.executable, "-c", FORK_AFTER_SWEEP.replace("sys.argv[1]", repr(str(tmp_path)))],
        capture_output=True, text=True, timeout=180, cwd=REPO,
    )
    assert done.stdout.split() == ["False", "0"], done.stderr
    same_bytes(tmp_path / "child", tmp_path / "parent")


def test_n4_an_env_made_before_a_fork_is_refused_in_the_child():
    code = """
import multiprocessing as mp, amnav.gym as g
e = g.NavVectorEnv(2, world='sparse6')
def child():
    try:
        e.reset(seed=0)
    except RuntimeError as error:
        print(error)
p = mp.get_context('fork').Process(target=child)
p.start(); p.join(30)
"""
    done = python(code)
    assert "the environment was made in another process" in done.stdout, done.stderr


def test_n4_a_fork_pool_runs_a_sweep(tmp_path):
    code = f"""
import concurrent.futures as cf, multiprocessing as mp, amnav
small = dict(world='sparse6', grid={{'eta': [0.1, 0.2]}}, seeds=8, trials=1)
one = amnav.sweep(out={str(tmp_path / 'one')!r}, progress=False, **small)
with cf.ProcessPoolExecutor(2, mp_context=mp.get_context('fork')) as pool:
    many = amnav.sweep(out={str(tmp_path / 'pool')!r}, executor=pool, **small)
print(many.finished)
"""
    done = python(code, timeout=180)
    assert done.stdout.split() == ["True"], done.stderr
    same_bytes(tmp_path / "pool", tmp_path / "one")


# -- N5: two identical sweeps at once ------------------------------------------------------


def _sweep_again(out: str, rounds: int) -> list:
    """`rounds` identical sweeps into `out`, each read back: the cells' eta column."""
    return [list(amnav.sweep(out=out, progress=False, **SMALL).to_pandas()["eta"]) for _ in range(rounds)]


def test_n5_identical_sweeps_racing_each_read_the_folder_they_left(tmp_path):
    out = str(tmp_path / "r6")
    first = _sweep_again(out, 1)[0]
    with concurrent.futures.ProcessPoolExecutor(3, mp_context=multiprocessing.get_context("spawn")) as pool:
        results = list(pool.map(_sweep_again, [out] * 3, [8] * 3))
    assert all(r == first for each in results for r in each)
    assert len(first) == 8


# -- the Gymnasium env's weak spots ----------------------------------------------------------


def test_disabled_autoreset_refuses_to_step_past_an_episodes_end():
    envs = gym.NavVectorEnv(2, world="sparse6", autoreset_mode="disabled", max_decisions=3)
    envs.reset(seed=0)
    for _ in range(3):
        _, _, terminated, truncated, _ = envs.step(np.zeros(2, dtype=np.int64))
    assert (terminated | truncated).all()
    with pytest.raises(RuntimeError, match="environment 0's episode has ended: with autoreset_mode='disabled', reset it"):
        envs.step(np.zeros(2, dtype=np.int64))
    envs.reset(options={"reset_mask": np.array([True, False])})
    with pytest.raises(RuntimeError, match="environment 1's episode has ended"):
        envs.step(np.zeros(2, dtype=np.int64))
    envs.reset()
    envs.step(np.zeros(2, dtype=np.int64))


@pytest.mark.parametrize(
    "seed, error, words",
    [
        (True, TypeError, "seed: True is neither a seed nor a sequence of 4 seeds"),
        (1.5, TypeError, "seed: 1.5 is neither a seed nor a sequence of 4 seeds"),
        ([1, None, 3, 4], TypeError, r"seed\[1\]: None is not a seed"),
        ("3", TypeError, "seed: '3' is neither a seed nor a sequence of 4 seeds"),
        (-1, ValueError, "seed: -1 is not a seed"),
        (2**32 - 2, ValueError, "seed: 4294967294 \\+ 3 passes the last seed"),
        ([1, 2], ValueError, "seed: 2 seeds for 4 environments"),
    ],
)
def test_reset_refuses_a_bad_seed_naming_the_keyword(seed, error, words):
    envs = gym.NavVectorEnv(4, world="sparse6")
    with pytest.raises(error, match=words):
        envs.reset(seed=seed)


@pytest.mark.parametrize(
    "keywords, error, words",
    [
        (dict(reward_weights=[1, 2]), TypeError, r"reward_weights: a dict of weights by name was expected, not \[1, 2\]"),
        (dict(reward_weights={"reward": "abc"}), TypeError, r"reward_weights\['reward'\]: 'abc' is not a number"),
        (dict(reward_weights={"reward": float("nan")}), ValueError, r"reward_weights\['reward'\]: nan is not a finite weight"),
        (dict(reward_weights={"stall": float("inf")}), ValueError, r"reward_weights\['stall'\]: inf is not a finite weight"),
        (dict(reward_weights={"reached": 1e300}), ValueError, r"reward_weights\['reached'\]: 1e\+300 is not a finite weight of at most 1e\+06"),
        (dict(reward_weights={"reached": 10**400}), ValueError, r"reward_weights\['reached'\]: 1000+ is not a finite weight of at most 1e\+06"),
        (dict(threads=-1), ValueError, "threads: must be a whole number of at least 1, not -1"),
        (dict(threads=2.5), ValueError, "threads: must be a whole number of at least 1, not 2.5"),
        (dict(world=None), TypeError, "world: a World, a world file, a shipped name or a family was expected, not None"),
        (dict(gpu_api=None), TypeError, "gpu_api: a name was expected, not None"),
        (dict(backend=3), TypeError, "backend: a name was expected, not 3"),
    ],
)
def test_env_arguments_are_refused_naming_the_keyword(keywords, error, words):
    with pytest.raises(error, match=words):
        gym.NavVectorEnv(2, **{"world": "sparse6", **keywords})


def test_actions_are_named_as_given():
    envs = gym.NavVectorEnv(2, world="sparse6")
    envs.reset(seed=0)
    with pytest.raises(ValueError, match=r"actions\[1\] is 18446744073709551615, not one of the actions"):
        envs.step(np.array([0, 2**64 - 1], dtype=np.uint64))
    env = gym.NavEnv(world="sparse6")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action: 7 is not one of the actions 0, 1, 2, 3"):
        env.step(7)
    with pytest.raises(ValueError, match=r"action: one of the actions 0, 1, 2, 3 was expected, not \[0, 1\]"):
        env.step([0, 1])


@pytest.mark.parametrize("api, words", [("metal", "Metal is macOS's"), ("dx12", "Direct3D 12 is Windows'")])
def test_a_gpu_api_of_another_system_is_said_so(api, words):
    # In Python's words: the options as keywords, not as the command line's flags.
    said = f"backend='gpu': no GPU adapter was found through gpu_api='{api}' \\({words}\\): give gpu_api='auto'$"
    with pytest.raises(ValueError, match=said):
        gym.NavVectorEnv(2, world="sparse6", backend="gpu", gpu_api=api)


def test_an_env_is_stepped_by_one_thread_at_a_time():
    envs = gym.NavVectorEnv(256, world="dense12")
    envs.reset(seed=0)
    actions = np.zeros(256, dtype=np.int64)
    errors: list = []
    stop = time.monotonic() + 3

    def step():
        while time.monotonic() < stop and not errors:
            try:
                envs.step(actions)
            except RuntimeError as error:
                errors.append(str(error))

    threads = [threading.Thread(target=step) for _ in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert errors, "two threads stepped one env for 3 s without meeting"
    assert "an environment is used by one thread at a time" in errors[0]
    assert "Already borrowed" not in errors[0]


def test_render_keeps_a_bounded_trail_and_a_sane_size(monkeypatch):
    envs = gym.NavVectorEnv(1, world="sparse6", render_mode="rgb_array", max_decisions=100000)
    envs.reset(seed=0)
    for _ in range(gym.RENDER_TRAIL + 500):
        envs.step(np.array([0]))
    assert len(envs._trail) == gym.RENDER_TRAIL
    assert envs.render().shape[2] == 3
    for size in (22000, -5, 0, 2.5):
        monkeypatch.setattr(gym, "RENDER_SIZE", size)
        with pytest.raises(ValueError, match=f"amnav.gym.RENDER_SIZE: {size!r} is not a whole number of pixels from 64 to 4096"):
            envs.render()


def test_rewards_are_float32_as_documented():
    envs = gym.NavVectorEnv(2, world="sparse6")
    envs.reset(seed=0)
    _, rewards, _, _, _ = envs.step(np.zeros(2, dtype=np.int64))
    assert rewards.dtype == np.float32
    assert "The rewards are float32" in gym.__doc__


# -- the Python API's weak spots -------------------------------------------------------------


@pytest.mark.parametrize(
    "call, words",
    [
        (lambda: amnav.run("sparse6", seeds=2, animate=(0, 0, 0), progress=False), "frame_size="),
        (lambda: amnav.run("sparse6", seeds=2**33, progress=False), "seeds="),
        (lambda: amnav.sweep(out="/nonexistent/x", grid={"eta": []}, world="sparse6"), "grid="),
        (lambda: amnav.sweep(out="/nonexistent/x", world=[]), "world="),
    ],
)
def test_messages_name_keywords_not_flags(call, words):
    with pytest.raises(ValueError) as raised:
        call()
    message = str(raised.value)
    assert words in message, message
    assert "--" not in message.split(":")[0], message


def test_the_api_refuses_what_it_cannot_do_in_one_line(tmp_path):
    sparse6 = amnav.World.shipped("sparse6")
    cases = [
        (lambda: amnav.sweep(out=tmp_path / "s", world="sparse6", seeds=10**12), "seeds=: 1000000000000 is more than 4294967295"),
        (lambda: amnav.run(3.5, progress=False), "world=: a World, a sequence of Worlds from one family, a world file or a shipped name was expected, not 3.5"),
        (lambda: amnav.check([]), "worlds=: no world to check"),
        (lambda: amnav.run(sparse6, seeds=2, swarm=5, progress=False), "swarm=: only with animate=True"),
        (lambda: amnav.run(sparse6, seeds=2, image_size=300, progress=False), "image_size=: only with render=True or animate="),
        (lambda: amnav.run(sparse6, seeds=2, render="yes", progress=False), "render=: 'yes' is neither True nor False"),
        (lambda: amnav.sweep(out=tmp_path / "s", world="sparse6", render="yes"), "render=: 'yes' is neither True nor False"),
    ]
    for call, words in cases:
        with pytest.raises(ValueError, match=words.replace("(", r"\(").replace(")", r"\)").replace("?", r"\?")):
            call()
    assert not (tmp_path / "s").exists()


def test_a_string_is_one_value_not_a_sequence():
    sparse6 = amnav.World.shipped("sparse6")
    one = amnav.run(sparse6, seeds=3, trials=1, set="eta=0.1", progress=False)
    listed = amnav.run(sparse6, seeds=3, trials=1, set=["eta=0.1"], progress=False)
    assert (one.records["decisions"] == listed.records["decisions"]).all()
    with pytest.raises(ValueError, match="`bogus` is not one of"):
        amnav.check(["sparse6"], presets="bogus", seeds=1)


def test_worlds_pickle_as_the_same_world(tmp_path):
    family = amnav.Family.load(REPO / "worlds/families/forest.toml")
    for world in (amnav.World.shipped("sparse6"), amnav.World.load(REPO / "worlds/dense12.toml"), family.world(7)):
        again = pickle.loads(pickle.dumps(world))
        assert (again.name, again.source, again.index, again.text) == (world.name, world.source, world.index, world.text)
        a = amnav.run(world, seeds=4, trials=2, progress=False)
        b = amnav.run(again, seeds=4, trials=2, progress=False)
        for column in ("decisions", "memory_code", "path_length_m"):
            assert (a.records[column] == b.records[column]).all(), column
    with pytest.raises(TypeError):
        pickle.dumps(gym.NavVectorEnv(2, world="sparse6"))


# -- the executors' weak spots ---------------------------------------------------------------


class Hanging:
    """An executor whose futures never finish."""

    def submit(self, fn, *args):
        return concurrent.futures.Future()


class Polled:
    """An executor whose futures, as submitit's jobs, take no timeout and never finish."""

    class Job:
        def result(self):
            raise AssertionError("waited for without its timeout")

        def done(self):
            return False

        def cancel(self):
            return False

    def submit(self, fn, *args):
        return Polled.Job()


class Garbage:
    """An executor whose futures finish with something that is no part's report."""

    def submit(self, fn, *args):
        f: concurrent.futures.Future = concurrent.futures.Future()
        f.set_result("a string")
        return f


class OwnTimeout:
    """An executor whose parts fail with a TimeoutError of their own."""

    def submit(self, fn, *args):
        f: concurrent.futures.Future = concurrent.futures.Future()
        f.set_exception(TimeoutError("the part's own disk timed out"))
        return f


class Refusing:
    def submit(self, fn, *args):
        raise ConnectionError("the scheduler is down")


def test_an_executor_that_hangs_returns_garbage_or_refuses_is_said_so(tmp_path):
    started = time.monotonic()
    with pytest.raises(amnav.SweepPartError, match=r"part 0 of 4 \(shard 0/4\) failed \(and 3 more.*TimeoutError: not finished within timeout=0.5 s"):
        amnav.sweep(out=tmp_path / "h", executor=Hanging(), timeout=0.5, **SMALL)
    with pytest.raises(amnav.SweepPartError, match=r"part 0 of 4 \(shard 0/4\) failed \(and 3 more.*TimeoutError: not finished within timeout=0.5 s"):
        amnav.sweep(out=tmp_path / "p", executor=Polled(), timeout=0.5, **SMALL)
    assert time.monotonic() - started < 10
    with pytest.raises(amnav.SweepPartError, match="TypeError: the executor's future returned 'a string', not the part's report"):
        amnav.sweep(out=tmp_path / "g", executor=Garbage(), **SMALL)
    with pytest.raises(amnav.SweepPartError, match="TimeoutError: the part's own disk timed out"):
        amnav.sweep(out=tmp_path / "o", executor=OwnTimeout(), timeout=30, **SMALL)
    with pytest.raises(RuntimeError, match="executor=: submitting part 0 of 4 failed: ConnectionError: the scheduler is down"):
        amnav.sweep(out=tmp_path / "r", executor=Refusing(), **SMALL)
    with pytest.raises(ValueError, match="timeout=: only with executor="):
        amnav.sweep(out=tmp_path / "t", timeout=3, **SMALL)
    with pytest.raises(ValueError, match="timeout=: -1 is not a number of seconds above 0"):
        amnav.sweep(out=tmp_path / "t", executor=Hanging(), timeout=-1, **SMALL)


def test_another_count_of_parts_is_refused_then_forced(tmp_path):
    out = tmp_path / "parts"
    with concurrent.futures.ThreadPoolExecutor(2) as pool:
        amnav.sweep(out=out, executor=pool, parts=2, **SMALL)
        with pytest.raises(ValueError, match="parts=: .* holds the shards of this sweep split into 2 parts; give parts=2"):
            amnav.sweep(out=out, executor=pool, parts=4, **SMALL)
        again = amnav.sweep(out=out, executor=pool, parts=4, force=True, **SMALL)
    assert again.finished
    assert sorted(p.name for p in out.glob("shard-*")) == [f"shard-{i}-of-4" for i in range(4)]
    one = tmp_path / "one"
    amnav.sweep(out=one, progress=False, **SMALL)
    same_bytes(out, one)


def test_only_amnavs_shards_of_another_split_count(tmp_path):
    """What force=True would remove: the folders whose manifest says a sweep wrote them as a
    shard of that count, never a folder that only looks like one."""
    def folder(name, manifest=None):
        (tmp_path / name).mkdir()
        (tmp_path / name / "notes.txt").write_text("mine")
        if manifest is not None:
            (tmp_path / name / "manifest.json").write_text(json.dumps(manifest))

    folder("shard-0-of-3")
    folder("shard-1-of-3", {"kind": "run"})
    folder("shard-2-of-3", {"kind": "sweep", "shard": {"index": 2, "count": 7}})
    folder("shard-0-of-5", {"kind": "sweep", "shard": {"index": 0, "count": 5}})
    folder("shard-0-of-4", {"kind": "sweep", "shard": {"index": 0, "count": 4}})
    assert amnav._other_splits(str(tmp_path), 4) == {5: [str(tmp_path / "shard-0-of-5")]}


# -- the kill-and-resume harness over the executor path ------------------------------------

#: Where a part's worker is killed: at its first, second and third file's rename, and once
#: its cell is recorded.
KILL_POINTS = ("rename:1", "rename:2", "rename:3", "part:1")
PART_IN_A_PROCESS = "import amnav, json, sys; amnav._sweep_part(json.loads(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3]))"


class KilledPart:
    """Runs part `part` in a worker process of its own that is killed at `point` (the library's
    test hold); every other part in `inner`."""

    def __init__(self, inner, part, point):
        self.inner, self.part, self.point = inner, part, point

    def submit(self, fn, task, part, parts):
        if part != self.part:
            return self.inner.submit(fn, task, part, parts)
        return self.inner.submit(_killed, task, part, parts, self.point)


def _killed(task, part, parts, point):
    env = dict(os.environ, AMNAV_TEST_HOLD=point)
    worker = subprocess.Popen(
        [sys.executable, "-c", PART_IN_A_PROCESS, json.dumps(task), str(part), str(parts)],
        env=env, stderr=subprocess.PIPE, text=True,
    )
    held = any("test hook: holding at" in line for line in _until_held(worker.stderr))
    worker.kill()
    worker.wait()
    if not held:
        raise RuntimeError(f"the worker of part {part} finished without reaching {point}")
    raise RuntimeError(f"the worker of part {part} was killed at {point}")


def _until_held(lines):
    """The lines of a worker's stderr up to its hold, or all of them."""
    for line in lines:
        yield line
        if "test hook: holding at" in line:
            return


def test_a_worker_killed_in_every_part_resumes_to_the_same_bytes(tmp_path):
    one = tmp_path / "one"
    amnav.sweep(out=one, progress=False, **SMALL)
    cycles = 0
    for part in range(4):
        for point in KILL_POINTS:
            out = tmp_path / f"killed-{part}-{point.replace(':', '-')}"
            with concurrent.futures.ThreadPoolExecutor(2) as pool:
                with pytest.raises(amnav.SweepPartError, match=f"part {part} of 4 .*was killed at {point}"):
                    amnav.sweep(out=out, executor=KilledPart(pool, part, point), **SMALL)
                assert not (out / "cells.csv").exists()
                result = amnav.sweep(out=out, executor=pool, **SMALL)
            assert result.finished and result.skipped >= 3
            same_bytes(out, one)
            cycles += 1
    print(f"kill-and-resume cycles over the executor path: {cycles}")
    assert cycles == 4 * len(KILL_POINTS)


# -- scripts/slurm-local's stop --------------------------------------------------------------

SLURM_LOCAL = str(REPO / "scripts" / "slurm-local")


def test_slurm_local_refuses_a_path_with_a_space_before_starting_anything(tmp_path):
    folder = tmp_path / "with space"
    done = subprocess.run([SLURM_LOCAL, "start", str(folder)], capture_output=True, text=True)
    assert done.returncode == 2
    assert "holds white space, which slurm.conf cannot" in done.stderr
    assert not folder.exists()


def test_slurm_local_stop_kills_only_its_own_and_makes_nothing(tmp_path):
    never = tmp_path / "never"
    subprocess.run([SLURM_LOCAL, "stop", str(never)], check=True)
    assert not never.exists()
    stale = tmp_path / "stale"
    stale.mkdir()
    bystander = subprocess.Popen(["sleep", "60"])
    try:
        (stale / "slurmd.pid").write_text(f"{bystander.pid}\n")
        subprocess.run([SLURM_LOCAL, "stop", str(stale)], check=True)
        assert bystander.poll() is None, "stop killed a process that was not its slurmd"
        assert not (stale / "slurmd.pid").exists()
    finally:
        bystander.kill()
        bystander.wait()


def test_slurm_local_stop_ends_a_running_job(tmp_path_factory):
    folder = tmp_path_factory.mktemp("own-slurm")
    started = subprocess.run([SLURM_LOCAL, "start", str(folder)], capture_output=True, text=True)
    if started.returncode != 0:
        if os.environ.get("AMNAV_REQUIRE_SLURM") == "1":
            pytest.fail(f"AMNAV_REQUIRE_SLURM=1 but no Slurm: {started.stderr}")
        pytest.skip(started.stderr.strip())
    env = dict(os.environ, SLURM_CONF=started.stdout.strip())
    marker = "1234.5678"
    try:
        # From a folder of its own, which gets the job's slurm-N.out (not the working directory).
        job = tmp_path_factory.mktemp("job")
        subprocess.run(["sbatch", "--partition", "amnav", "--wrap", f"sleep {marker}"], env=env, check=True,
                       capture_output=True, cwd=job)
        deadline = time.monotonic() + 30
        while subprocess.run(["pgrep", "-f", f"sleep {marker}"], capture_output=True).returncode != 0:
            assert time.monotonic() < deadline, "the job did not start"
            time.sleep(0.2)
    finally:
        subprocess.run([SLURM_LOCAL, "stop", str(folder)], check=True)
    time.sleep(0.5)
    assert subprocess.run(["pgrep", "-f", f"sleep {marker}"], capture_output=True).returncode != 0, "the job outlived stop"
    assert not holding(folder), "a slurmstepd of the job outlived stop"


def holding(folder: pathlib.Path) -> list:
    """The processes that hold a file under `folder` open."""
    found = []
    for fd in pathlib.Path("/proc").glob("[0-9]*/fd/*"):
        try:
            if os.readlink(fd).startswith(str(folder)):
                found.append(fd.parts[2])
        except OSError:
            pass
    return found


def test_a_path_keyword_refuses_what_is_no_path_naming_it():
    # A value that is no path (a number, bytes) is refused in one line that names its keyword,
    # before anything runs or is written.
    with pytest.raises(TypeError, match=r"^out=: 3 is not a path \(a str or an os.PathLike of one\)$"):
        amnav.sweep(out=3, progress=False, **SMALL)
    with pytest.raises(TypeError, match=r"^file=: b'grid.toml' is not a path"):
        amnav.sweep(b"grid.toml", out="never", progress=False)
    with pytest.raises(TypeError, match=r"^world=: 42 is not a path"):
        amnav.run(42, worlds="0..2", progress=False)

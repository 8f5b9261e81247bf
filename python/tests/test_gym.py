"""amnav.gym: the VectorEnv over the stepping session. Gymnasium's own checker passes on the
single environment; each autoreset mode matches Gymnasium's SyncVectorEnv over the single
environment on the same steps (a collision's final observation included); Gymnasium's vector
wrappers run on it; bad input is refused with the argument named."""

import pathlib

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from gymnasium.vector import AutoresetMode, SyncVectorEnv

import amnav
import amnav.gym
from amnav.gym import NavEnv, NavVectorEnv

# The session tests' world, shared with the Rust tests.
NEAR = (pathlib.Path(__file__).resolve().parents[2] / "tests" / "worlds" / "near.toml").read_text()


def near():
    return amnav.World.from_toml(NEAR)


def test_check_env_passes_on_the_single_environment():
    env = gymnasium.make("amnav/Nav-v0", world="sparse6", max_decisions=300)
    check_env(env.unwrapped, skip_render_check=True)
    drawn = gymnasium.make("amnav/Nav-v0", world="sparse6", max_decisions=300, render_mode="rgb_array")
    check_env(drawn.unwrapped)
    obs, _ = env.reset(seed=3)
    assert obs.shape == (13,) and obs.dtype == np.float32
    assert env.observation_space.contains(obs)


def test_make_vec_gives_the_native_vector_env():
    envs = gymnasium.make_vec("amnav/Nav-v0", num_envs=8, world="forest", worlds=(0, 5), max_decisions=200)
    assert isinstance(envs.unwrapped, NavVectorEnv)
    obs, _ = envs.reset(seed=0)
    assert obs.shape == (8, 13)
    for _ in range(5):
        obs, rewards, term, trunc, infos = envs.step(envs.action_space.sample())
    assert rewards.dtype == np.float32 and infos["signals"].shape == (8, 7)
    envs.close()


def agent(obs, step):
    """A deterministic agent: away from a firing sensor, otherwise towards the target."""
    left, front, right, rd = obs[..., 7] > 0, obs[..., 8] > 0, obs[..., 9] > 0, obs[..., 4]
    a = np.zeros(obs.shape[:-1], dtype=np.int64)
    a[rd > 0.3] = 2
    a[rd < -0.3] = 1
    a[right] = 2
    a[left | (front & ~right)] = 1
    if step % 7 == 0:
        a[...] = step % 4
    return a


def compare(mode, steps=900, n=6, copy=True):
    kwargs = dict(world=near(), max_decisions=250)
    ours = NavVectorEnv(n, autoreset_mode=mode, copy=copy, **kwargs)
    theirs = SyncVectorEnv(
        [lambda: NavEnv(**kwargs) for _ in range(n)], autoreset_mode=mode
    )
    seeds = [11 * i + 1 for i in range(n)]
    o1, _ = ours.reset(seed=seeds)
    o2, _ = theirs.reset(seed=seeds)
    assert np.array_equal(o1, o2)
    ends = collided_ends = 0
    given = None
    for step in range(steps):
        a = agent(o1, step)
        o1, r1, t1, u1, i1 = ours.step(a)
        o2, r2, t2, u2, i2 = theirs.step(a)
        # Under copy=False every step gives back the same four arrays; otherwise new ones.
        same = given is not None and all(x is y for x, y in zip(given, (o1, r1, t1, u1)))
        assert same == (not copy and given is not None), step
        given = (o1, r1, t1, u1)
        assert np.array_equal(o1, o2), step
        assert np.array_equal(r1, r2) and np.array_equal(t1, t2) and np.array_equal(u1, u2), step
        ended = t1 | u1
        ends += int(ended.sum())
        if mode == AutoresetMode.SAME_STEP and ended.any():
            assert np.array_equal(i1["_final_obs"], i2["_final_obs"])
            for k in np.flatnonzero(ended):
                assert np.array_equal(i1["final_obs"][k], i2["final_obs"][k])
                collided_ends += int(i1["signals"][k, 4])
        if mode == AutoresetMode.DISABLED and ended.any():
            o1, _ = ours.reset(options={"reset_mask": ended})
            o2, _ = theirs.reset(options={"reset_mask": ended})
            assert np.array_equal(o1, o2)
    ours.close()
    theirs.close()
    return ends, collided_ends


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP, AutoresetMode.DISABLED])
def test_each_autoreset_mode_matches_gymnasiums_sync_vector_env(mode):
    ends, _ = compare(mode)
    assert ends >= 6
    assert compare(mode, steps=400, copy=False)[0] >= 2


def test_a_collision_s_final_observation_survives_the_reset():
    # A robot 5 cm from the west wall, facing it: from the 9th decision on every move
    # collides, and the 12th ends the episode. Its last observation is the collision's.
    wall = amnav.World.from_toml(NEAR.replace("x = 0.5, y = 0.5, heading = 40.0", "x = 0.2, y = 1.5, heading = 180.0"))
    kwargs = dict(world=wall, max_decisions=12)
    ours = NavVectorEnv(2, autoreset_mode=AutoresetMode.SAME_STEP, **kwargs)
    sync = SyncVectorEnv([lambda: NavEnv(**kwargs) for _ in range(2)], autoreset_mode=AutoresetMode.SAME_STEP)
    o1, _ = ours.reset(seed=1)
    o2, _ = sync.reset(seed=1)
    start = o1.copy()
    for step in range(12):
        o1, r1, t1, u1, i1 = ours.step(np.array([0, 0]))
        o2, r2, t2, u2, i2 = sync.step(np.array([0, 0]))
        assert np.array_equal(o1, o2) and np.array_equal(r1, r2)
    assert u1.all() and np.array_equal(u1, u2)
    assert (i1["signals"][:, 4] == 1).all(), "the last move collided"
    for k in range(2):
        final = i1["final_obs"][k]
        assert np.array_equal(final, i2["final_obs"][k])
        assert final[1] < start[k, 1], "the final observation is at the wall, not the start"
    assert np.array_equal(o1, start), "the step's observation is the next episode's first"


def test_gymnasiums_vector_wrappers_work_on_it():
    from gymnasium.wrappers.vector import NormalizeObservation, RecordEpisodeStatistics

    envs = RecordEpisodeStatistics(NormalizeObservation(NavVectorEnv(4, world=near(), max_decisions=50)))
    obs, _ = envs.reset(seed=0)
    seen = False
    for step in range(120):
        obs, rewards, term, trunc, infos = envs.step(agent(obs, step))
        seen |= "episode" in infos
    assert seen
    assert np.isfinite(obs).all()
    envs.close()


def test_episode_statistics_arrive_when_an_episode_ends():
    envs = NavVectorEnv(4, world=near(), max_decisions=1500)
    obs, _ = envs.reset(seed=5)
    for step in range(2000):
        obs, rewards, term, trunc, infos = envs.step(agent(obs, step))
        if term.any():
            stats = infos["episode_stats"]
            k = int(np.flatnonzero(term)[0])
            assert stats["_success"][k] and stats["success"][k] == 1.0
            assert 0.0 < stats["spl"][k] <= 1.0
            assert stats["decisions"][k] > 0
            assert rewards[k] >= 10.0 - 2.0
            return
    pytest.fail("no episode reached the target")


def test_the_gpu_backend_gives_the_cpu_s_steps():
    try:
        gpu = NavVectorEnv(5, world=near(), max_decisions=200, backend="gpu", gpu_api="vulkan")
    except ValueError as e:
        pytest.skip(str(e))
    cpu = NavVectorEnv(5, world=near(), max_decisions=200, backend="cpu")
    assert gpu.backend == "gpu"
    o1, _ = cpu.reset(seed=2)
    o2, _ = gpu.reset(seed=2)
    for step in range(400):
        a = agent(o1, step)
        o1, r1, t1, u1, _ = cpu.step(a)
        o2, r2, t2, u2, _ = gpu.step(a)
        assert o1.tobytes() == o2.tobytes() and r1.tobytes() == r2.tobytes()
        assert np.array_equal(t1, t2) and np.array_equal(u1, u2)


def test_bad_input_is_refused_with_the_argument_named():
    envs = NavVectorEnv(3, world=near())
    envs.reset(seed=0)
    with pytest.raises(ValueError, match=r"actions\[1\] is 4, not one of the actions"):
        envs.step(np.array([0, 4, 1]))
    with pytest.raises(ValueError, match=r"actions: an array of shape \(3,\)"):
        envs.step(np.array([0, 1]))
    with pytest.raises(ValueError, match="actions: integer actions"):
        envs.step(np.array([0.0, 1.0, 2.0]))
    with pytest.raises(ValueError, match="reset_mask: a bool array of shape"):
        envs.reset(options={"reset_mask": np.array([True, False])})
    with pytest.raises(ValueError, match="worlds: \\(5, 2\\) names no world"):
        NavVectorEnv(2, world="forest", worlds=(5, 2))
    with pytest.raises(ValueError, match="num_envs"):
        NavVectorEnv(0, world=near())
    with pytest.raises(ValueError, match="autoreset_mode"):
        NavVectorEnv(2, world=near(), autoreset_mode="sometimes")
    with pytest.raises(ValueError, match="max_decisions"):
        NavVectorEnv(2, world=near(), max_decisions=0)
    envs.close()
    with pytest.raises(RuntimeError, match="closed"):
        envs.step(np.array([0, 1, 2]))


def test_the_q_learning_example_runs_and_writes_its_table(tmp_path):
    import pathlib
    import subprocess
    import sys

    example = pathlib.Path(__file__).resolve().parents[1] / "examples" / "q_learning.py"
    subprocess.run([sys.executable, str(example), "--quick", "--out", str(tmp_path)], check=True,
                   stdout=subprocess.DEVNULL)
    rows = (tmp_path / "q_learning.csv").read_text().splitlines()
    assert rows[0] == "learner,training_worlds,experience_decisions,success,spl"
    learners = {r.split(",")[0] for r in rows[1:]}
    assert learners == {"q-learning", "memory"} and len(rows) == 1 + 2 * 3


def test_rgb_array_draws_environment_0_as_it_moves():
    envs = NavVectorEnv(3, world=near(), max_decisions=400, render_mode="rgb_array")
    assert envs.render_mode == "rgb_array" and "rgb_array" in envs.metadata["render_modes"]
    obs, _ = envs.reset(seed=4)
    first = envs.render()
    assert first.dtype == np.uint8 and first.ndim == 3 and first.shape[2] == 3
    assert first.shape[1] == amnav.gym.RENDER_SIZE + 1, "the arena across, and its border"
    for step in range(60):
        obs, *_ = envs.step(agent(obs, step))
    later = envs.render()
    assert later.shape == first.shape
    assert (later != first).any(axis=2).sum() > 50, "the robot moved and left a trail"
    assert NavVectorEnv(2, world=near()).render() is None


def test_the_example_refuses_a_folder_it_did_not_make(tmp_path):
    import subprocess
    import sys

    example = pathlib.Path(__file__).resolve().parents[1] / "examples" / "q_learning.py"
    (tmp_path / "precious.txt").write_text("mine")
    done = subprocess.run([sys.executable, str(example), "--quick", "--out", str(tmp_path)],
                          capture_output=True, text=True)
    assert done.returncode == 2
    assert "holds files this example did not write (precious.txt)" in done.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["precious.txt"]


def test_the_agent_s_sonar_sees_the_movers():
    # crossing, and the same world with its mover standing where it starts: driven straight
    # ahead, the robots see the same until the mover comes into their sonar's range, and
    # then not; the GPU's steps are the CPU's in the moving world too.
    text = (pathlib.Path(__file__).resolve().parents[2] / "worlds" / "crossing.toml").read_text()
    still = text.replace(', path = [[5.0, 1.5], [5.0, 8.5]], speed = 0.3, motion = "bounce"', "")
    assert still != text
    moving = NavVectorEnv(3, world="crossing", max_decisions=2000)
    standing = NavVectorEnv(3, world=amnav.World.from_toml(still), max_decisions=2000)
    o1, _ = moving.reset(seed=4)
    o2, _ = standing.reset(seed=4)
    ahead = np.zeros(3, dtype=np.int64)
    first = None
    for step in range(700):
        if first is None and o1.tobytes() != o2.tobytes():
            first = step
        o1, *_ = moving.step(ahead)
        o2, *_ = standing.step(ahead)
    # Straight ahead at 6 mm a decision the robot meets the mover, 0.3 m/s up from y = 1.5,
    # about 3.4 m on, near decision 560.
    assert first is not None and 400 < first < 650, first
    try:
        gpu = NavVectorEnv(3, world="crossing", max_decisions=2000, backend="gpu", gpu_api="vulkan")
    except ValueError as e:
        pytest.skip(str(e))
    cpu = NavVectorEnv(3, world="crossing", max_decisions=2000, backend="cpu")
    a1, _ = cpu.reset(seed=4)
    a2, _ = gpu.reset(seed=4)
    for step in range(900):
        a = agent(a1, step)
        a1, r1, t1, u1, _ = cpu.step(a)
        a2, r2, t2, u2, _ = gpu.step(a)
        assert a1.tobytes() == a2.tobytes() and r1.tobytes() == r2.tobytes(), step


def test_a_shipped_familys_name_works_from_an_empty_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert amnav.Family.load("forest").name == "forest"
    run = amnav.run("forest", worlds="0..10", seeds=2, trials=1, backend="cpu", max_decisions=1000)
    assert len(run.records["seed"]) == 20
    envs = gymnasium.make_vec("amnav/Nav-v0", num_envs=8, world="forest", worlds=(0, 10))
    assert envs.reset(seed=0)[0].shape == (8, 13)
    envs.close()
    pair = NavVectorEnv(4, world="swarm", worlds=(0, 2), robots=2)
    assert pair.robots == 2
    pair.close()
    with pytest.raises(ValueError, match="nowhere: no such file, and no shipped world or family of that name"):
        amnav.Family.load("nowhere")
    with pytest.raises(ValueError, match="sparse6: a shipped world, not a family"):
        amnav.Family.load("sparse6")

"""Many robots per world for agents: the VectorEnv's rows are worlds x robots, a world's episode
ends for all its robots at once; one world's robots are a PettingZoo ParallelEnv that passes
PettingZoo's own API test and whose agents are the VectorEnv's rows, step for step."""

import pathlib
import warnings

import numpy as np
import pytest
from pettingzoo.test import parallel_api_test, parallel_seed_test

import amnav
import amnav.gym
from amnav.gym import SIGNALS, NavVectorEnv
from amnav.pettingzoo import NavParallelEnv, parallel_env
from test_gym import agent

ROOT = pathlib.Path(__file__).resolve().parents[2]
NEAR = (ROOT / "tests" / "worlds" / "near.toml").read_text()
CORRIDOR = str(ROOT / "tests" / "worlds" / "corridor.toml")
SWARM = str(ROOT / "worlds" / "families" / "swarm.toml")


def near():
    return amnav.World.from_toml(NEAR)


def quick_pair():
    """The corridor with robot 1 starting a few centimetres from its target: it arrives at
    its first decision and leaves the agents while robot 0 drives on."""
    text = pathlib.Path(CORRIDOR).read_text().replace("target = { x = 2.0, y = 1.0 }", "target = { x = 7.95, y = 1.0 }")
    assert "7.95" in text
    return amnav.World.from_toml(text, "quick-pair")


def greedy(obs, step, rows):
    """test_gym's agent: away from a firing sensor, otherwise towards the target, and every
    seventh step one action for all (the same for a row whatever else is stepped)."""
    assert obs.shape[0] == rows
    return agent(obs, step)


def test_the_rows_are_worlds_times_robots_and_a_world_ends_for_all_its_robots_at_once():
    envs = NavVectorEnv(8, world=near(), robots=2, max_decisions=700)
    assert envs.robots == 2 and envs.num_envs == 8
    obs, infos = envs.reset(seed=4)
    assert obs.shape == (8, 13)
    assert infos["robot"].tolist() == [0, 1] * 4
    assert (infos["world"] == 0).all() and not infos["done"].any()
    waited = ends = contacts = 0
    done_before = np.zeros(8, dtype=bool)
    last_obs = obs
    for step in range(2500):
        obs, rewards, terminated, truncated, infos = envs.step(greedy(obs, step, 8))
        assert infos["signals"].shape == (8, len(SIGNALS)) and SIGNALS[-1] == "contact"
        contacts += int(infos["signals"][:, -1].sum())
        ended = (terminated | truncated).reshape(4, 2)
        # Both robots of a world end together, when both are done.
        assert (ended[:, 0] == ended[:, 1]).all(), step
        assert infos["done"].reshape(4, 2)[ended].all()
        ends += int(ended.sum())
        # A robot done before its world waits: its observation stays, its reward is 0.
        waiting = done_before & ~(terminated | truncated)
        waited += int(waiting.sum())
        assert (rewards[waiting] == 0).all()
        assert np.array_equal(obs[waiting], last_obs[waiting])
        if (terminated | truncated).any():
            assert "episode_stats" in infos
            assert (infos["episode_stats"]["_success"] == (terminated | truncated)).all()
        # Under next-step autoreset, the step after a world's end begins its next episode.
        done_before = infos["done"] & ~(terminated | truncated)
        last_obs = obs
    assert ends >= 8, f"{ends} rows ended"
    assert waited > 20, f"robots waited for their world {waited} times"
    envs.close()


def test_a_frame_draws_the_worlds_other_robots():
    envs = NavVectorEnv(4, world=CORRIDOR, render_mode="rgb_array")
    envs.reset(seed=0)
    frame = envs.render()
    # Robot 1, at the corridor's east end, in its colour (robots.png's orange).
    orange = (frame == np.array([213, 94, 0], dtype=np.uint8)).all(axis=-1)
    columns = np.flatnonzero(orange.any(axis=0))
    assert columns.size > 0 and columns.min() > frame.shape[1] * 0.7, columns
    envs.close()
    # Robot 1 arrives at once: staying it is drawn, having left (arrived="leave") it is not.
    for arrived, drawn in (("stay", True), ("leave", False)):
        envs = NavVectorEnv(2, world=quick_pair(), arrived=arrived, render_mode="rgb_array")
        envs.reset(seed=0)
        _, _, _, _, infos = envs.step(np.zeros(2, dtype=np.int64))
        assert infos["done"].tolist() == [False, True]
        frame = envs.render()
        assert (frame == np.array([213, 94, 0], dtype=np.uint8)).all(axis=-1).any() == drawn, arrived
        envs.close()


def test_robots_meet_head_on_through_the_vector_env():
    envs = NavVectorEnv(4, world=CORRIDOR, max_decisions=1500)
    assert envs.robots == 2
    obs, _ = envs.reset(seed=1)
    contacts = np.zeros(4, dtype=np.int64)
    for _ in range(1000):
        obs, _, _, _, infos = envs.step(np.zeros(4, dtype=np.int64))
        contacts += infos["signals"][:, -1]
    # Driving straight at each other, every robot meets the other.
    assert (contacts > 0).all(), contacts.tolist()
    envs.close()


def test_bad_robot_input_is_refused_naming_the_keyword():
    with pytest.raises(ValueError, match="num_envs: 3 environments are not whole worlds of 2 robots"):
        NavVectorEnv(3, world=near(), robots=2)
    with pytest.raises(ValueError, match="robots"):
        NavVectorEnv(4, world=near(), robots=0)
    with pytest.raises(ValueError, match="arrived"):
        NavVectorEnv(4, world=near(), robots=2, arrived="wander")
    envs = NavVectorEnv(4, world=near(), robots=2, autoreset_mode="disabled")
    envs.reset(seed=0)
    with pytest.raises(ValueError, match="reset_mask.*environments 2 to 3"):
        envs.reset(options={"reset_mask": np.array([False, False, True, False])})
    envs.close()
    with pytest.raises(TypeError, match="num_envs"):
        NavParallelEnv(world=near(), robots=2, num_envs=4)
    with pytest.raises(ValueError, match="robots: NavEnv is one robot"):
        amnav.gym.NavEnv(world=CORRIDOR)


def test_pettingzoo_parallel_api_test_passes():
    for kwargs in (
        dict(world=near(), robots=2, max_decisions=200),
        dict(world=SWARM, worlds=(0, 4), robots=4, max_decisions=150, shared_memory=True),
        dict(world=CORRIDOR, max_decisions=120, arrived="leave"),
        dict(world=quick_pair(), max_decisions=300),
        dict(world=near(), robots=2, max_decisions=150, action_type="wheels"),
        dict(world=CORRIDOR, max_decisions=120, action_type="graded", levels=4),
    ):
        env = parallel_env(**kwargs)
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            parallel_api_test(env, num_cycles=400)
        env.close()
    parallel_seed_test(lambda: parallel_env(world=CORRIDOR, max_decisions=100))


def test_an_agent_whose_robot_arrives_leaves_the_agents_alone():
    env = parallel_env(world=quick_pair(), max_decisions=300)
    env.reset(seed=2)
    _, rewards, terminations, truncations, _ = env.step({"robot_0": 0, "robot_1": 0})
    assert terminations == {"robot_0": False, "robot_1": True}
    assert truncations == {"robot_0": False, "robot_1": False}
    assert rewards["robot_1"] >= 10 and env.agents == ["robot_0"]
    with pytest.raises(ValueError, match="robot_1"):
        env.step({"robot_0": 0, "robot_1": 0})
    steps = 1
    while env.agents:
        _, _, terminations, truncations, _ = env.step({"robot_0": 1})
        steps += 1
    assert truncations == {"robot_0": True} and steps == 300
    env.close()


def test_the_parallel_envs_agents_are_the_vector_envs_rows_step_for_step():
    kwargs = dict(world=near(), robots=2, max_decisions=700)
    rows = NavVectorEnv(2, autoreset_mode="disabled", **kwargs)
    agents = parallel_env(**kwargs)
    assert agents.possible_agents == ["robot_0", "robot_1"]
    steps = episodes = early = 0
    for episode in range(3):
        seed = 9 if episode == 0 else None
        o1, i1 = rows.reset(seed=seed)
        o2, i2 = agents.reset(seed=seed)
        assert all(np.array_equal(o1[k], o2[f"robot_{k}"]) for k in range(2))
        assert all(i2[f"robot_{k}"]["world"] == i1["world"][k] for k in range(2))
        live = set(agents.agents)
        while agents.agents:
            a = greedy(o1, steps, 2)
            o1, r1, t1, u1, i1 = rows.step(a)
            o2, r2, t2, u2, _ = agents.step({agent: int(a[int(agent[6:])]) for agent in agents.agents})
            assert set(o2) == live
            for agent in live:
                k = int(agent[6:])
                assert np.array_equal(o2[agent], o1[k]) and r2[agent] == r1[k], (steps, agent)
                # An agent ends with its robot: at its target (terminated) or out of decisions.
                assert t2[agent] == bool(i1["done"][k] and rows._out[7][k])
                assert u2[agent] == bool(i1["done"][k] and not rows._out[7][k])
            live = {agent for agent in live if not (t2[agent] or u2[agent])}
            assert set(agents.agents) == live
            # The world's episode ends when its last agent's does, and not before.
            assert (t1 | u1).all() == (not live) and ((t1 | u1).any() == (not live))
            early += int(bool(live) and len(live) < 2)
            steps += 1
        episodes += 1
    assert episodes == 3 and early > 0, (steps, early)
    rows.close()
    agents.close()



def test_the_gpu_steps_a_world_of_robots_as_the_cpu_does(gpu):
    kwargs = dict(world=SWARM, worlds=(0, 3), robots=4, max_decisions=300, shared_memory=True)
    on_gpu = NavVectorEnv(12, backend="gpu", gpu_api="vulkan", **kwargs)
    on_cpu = NavVectorEnv(12, backend="cpu", **kwargs)
    assert on_gpu.backend == "gpu"
    o1, _ = on_cpu.reset(seed=5)
    o2, _ = on_gpu.reset(seed=5)
    ends = 0
    for step in range(700):
        a = greedy(o1, step, 12)
        o1, r1, t1, u1, i1 = on_cpu.step(a)
        o2, r2, t2, u2, i2 = on_gpu.step(a)
        assert o1.tobytes() == o2.tobytes() and r1.tobytes() == r2.tobytes(), step
        assert np.array_equal(t1, t2) and np.array_equal(u1, u2) and np.array_equal(i1["done"], i2["done"])
        assert np.array_equal(i1["signals"], i2["signals"])
        ends += int((t1 | u1).sum())
    assert ends >= 12, ends
    on_gpu.close()
    on_cpu.close()


def test_check_compares_worlds_of_robots_on_both_paths(gpu):
    report = amnav.check(["sparse6"], seeds=4, presets=["default"], trials=2, robots=4, shared_memory=True, gpu_api="vulkan")
    assert report["identical"] and report["instances"] == 16, report
    with pytest.raises(ValueError, match="robots"):
        amnav.check(["sparse6"], seeds=2, robots=17)

"""stable-baselines3 over the native session: SB3's checker on the single env for each action
type, ``NavVecEnv``'s steps equal to the Gymnasium VectorEnv's under the same actions (SB3's
autoreset and its ``terminal_observation``), and PPO training on it, then predicting."""

import numpy as np
import pytest
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.env_checker import check_env
from stable_baselines3.common.vec_env import VecNormalize

from amnav.gym import NavEnv, NavVectorEnv
from amnav.sb3 import NavVecEnv
from test_gym import agent, near


@pytest.mark.parametrize("action_type", ["discrete", "wheels", "graded"])
def test_sb3s_checker_passes_for_each_action_type(action_type):
    env = NavEnv(world="sparse6", max_decisions=300, action_type=action_type)
    with _no_warning():
        check_env(env, warn=True, skip_render_check=True)
    env.close()


class _no_warning:
    """Fails on any warning SB3's checker gives (it warns, rather than fails, on what it finds)."""

    def __enter__(self):
        import warnings

        self._catch = warnings.catch_warnings(record=True)
        self._seen = self._catch.__enter__()
        warnings.simplefilter("always")

    def __exit__(self, *exc):
        self._catch.__exit__(*exc)
        assert not [str(w.message) for w in self._seen], [str(w.message) for w in self._seen]


def _actions(action_type, obs, step, rng):
    if action_type == "discrete":
        # The test agent, with a random action in 30% of the steps: some of its episodes reach
        # the target within 640 decisions, and some do not.
        a = agent(obs, step)
        wild = rng.random(len(a)) < 0.3
        a[wild] = rng.integers(0, 4, size=int(wild.sum()))
        return a
    if action_type == "graded":
        return rng.integers(0, 5, size=(len(obs), 2))
    return rng.uniform(-1.2, 1.2, size=(len(obs), 2)).astype(np.float32)


@pytest.mark.parametrize("action_type", ["discrete", "wheels", "graded"])
def test_its_steps_are_the_vector_envs_under_the_same_actions(action_type):
    # Gymnasium's same-step autoreset is SB3's convention: the step that ends an episode
    # returns the next one's first observation and keeps the last aside.
    n, kwargs = 16, dict(world=near(), max_decisions=640, action_type=action_type)
    sb3 = NavVecEnv(n, **kwargs)
    gym = NavVectorEnv(n, autoreset_mode="same_step", **kwargs)
    sb3.seed(40)
    o1 = sb3.reset()
    o2, _ = gym.reset(seed=40)
    assert np.array_equal(o1, o2)
    rng = np.random.default_rng(5)
    reached = truncated = 0
    for step in range(1500):
        a = _actions(action_type, o1, step, rng)
        o1, r1, d1, infos = sb3.step(a)
        o2, r2, t2, u2, i2 = gym.step(a)
        assert np.array_equal(o1, o2) and np.array_equal(r1, r2), step
        assert np.array_equal(d1, t2 | u2), step
        assert np.array_equal(sb3.signals, i2["signals"]), step
        for i in np.flatnonzero(d1):
            info = infos[i]
            assert np.array_equal(info["terminal_observation"], i2["final_obs"][i]), (step, i)
            assert info["TimeLimit.truncated"] == bool(u2[i]) and info["is_success"] == bool(t2[i])
            assert info["episode_stats"]["decisions"] == info["episode"]["l"] == i2["episode_stats"]["decisions"][i]
            reached += int(t2[i])
            truncated += int(u2[i])
        assert all("terminal_observation" not in infos[i] for i in np.flatnonzero(~d1))
    # Both kinds of end were met, and the returns were summed per episode.
    assert truncated > 0, truncated
    if action_type == "discrete":
        assert reached > 0, reached
    sb3.close()
    gym.close()


def test_an_episodes_return_is_the_sum_of_its_rewards_and_its_length_its_steps():
    env = NavVecEnv(4, world=near(), max_decisions=60)
    env.seed(0)
    obs = env.reset()
    sums, steps = np.zeros(4), np.zeros(4, dtype=np.int64)
    seen = 0
    for step in range(200):
        obs, rewards, dones, infos = env.step(agent(obs, step))
        sums += rewards
        steps += 1
        for i in np.flatnonzero(dones):
            assert infos[i]["episode"]["r"] == pytest.approx(sums[i], abs=0), (step, i)
            assert infos[i]["episode"]["l"] == steps[i], (step, i)
            sums[i], steps[i] = 0.0, 0
            seen += 1
    assert seen >= 4


def test_in_worlds_of_robots_a_rows_episode_is_its_robots():
    # Two robots a world: a world's rows are done together, each with its robot's decisions.
    env = NavVecEnv(8, world="crossing", robots=2, max_decisions=300)
    env.seed(3)
    obs = env.reset()
    rng = np.random.default_rng(1)
    ended = 0
    for _ in range(700):
        obs, rewards, dones, infos = env.step(rng.integers(0, 4, size=8))
        assert np.array_equal(dones[0::2], dones[1::2])
        for i in np.flatnonzero(dones):
            assert infos[i]["episode"]["l"] == infos[i]["episode_stats"]["decisions"] <= 300
            ended += 1
    assert ended >= 8
    env.close()


def test_ppo_learns_on_the_native_vec_env_then_predicts():
    torch.set_num_threads(1)
    env = VecNormalize(NavVecEnv(64, world="sparse6", max_decisions=40), norm_reward=False)
    model = PPO("MlpPolicy", env, n_steps=32, batch_size=512, n_epochs=2, seed=3, device="cpu")
    before = [p.detach().clone() for p in model.policy.parameters()]
    model.learn(total_timesteps=4096)
    assert model.num_timesteps == 4096
    # It learned: every layer's weights moved, and its rollouts logged episodes.
    after = list(model.policy.parameters())
    assert all(not torch.equal(b, a) for b, a in zip(before, after))
    assert len(model.ep_info_buffer) > 0
    obs = env.reset()
    actions, _ = model.predict(obs, deterministic=True)
    assert actions.shape == (64,) and set(np.unique(actions)) <= {0, 1, 2, 3}
    # Its actions step the env as any others.
    obs, rewards, dones, infos = env.step(actions)
    assert obs.shape == (64, 13) and rewards.shape == (64,) and dones.dtype == bool
    env.close()


def test_ppo_trains_the_same_twice_with_continuous_actions():
    def train():
        torch.manual_seed(0)
        env = NavVecEnv(32, world="sparse6", max_decisions=200, action_type="wheels")
        model = PPO("MlpPolicy", env, n_steps=32, batch_size=256, n_epochs=1, seed=9, device="cpu")
        model.learn(total_timesteps=2048)
        obs = env.reset()
        actions, _ = model.predict(obs, deterministic=True)
        env.close()
        return actions

    torch.set_num_threads(1)
    first, second = train(), train()
    assert first.shape == (32, 2) and first.dtype == np.float32
    assert np.array_equal(first, second)


def test_refusals_name_the_keyword():
    with pytest.raises(TypeError, match="autoreset_mode"):
        NavVecEnv(4, autoreset_mode="next_step")
    env = NavVecEnv(4, world=near())
    with pytest.raises(RuntimeError, match="step_async"):
        env.step_wait()
    env.set_options({"reset_mask": None})
    with pytest.raises(ValueError, match="set_options"):
        env.reset()
    with pytest.raises(AttributeError, match="set_attr"):
        env.set_attr("render_mode", "rgb_array")
    assert env.get_attr("action_type") == ["discrete"] * 4
    assert env.env_is_wrapped(object) == [False] * 4
    env.close()


def test_the_ppo_example_runs_and_writes_the_same_table_twice(tmp_path):
    import pathlib
    import subprocess
    import sys

    example = pathlib.Path(__file__).resolve().parents[1] / "examples" / "ppo.py"
    tables = []
    for run in ("first", "second"):
        out = tmp_path / run
        subprocess.run([sys.executable, str(example), "--quick", "--out", str(out)], check=True,
                       stdout=subprocess.DEVNULL)
        tables.append((out / "ppo.csv").read_text())
    rows = tables[0].splitlines()
    assert rows[0] == "learner,training_worlds,experience_decisions,success,spl,tail_success,training_success"
    assert [r.split(",")[:3] for r in rows[1:]] == [
        ["ppo", "1", "1024"], ["ppo", "1", "4096"], ["memory", "1", "1500"],
        ["ppo", "3", "1024"], ["ppo", "3", "4096"], ["memory", "3", "4500"],
    ]
    assert tables[1] == tables[0]

"""The agent's own wheel speeds: ``action_type="wheels"`` (a Box) and ``"graded"`` (levels a
wheel) beside the four actions; Gymnasium's checker on each, the grid corners moving exactly as
the four actions do, and bad actions refused with the keyword named."""

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import amnav.gym
from amnav.gym import WHEEL_LEVELS, NavVectorEnv
from test_gym import agent, near


@pytest.mark.parametrize("action_type", ["discrete", "wheels", "graded"])
def test_check_env_passes_for_each_action_type(action_type):
    env = gymnasium.make("amnav/Nav-v0", world="sparse6", max_decisions=300, action_type=action_type)
    check_env(env.unwrapped, skip_render_check=True)
    expected = {"discrete": gymnasium.spaces.Discrete, "wheels": gymnasium.spaces.Box,
                "graded": gymnasium.spaces.MultiDiscrete}[action_type]
    assert isinstance(env.action_space, expected)
    env.reset(seed=1)
    for _ in range(50):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        assert env.observation_space.contains(obs)
        if terminated or truncated:
            env.reset()
    env.close()


def test_the_grid_corners_move_as_the_four_actions():
    # levels=2: each wheel slow (0) or fast (1), the four actions' speeds. The moves are the
    # same fixed-point moves, so every pose, reward and end is the same; the observation's
    # wheel columns show the wheels given, the four actions' the newest move applied.
    n, kwargs = 6, dict(world=near(), max_decisions=250, copy=False)
    discrete = NavVectorEnv(n, **kwargs)
    graded = NavVectorEnv(n, action_type="graded", levels=2, **kwargs)
    o1, _ = discrete.reset(seed=list(range(n)))
    o2, _ = graded.reset(seed=list(range(n)))
    assert np.array_equal(o1, o2)
    ends = 0
    for step in range(800):
        a = agent(o1, step)
        wheels = np.stack([(a & 2) == 0, (a & 1) == 0], axis=1).astype(np.int64)
        o1, r1, t1, u1, i1 = discrete.step(a)
        o2, r2, t2, u2, i2 = graded.step(wheels)
        keep = [k for k in range(13) if k not in (5, 6)]
        assert np.array_equal(o1[:, keep], o2[:, keep]), step
        assert np.array_equal(r1, r2) and np.array_equal(t1, t2) and np.array_equal(u1, u2), step
        assert np.array_equal(i1["signals"], i2["signals"]), step
        for k in range(n):
            x1, x2 = discrete._session.pose(k), graded._session.pose(k)
            assert x1 == x2, (step, k)
        ends += int((t1 | u1).sum())
    assert ends > 5, ends


def test_wheels_are_snapped_to_the_grid_and_shown():
    envs = NavVectorEnv(3, world=near(), action_type="wheels", max_decisions=250, v_low=-0.2, v_high=0.3)
    envs.reset(seed=0)
    given = np.array([[1.0, -1.0], [0.0, 0.5], [5.0, -7.0]], dtype=np.float32)
    obs, *_ = envs.step(given)
    lo, hi = -0.2, 0.3
    level = np.rint((np.clip(given.astype(np.float64), -1, 1) + 1) * WHEEL_LEVELS / 2)
    speeds = (lo + (hi - lo) * level / WHEEL_LEVELS).astype(np.float32)
    assert np.array_equal(obs[:, 5:7], speeds)
    assert np.array_equal(obs[2, 5:7], obs[0, 5:7])  # clipped to the box
    envs.close()


def test_wheels_of_any_dtype_and_layout_move_alike():
    # float32 as the Box gives them, float64, Fortran order, a strided view and whole numbers:
    # the native step snaps each as NumPy's rint would, a half to the even level.
    n, lo, hi = 8, -0.2, 0.3
    given = np.random.default_rng(3).uniform(-1.5, 1.5, (60, n, 2))
    given[:, 0] = [1 / WHEEL_LEVELS - 1, 3 / WHEEL_LEVELS - 1]  # levels 0.5 and 1.5

    def run(form, actions):
        envs = NavVectorEnv(n, world=near(), action_type="wheels", max_decisions=250, v_low=lo, v_high=hi)
        envs.reset(seed=list(range(n)))
        steps = [tuple(x.tobytes() for x in envs.step(form(a))[:2]) for a in actions]
        envs.close()
        return steps

    single = run(lambda a: a.astype(np.float32), given)
    assert run(lambda a: a.astype(np.float32).astype(np.float64), given) == single
    assert run(lambda a: np.asfortranarray(a.astype(np.float32)), given) == single
    assert run(lambda a: np.repeat(a.astype(np.float32), 2, axis=0)[::2], given) == single
    whole = np.clip(np.rint(given), -1, 1)
    assert run(lambda a: a.astype(np.int32), whole) == run(lambda a: a, whole)
    obs = np.frombuffer(single[0][0], dtype=np.float32).reshape(n, -1)
    level = np.rint((np.clip(given[0, 0], -1, 1) + 1) * WHEEL_LEVELS / 2)
    assert level.tolist() == [0, 2]
    assert np.array_equal(obs[0, 5:7], (lo + (hi - lo) * level / WHEEL_LEVELS).astype(np.float32))


@pytest.mark.parametrize("action_type", ["wheels", "graded"])
def test_the_batched_action_space_samples_as_gymnasium_does(action_type):
    # The VectorEnv's Box samples in one pass: Gymnasium's own values, seed for seed.
    from gymnasium.vector.utils import batch_space

    envs = NavVectorEnv(64, world=near(), action_type=action_type, levels=7)
    assert isinstance(envs.action_space, gymnasium.spaces.Box)
    reference = batch_space(envs.single_action_space, 64)
    assert envs.action_space == reference
    for seed in range(10):
        envs.action_space.seed(seed)
        reference.seed(seed)
        for _ in range(3):
            ours, theirs = envs.action_space.sample(), reference.sample()
            assert ours.dtype == theirs.dtype and ours.shape == theirs.shape
            assert ours.tobytes() == theirs.tobytes()
            assert envs.action_space.contains(ours)
    envs.close()


def test_bad_actions_and_types_are_refused_with_the_keyword_named():
    with pytest.raises(ValueError, match="action_type"):
        NavVectorEnv(2, world=near(), action_type="continuous")
    with pytest.raises(ValueError, match="retreat"):
        NavVectorEnv(2, world=near(), action_type="wheels", retreat=True)
    with pytest.raises(ValueError, match="levels"):
        NavVectorEnv(2, world=near(), action_type="graded", levels=1)
    wheels = NavVectorEnv(2, world=near(), action_type="wheels")
    wheels.reset(seed=0)
    with pytest.raises(ValueError, match=r"actions\[1\]"):
        wheels.step(np.array([[0.0, 0.0], [np.nan, 0.0]]))
    with pytest.raises(ValueError, match="shape"):
        wheels.step(np.zeros(2))
    graded = NavVectorEnv(2, world=near(), action_type="graded", levels=3)
    graded.reset(seed=0)
    with pytest.raises(ValueError, match=r"actions\[0\] is \[3, 0\]"):
        graded.step(np.array([[3, 0], [0, 0]]))
    with pytest.raises(ValueError, match=r"actions\[1\] is \[0, -1\]"):
        graded.step(np.array([[0, 0], [0, -1]], dtype=np.int64))
    with pytest.raises(ValueError, match=r"actions\[1\] is \[0, 4\]"):
        graded.step(np.array([[0, 0], [0, 4]], dtype=np.uint8))
    with pytest.raises(ValueError, match=r"actions\[0\] is \[inf, 0.0\], not two finite"):
        wheels.step(np.array([[np.inf, 0.0], [0.0, 0.0]], dtype=np.float32))
    with pytest.raises(ValueError, match="float32 or float64"):
        wheels._session.step_speeds(np.zeros((2, 2), dtype=np.int32), WHEEL_LEVELS, None)

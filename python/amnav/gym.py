"""amnav as a Gymnasium environment: your agent drives the robots.

``NavVectorEnv`` is a native :class:`gymnasium.vector.VectorEnv` over the engine's stepping
session: every call steps all environments at once in Rust, with the GIL released, into
buffers allocated once. ``NavEnv`` is one environment of it, a :class:`gymnasium.Env`.
Both are registered as ``amnav/Nav-v0``::

    import gymnasium, amnav.gym
    envs = gymnasium.make_vec("amnav/Nav-v0", num_envs=4096, world="forest", worlds=(0, 1000))
    env = gymnasium.make("amnav/Nav-v0", world="sparse6")

What an agent sees (``OBSERVATION_FIELDS``, float32): the three sonar readings (m, the sensor
range when nothing is hit), the distance (m) and the rotational difference (radians, in
(-pi, pi], positive when the target is to the left) to the target, the wheel speeds of the
newest move not undone (m/s, 0 at an episode's start), and the situation bits OL, OF, OR, NO,
TL, TR that the memory uses (+1 or -1; TL = TR = -1 while the target is hidden). They are
computed from the fixed-point state the same way on every backend.

What it does: ``action_type="discrete"`` (the default), ``Discrete(4)``: the four actions of
the model in its order, (+,+), (+,-), (-,+), (-,-), the first sign the left wheel's (+:
``v_high``, -: ``v_low``). ``"wheels"``: ``Box(-1, 1, (2,))``, the left and right wheel speeds
over the range from the slower of ``v_low`` and ``v_high`` (-1) to the faster (+1), snapped to
``WHEEL_LEVELS`` steps (rounding half to even) on entry, so that every backend moves by the same
fixed-point move. ``"graded"``: ``MultiDiscrete([L, L])``, ``levels=L`` speeds a wheel over the
same range. Under these two the observation's wheel speeds are the ones given last (0 at an
episode's start), and the retreat is not offered (it undoes the four actions' moves). The
world's physics are the model's: a colliding move is not applied and counts as a collision.

Rewards and ends: the model's signals are reported every step in ``infos["signals"]``
(reward, obstacle, target and stall punishment, collision, retreat, contact, as 0/1 columns); the
scalar reward is ``reached * 10 + reward * 0.1 - obstacle * 1 - target * 0.1 - stall * 0.5``
(weights as ``reward_weights``, each finite and at most ``MAX_REWARD_WEIGHT`` in magnitude).
The rewards are float32, as the observations are (Gymnasium's own ``SyncVectorEnv`` gives
float64 of the same values). Reaching the target terminates; ``max_decisions`` truncates.

Episodes and seeds: environment i's episode e runs in world ``H(seed_i, e) mod n`` of the n
worlds (``worlds=(A, B)`` of a family) and draws its random streams from the same key, so an
episode is the same for any number of environments, any order of resets and either backend.

Many robots: with ``robots=R`` (or worlds that list R robots) each world holds R robots, each a
body in the others' sonar (``docs/robots.md``), and the environments are worlds x robots: rows
``g R .. g R + R - 1`` are one world's robots, robot 0 first, so ``num_envs`` is a multiple of R.
A world's robots begin their episode together (keyed by its robot 0's seed, and reset together)
and the episode ends for the world when all of them are done: then each of its rows terminates
(its robot reached its target) or is truncated (it did not), in the same step. Meanwhile a row
whose robot is done waits: its action is ignored, its observation stays its last, its reward is
0. Every step's ``infos`` then say each row's ``world`` (an index into the session's worlds),
``robot`` and ``done`` (its robot's episode is over); ``infos["signals"]`` has a ``contact``
column, a move refused because it met another robot. ``amnav.pettingzoo`` gives one world's
robots as a PettingZoo ``ParallelEnv``.
"""

from __future__ import annotations

import collections
import contextlib
import os
import threading
from typing import Any, Optional, Sequence, Tuple, Union

import gymnasium
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from . import Family, World, _amnav, _native_options, _settings, _worlds

#: What each float of an observation is, in order (declared once, in the engine).
OBSERVATION_FIELDS = tuple(_amnav.OBSERVATION_FIELDS)
#: The columns of ``infos["signals"]``.
SIGNALS = tuple(_amnav.SIGNALS)
#: Pixels on the long side of a rendered frame (from MIN_RENDER_SIZE to MAX_RENDER_SIZE).
#: The steps of the wheel speed range a ``"wheels"`` action is snapped to.
WHEEL_LEVELS = 1024
ACTION_TYPES = ("discrete", "wheels", "graded")
RENDER_SIZE = 400
MIN_RENDER_SIZE = 64
MAX_RENDER_SIZE = 4096
#: The most points of environment 0's path a frame draws: its newest.
RENDER_TRAIL = 20000
DEFAULT_REWARD_WEIGHTS = {"reached": 10.0, "reward": 0.1, "obstacle": -1.0, "target": -0.1, "stall": -0.5}
_STATS = ("world", "decisions", "path_length_m", "obstacle_punishments", "target_punishments",
          "stall_punishments", "collisions", "retreats")


def _world_list(world: Any, worlds: Optional[Tuple[int, int]], robots: Optional[int] = None) -> list:
    """The session's worlds: ``world`` as ``amnav.run`` takes it, or worlds A..B of a family
    (a ``Family``, a family file, or a shipped family's name, such as ``forest``), drawn with
    ``robots`` robots each when given."""
    if worlds is None:
        if isinstance(world, Family):
            raise ValueError("worlds: a family needs a range of its worlds, worlds=(A, B)")
        return _worlds(world)
    try:
        start, stop = (int(v) for v in worlds)
    except (TypeError, ValueError):
        raise ValueError(f"worlds: a pair (A, B) of world indices was expected, not {worlds!r}") from None
    if not 0 <= start < stop:
        raise ValueError(f"worlds: ({start}, {stop}) names no world")
    # A family file, or the name of a shipped family (from any folder).
    family = world if isinstance(world, Family) else Family.load(os.fspath(world))
    if robots is not None:
        family = family.with_robots(robots)
    return family.worlds(start, stop)


#: The largest weight ``reward_weights`` takes, in magnitude: rewards stay finite in float32.
MAX_REWARD_WEIGHT = 1e6


def _weights(given: Optional[dict]) -> Tuple[float, float, float, float, float]:
    w = dict(DEFAULT_REWARD_WEIGHTS)
    if given is not None and not isinstance(given, dict):
        raise TypeError(f"reward_weights: a dict of weights by name was expected, not {given!r}")
    for key, value in (given or {}).items():
        if key not in w:
            raise ValueError(f"reward_weights: no weight is called `{key}` (the weights: {', '.join(w)})")
        if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
            raise TypeError(f"reward_weights[{key!r}]: {value!r} is not a number")
        try:
            weight = float(value)
        except OverflowError:
            # An integer beyond every float: refused as any weight too large is.
            weight = float("inf")
        if not np.isfinite(weight) or abs(weight) > MAX_REWARD_WEIGHT:
            raise ValueError(
                f"reward_weights[{key!r}]: {value!r} is not a finite weight of at most {MAX_REWARD_WEIGHT:g} in magnitude"
            )
        w[key] = weight
    return (w["reached"], w["reward"], w["obstacle"], w["target"], w["stall"])


def _seeds(seed: Any, n: int) -> Optional[list]:
    """``reset``'s ``seed``: None, an int (environment i gets ``seed + i``) or one int per
    environment; anything else is refused naming the keyword."""
    def whole(value: Any, name: str) -> int:
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
            raise TypeError(f"{name}: {value!r} is not a seed (a whole number from 0 to 4294967295)")
        if not 0 <= int(value) <= 0xFFFFFFFF:
            raise ValueError(f"{name}: {int(value)} is not a seed (a whole number from 0 to 4294967295)")
        return int(value)

    if seed is None:
        return None
    if isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
        first = whole(seed, "seed")
        seeds = [first + i for i in range(n)]
        if seeds[-1] > 0xFFFFFFFF:
            raise ValueError(f"seed: {first} + {n - 1} passes the last seed, 4294967295")
        return seeds
    if isinstance(seed, (str, bytes)) or not hasattr(seed, "__len__"):
        raise TypeError(f"seed: {seed!r} is neither a seed nor a sequence of {n} seeds")
    seeds = [whole(s, f"seed[{i}]") for i, s in enumerate(seed)]
    if len(seeds) != n:
        raise ValueError(f"seed: {len(seeds)} seeds for {n} environments")
    return seeds


def _count(name: str, value: Any) -> Optional[int]:
    """An optional whole number of at least 1 (``threads``)."""
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise ValueError(f"{name}: must be a whole number of at least 1, not {value!r}")
    return int(value)


def _word(name: str, value: Any) -> str:
    """A keyword whose value is one of a few words (``backend``, ``gpu_api``, ``preset``)."""
    if not isinstance(value, str):
        raise TypeError(f"{name}: a name was expected, not {value!r}")
    return value


def _mode(mode: Union[str, AutoresetMode]) -> AutoresetMode:
    if isinstance(mode, AutoresetMode):
        return mode
    # Gymnasium's names (NextStep, ...) or the snake-case ones (next_step, ...).
    key = str(mode).replace("_", "").lower()
    for m in AutoresetMode:
        if m.value.lower() == key:
            return m
    names = ", ".join(m.value for m in AutoresetMode)
    raise ValueError(f"autoreset_mode: {mode!r} is not one of {names} (or next_step, same_step, disabled)")


def _space(session) -> spaces.Box:
    diagonal, sensor_range, v_high, v_low = session.bounds
    speed = max(abs(v_high), abs(v_low))
    low = np.array([0, 0, 0, 0, -np.pi, -speed, -speed] + [-1] * 6, dtype=np.float32)
    high = np.array([sensor_range] * 3 + [diagonal, np.pi, speed, speed] + [1] * 6, dtype=np.float32)
    return spaces.Box(low, high, dtype=np.float32)


class _BatchBox(spaces.Box):
    """The batched action space of the ``"wheels"`` and ``"graded"`` actions: Gymnasium's
    own batched Box, whose :meth:`sample` draws the same values from the same generator in one
    pass. Every bound is finite, so Gymnasium's four masked passes reduce to its uniform one,
    and every environment's bounds are the same, so that one takes them as two numbers (found
    once, as Gymnasium finds which bounds are finite once)."""

    def __init__(self, *args: Any, **kwargs: Any):
        super().__init__(*args, **kwargs)
        # As Gymnasium: uniform over [low, high), integer levels over [low, high + 1).
        high = self.high if self.dtype.kind == "f" else self.high.astype(np.int64) + 1
        lo, hi = self.low.flat[0], high.flat[0]
        same = self.is_bounded("both") and bool((self.low == lo).all() and (high == hi).all())
        self._bounds = (float(lo), float(hi)) if same else None

    def sample(self, mask: None = None, probability: None = None) -> np.ndarray:
        if mask is not None or probability is not None or self._bounds is None:
            return super().sample(mask, probability)
        lo, hi = self._bounds
        u = self.np_random.uniform(low=lo, high=hi, size=self.shape)
        if self.dtype.kind == "f":
            return u.astype(self.dtype)
        # Floored (from a bound of 0 or more the cast truncates alike), and kept within the
        # bounds, which a draw rounded up to high + 1 would pass.
        levels = (u if lo >= 0 else np.floor(u)).astype(self.dtype)
        return np.clip(levels, self.low.flat[0], self.high.flat[0], out=levels)


def _batch_actions(single: spaces.Space, n: int) -> spaces.Space:
    """``n`` environments' actions of ``single``: Gymnasium's batched space, a Box of the
    wheels or levels as a :class:`_BatchBox`."""
    batched = batch_space(single, n)
    if type(batched) is spaces.Box:
        return _BatchBox(batched.low, batched.high, dtype=batched.dtype, seed=batched.np_random)
    return batched


class NavVectorEnv(VectorEnv):
    """``num_envs`` robots in ``world`` (a World, a world file, a shipped name, a family file
    or a shipped family's name with ``worlds=(A, B)``), each driven by the agent's actions.

    ``autoreset_mode`` is Gymnasium's: ``next_step`` (the default: the step after an episode's
    end resets it), ``same_step`` (reset within the step, the last observation in
    ``infos["final_obs"]``) or ``disabled`` (``reset(options={"reset_mask": mask})``).
    ``retreat`` applies the model's retreat after a punishment to the agent's moves too.
    ``robots``, ``arrived`` (``stay`` or ``leave``) and ``shared_memory`` put several robots in
    each world, as ``amnav.run`` does: the rows are then worlds x robots (see the module).
    ``backend`` is ``cpu``, ``gpu`` or ``auto``; every other keyword is a model parameter.
    ``num_envs=None`` is one world's robots, a row each.
    ``copy=False`` (as Gymnasium's ``SyncVectorEnv(copy=False)``) makes ``reset`` and ``step``
    return the environment's own arrays of observations, rewards, terminated and truncated:
    the same objects every call, overwritten by the next; ``copy=True`` (the default) returns a
    copy of each.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 50, "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(
        self,
        num_envs: Optional[int] = 16,
        *,
        world: Any = "sparse6",
        worlds: Optional[Tuple[int, int]] = None,
        preset: str = "default",
        backend: str = "cpu",
        gpu_api: str = "auto",
        retreat: bool = False,
        autoreset_mode: Union[str, AutoresetMode] = AutoresetMode.NEXT_STEP,
        reward_weights: Optional[dict] = None,
        render_mode: Optional[str] = None,
        threads: Optional[int] = None,
        robots: Optional[int] = None,
        arrived: str = "stay",
        shared_memory: bool = False,
        copy: bool = True,
        action_type: str = "discrete",
        levels: int = 5,
        **params: object,
    ):
        if num_envs is not None:
            if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
                raise ValueError(f"num_envs: must be a whole number of at least 1, not {num_envs!r}")
            if num_envs > _amnav.MAX_ENVS:
                raise ValueError(f"num_envs: {num_envs} is more than {_amnav.MAX_ENVS} environments")
        if action_type not in ACTION_TYPES:
            raise ValueError(f"action_type: {action_type!r} is not one of {', '.join(map(repr, ACTION_TYPES))}")
        if isinstance(levels, bool) or not isinstance(levels, (int, np.integer)) or not 2 <= levels <= WHEEL_LEVELS + 1:
            raise ValueError(f"levels: must be a whole number from 2 to {WHEEL_LEVELS + 1}, not {levels!r}")
        if action_type != "discrete" and retreat:
            raise ValueError(
                f"retreat: the retreat undoes the four actions' moves; with action_type={action_type!r} it is not offered"
            )
        #: ``discrete``, ``wheels`` or ``graded``.
        self.action_type = action_type
        self._denominator = WHEEL_LEVELS if action_type == "wheels" else int(levels) - 1
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode: {render_mode!r} is not one of None, 'rgb_array'")
        self.autoreset_mode = _mode(autoreset_mode)
        self.metadata = {**self.metadata, "autoreset_mode": self.autoreset_mode}
        self.render_mode = render_mode
        if world is None:
            raise TypeError("world: a World, a world file, a shipped name or a family was expected, not None")
        robot_count = _count("robots", robots)
        self._worlds = _world_list(world, worlds, robot_count)
        # num_envs=None: one world's robots, a row each (a world that lists its own keeps them).
        first = self._worlds[0].robots
        self.num_envs = int(num_envs) if num_envs is not None else (first if first > 1 else robot_count or 1)
        # Until the first reset says otherwise, environment i has seed i.
        # `run`'s options the session shares with it, read by the library as a run reads them.
        options = {
            "preset": _word("preset", preset),
            "set": _settings(params),
            "backend": _word("backend", backend),
            "gpu_api": _word("gpu_api", gpu_api),
            "threads": _count("threads", threads),
            "robots": robot_count,
            "arrived": _word("arrived", arrived),
            "shared_memory": bool(shared_memory),
        }
        self._session = _amnav.NativeSession(
            self._worlds, list(range(self.num_envs)), _native_options(_amnav.RUN_FIELDS, options),
            bool(retreat), _weights(reward_weights),
        )
        #: The robots of each world: rows ``g R .. g R + R - 1`` are one world's.
        self.robots = self._session.robots
        # One thread at a time steps an environment.
        self._in_use = threading.Lock()
        # Each world's shortest path for each of its robots: [world, robot].
        self._shortest = np.array(self._session.shortest_paths, dtype=np.float64).reshape(-1, self.robots)
        self.single_observation_space = _space(self._session)
        self.single_action_space = {
            "discrete": spaces.Discrete(4),
            "wheels": spaces.Box(-1.0, 1.0, (2,), dtype=np.float32),
            "graded": spaces.MultiDiscrete([int(levels), int(levels)]),
        }[action_type]
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = _batch_actions(self.single_action_space, self.num_envs)
        n = self.num_envs
        self._out = (
            np.zeros((n, len(OBSERVATION_FIELDS)), dtype=np.float32),
            np.zeros(n, dtype=np.float32),
            np.zeros(n, dtype=bool),
            np.zeros(n, dtype=bool),
            np.zeros((n, len(SIGNALS)), dtype=np.uint8),
            np.zeros((n, len(_STATS)), dtype=np.float64),
            np.zeros(n, dtype=bool),
            np.zeros(n, dtype=bool),
        )
        names = ("obs", "rewards", "terminated", "truncated", "signals", "stats", "done", "reached")
        # Bound once: every native call writes straight into these arrays.
        self._session.bind(dict(zip(names, self._out)))
        # Each row's world and robot, for the infos of worlds of several robots.
        self._rows = {"world": np.zeros(n, dtype=np.int64), "robot": np.arange(n, dtype=np.int64) % self.robots}
        self._autoreset = np.zeros(n, dtype=bool)
        self._ended = np.zeros(n, dtype=bool)
        self.copy = bool(copy)
        # Under copy=False and same-step autoreset, the step's rewards and ends, kept from the
        # reset that follows them in the same call.
        self._held = (np.zeros(n, dtype=np.float32), np.zeros(n, dtype=bool), np.zeros(n, dtype=bool))
        self._closed = False
        # Environment 0's path in its episode so far, for render(): its newest points.
        self._trail: collections.deque = collections.deque(maxlen=RENDER_TRAIL)
        self._first_episode = 0
        self._first_decisions = 0

    # -- Gymnasium's API ------------------------------------------------------------------

    def reset(self, *, seed: Union[int, Sequence[int], None] = None, options: Optional[dict] = None):
        """Resets every environment (or those of ``options["reset_mask"]``). ``seed`` is an
        int (environment i gets ``seed + i``) or one per environment; without one, each
        environment goes on to its next episode."""
        self._check_open()
        n = self.num_envs
        mask = None
        if options and "reset_mask" in options:
            mask = np.asarray(options["reset_mask"])
            if mask.dtype != np.bool_ or mask.shape != (n,):
                raise ValueError(
                    f"reset_mask: a bool array of shape ({n},) was expected, not {mask.dtype} {mask.shape}"
                )
        seeds = _seeds(seed, n)
        with self._exclusive():
            self._session.reset(None if mask is None else np.ascontiguousarray(mask), seeds)
            self._session.episode_worlds(self._rows["world"])
        if mask is None:
            self._autoreset[:] = False
        else:
            self._autoreset[mask] = False
        if mask is None or mask[0]:
            self._track(began=True, reseeded=seeds is not None)
        return self._give(self._out[0]), self._robot_infos()

    def _give(self, array: np.ndarray) -> np.ndarray:
        """An array as a call returns it: a copy, or under ``copy=False`` the array itself."""
        return array.copy() if self.copy else array

    def _give_info(self, array: np.ndarray) -> np.ndarray:
        """An array of the infos: as :meth:`_give`, but a copy under same-step autoreset, whose
        reset in the same call overwrites the environment's own."""
        return array if not self.copy and self.autoreset_mode != AutoresetMode.SAME_STEP else array.copy()

    def step(self, actions):
        self._check_open()
        actions = self._actions(actions)
        obs, rewards, terminated, truncated, signals, stats = self._out[:6]
        # Under next-step autoreset the environments whose episode ended last step begin their
        # next one in the same native call, their action ignored, as Gymnasium's vector envs do.
        next_step = self.autoreset_mode == AutoresetMode.NEXT_STEP and self._autoreset.any()
        if self.autoreset_mode == AutoresetMode.DISABLED and self._autoreset.any():
            i = int(np.flatnonzero(self._autoreset)[0])
            raise RuntimeError(
                f"environment {i}'s episode has ended: with autoreset_mode='disabled', reset it "
                "(reset(options={'reset_mask': mask})) before stepping it again"
            )
        with self._exclusive():
            reset = self._autoreset if next_step else None
            if self.action_type == "discrete":
                self._session.step(actions, reset)
            elif self.action_type == "graded":
                self._session.step_wheels(actions, self._denominator, reset)
            else:
                self._session.step_speeds(actions, self._denominator, reset)
            if next_step:
                self._session.episode_worlds(self._rows["world"])
        began = bool(next_step and self._autoreset[0])
        # What the step gave back, before a same-step reset overwrites the buffers.
        result = [self._give(a) for a in (obs, rewards, terminated, truncated)]
        if not self.copy and self.autoreset_mode == AutoresetMode.SAME_STEP:
            # Arrays of their own, which the same-step reset below leaves as the step made them.
            for held, given in zip(self._held, result[1:]):
                np.copyto(held, given)
            result[1:] = self._held
        ended = np.logical_or(terminated, truncated, out=self._ended)
        infos = {"signals": self._give_info(signals), **self._robot_infos()}
        if ended.any():
            infos.update(self._episode_infos(ended, terminated, stats))
        if self.autoreset_mode == AutoresetMode.SAME_STEP and ended.any():
            final = obs.copy()
            with self._exclusive():
                self._session.reset(ended, None)
                self._session.episode_worlds(self._rows["world"])
            result[0] = self._give(obs)
            final_obs = np.full(self.num_envs, None, dtype=object)
            for i in np.flatnonzero(ended):
                final_obs[i] = final[i]
            infos["final_obs"] = final_obs
            infos["_final_obs"] = ended.copy()
            infos["final_info"] = {k: v for k, v in infos.items() if k not in ("final_obs", "_final_obs")}
            infos["_final_info"] = ended.copy()
            began = bool(ended[0])
        np.copyto(self._autoreset, ended)
        self._track(began=began)
        return result[0], result[1], result[2], result[3], infos

    def render(self):
        """Environment 0 as ``trajectory.png`` draws a frame (its world, its path in this
        episode, its sonar cones, its disc and heading, and its world's other robots each in
        its colour): an RGB array (height, width, 3)."""
        self._check_open()
        if self.render_mode != "rgb_array":
            return None
        size = RENDER_SIZE
        if isinstance(size, bool) or not isinstance(size, (int, np.integer)) or not MIN_RENDER_SIZE <= size <= MAX_RENDER_SIZE:
            raise ValueError(
                f"amnav.gym.RENDER_SIZE: {size!r} is not a whole number of pixels from {MIN_RENDER_SIZE} to {MAX_RENDER_SIZE}"
            )
        readings = [float(v) for v in self._out[0][0, :3]]
        caption = f"environment 0, episode {self._first_episode}, decision {self._first_decisions}"
        return self._session.frame(0, readings, list(self._trail), caption, int(size))

    def _track(self, began: bool, reseeded: bool = False):
        """Follows environment 0 for render(): its position after this call."""
        if self.render_mode is None:
            return
        if began:
            self._trail.clear()
            self._first_episode = 0 if reseeded else self._first_episode + 1
            self._first_decisions = 0
        else:
            self._first_decisions += 1
        x, y, _ = self._session.pose(0)
        self._trail.append((x, y))

    def close_extras(self, **kwargs):
        if not self._closed:
            self._session.close()
            self._closed = True

    # -- helpers ----------------------------------------------------------------------------

    @property
    def backend(self) -> str:
        """``cpu`` or ``gpu``."""
        self._check_open()
        return self._session.backend

    @property
    def decisions(self) -> int:
        """Decisions made so far, over all environments."""
        self._check_open()
        return self._session.decisions

    def _check_open(self):
        if self._closed:
            raise RuntimeError("the environment is closed")

    @contextlib.contextmanager
    def _exclusive(self):
        """Holds the environment for one call: a second thread's call at the same time is
        refused rather than left to the native session's borrow checker."""
        if not self._in_use.acquire(blocking=False):
            raise RuntimeError(
                "the environment is being stepped by another thread: an environment is used by one thread at a time "
                "(give each thread environments of its own)"
            )
        try:
            yield
        finally:
            self._in_use.release()

    def _actions(self, actions) -> np.ndarray:
        if self.action_type != "discrete":
            return self._wheel_levels(actions)
        a = np.asarray(actions)
        if a.shape != (self.num_envs,):
            raise ValueError(f"actions: an array of shape ({self.num_envs},) was expected, not {a.shape}")
        if a.dtype == np.int64 and a.flags.c_contiguous:
            # The native step names the first action out of range itself.
            return a
        if not np.issubdtype(a.dtype, np.integer):
            raise ValueError(f"actions: integer actions 0..3 were expected, not dtype {a.dtype}")
        # Checked in the actions' own type, so that no value wraps before it is named.
        bad = np.flatnonzero((a < 0) | (a > 3))
        if bad.size:
            i = int(bad[0])
            raise ValueError(f"actions[{i}] is {a[i].item()}, not one of the actions 0, 1, 2, 3")
        return np.ascontiguousarray(a, dtype=np.int64)

    def _wheel_levels(self, actions) -> np.ndarray:
        """The ``"graded"`` actions as each wheel's level, 0 to the last, or the ``"wheels"``
        actions as float32 or float64 speeds, which the native step clips to the box and snaps
        to the grid (a half to the even level, as ``np.rint``), naming the first that is not
        finite."""
        a = np.asarray(actions)
        n = self.num_envs
        if a.shape != (n, 2):
            raise ValueError(f"actions: an array of shape ({n}, 2) was expected, not {a.shape}")
        if self.action_type == "graded":
            if a.dtype == np.int64:
                # The native step names the first pair out of range itself.
                return a
            if not np.issubdtype(a.dtype, np.integer):
                raise ValueError(f"actions: integer levels 0..{self._denominator} were expected, not dtype {a.dtype}")
            # Checked in the actions' own type, so that no value wraps before it is named.
            bad = np.flatnonzero(((a < 0) | (a > self._denominator)).any(axis=1))
            if bad.size:
                i = int(bad[0])
                raise ValueError(f"actions[{i}] is {a[i].tolist()}, not two levels from 0 to {self._denominator}")
            return a.astype(np.int64)
        if not np.issubdtype(a.dtype, np.number) or np.issubdtype(a.dtype, np.complexfloating):
            raise ValueError(f"actions: wheel speeds from -1 to 1 were expected, not dtype {a.dtype}")
        if a.dtype in (np.float32, np.float64):
            return a
        return a.astype(np.float64)

    def _robot_infos(self) -> dict:
        """Each row's world, robot and whether its robot is done, for worlds of several robots
        (nothing for a robot alone)."""
        if self.robots == 1:
            return {}
        give = self._give_info
        return {"world": give(self._rows["world"]), "robot": give(self._rows["robot"]), "done": give(self._out[6])}

    def _episode_infos(self, ended, terminated, stats) -> dict:
        world = stats[:, 0].astype(np.int64)
        length = stats[:, 2]
        shortest = self._shortest[world, self._rows["robot"]]
        success = terminated.astype(np.float64)
        spl = np.where(terminated, shortest / np.maximum(shortest, np.maximum(length, 1e-12)), 0.0)
        episode = {
            "success": success,
            "spl": np.nan_to_num(spl),
            "decisions": stats[:, 1].astype(np.int64),
            "punishments": (stats[:, 3] + stats[:, 4] + stats[:, 5]).astype(np.int64),
            "collisions": stats[:, 6].astype(np.int64),
            "world": world,
        }
        out = {}
        for key, value in episode.items():
            out[key] = np.where(ended, value, np.zeros_like(value))
            out["_" + key] = ended.copy()
        return {"episode_stats": out, "_episode_stats": ended.copy()}


class NavEnv(gymnasium.Env):
    """One robot: a :class:`NavVectorEnv` of one environment, as a :class:`gymnasium.Env`."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 50}

    def __init__(self, render_mode: Optional[str] = None, **kwargs):
        kwargs.pop("num_envs", None)
        # One world's robots, then refused unless that is one robot.
        self._vec = NavVectorEnv(None, render_mode=render_mode, autoreset_mode=AutoresetMode.DISABLED, **kwargs)
        if self._vec.robots > 1:
            self._vec.close()
            raise ValueError(
                "robots: NavEnv is one robot; for worlds of several robots use NavVectorEnv(num_envs=k * R, robots=R) "
                "or amnav.pettingzoo.parallel_env(robots=R)"
            )
        self.render_mode = render_mode
        self.observation_space = self._vec.single_observation_space
        self.action_space = self._vec.single_action_space

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        super().reset(seed=seed)
        obs, _ = self._vec.reset(seed=seed)
        return obs[0], {}

    def step(self, action):
        if self._vec.action_type != "discrete":
            obs, rewards, terminated, truncated, infos = self._vec.step(np.asarray([action]))
            return self._one(obs, rewards, terminated, truncated, infos)
        a = np.asarray([action])
        if a.shape != (1,) or not np.issubdtype(a.dtype, np.integer):
            raise ValueError(f"action: one of the actions 0, 1, 2, 3 was expected, not {action!r}")
        if not 0 <= a[0] <= 3:
            raise ValueError(f"action: {a[0].item()} is not one of the actions 0, 1, 2, 3")
        return self._one(*self._vec.step(a))

    @staticmethod
    def _one(obs, rewards, terminated, truncated, infos):
        """The vector env's step of one environment, as a single env gives it."""
        info = {"signals": dict(zip(SIGNALS, (int(v) for v in infos["signals"][0])))}
        if "episode_stats" in infos:
            info["episode"] = {k: v[0].item() for k, v in infos["episode_stats"].items() if not k.startswith("_")}
        return obs[0], float(rewards[0]), bool(terminated[0]), bool(truncated[0]), info

    def render(self):
        return self._vec.render()

    def close(self):
        self._vec.close()


def register() -> None:
    """Registers ``amnav/Nav-v0`` with Gymnasium (done when ``amnav.gym`` is imported)."""
    if "amnav/Nav-v0" not in gymnasium.registry:
        gymnasium.register(
            id="amnav/Nav-v0",
            entry_point="amnav.gym:NavEnv",
            vector_entry_point="amnav.gym:NavVectorEnv",
        )


register()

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

What it does: ``Discrete(4)``, the four actions of the model in its order, (+,+), (+,-),
(-,+), (-,-), the first sign the left wheel's (+: ``v_high``, -: ``v_low``). The world's
physics are the model's: a colliding move is not applied and counts as a collision.

Rewards and ends: the model's signals are reported every step in ``infos["signals"]``
(reward, obstacle, target and stall punishment, collision, retreat, as 0/1 columns); the
scalar reward is ``reached * 10 + reward * 0.1 - obstacle * 1 - target * 0.1 - stall * 0.5``
(weights as ``reward_weights``). Reaching the target terminates; ``max_decisions`` truncates.

Episodes and seeds: environment i's episode e runs in world ``H(seed_i, e) mod n`` of the n
worlds (``worlds=(A, B)`` of a family) and draws its random streams from the same key, so an
episode is the same for any number of environments, any order of resets and either backend.
"""

from __future__ import annotations

import os
from typing import Any, Optional, Sequence, Tuple, Union

import gymnasium
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from . import Family, World, _amnav, _settings, _worlds

#: What each float of an observation is, in order (declared once, in the engine).
OBSERVATION_FIELDS = tuple(_amnav.OBSERVATION_FIELDS)
#: The columns of ``infos["signals"]``.
SIGNALS = tuple(_amnav.SIGNALS)
#: Pixels on the long side of a rendered frame.
RENDER_SIZE = 400
DEFAULT_REWARD_WEIGHTS = {"reached": 10.0, "reward": 0.1, "obstacle": -1.0, "target": -0.1, "stall": -0.5}
_STATS = ("world", "decisions", "path_length_m", "obstacle_punishments", "target_punishments",
          "stall_punishments", "collisions", "retreats")


def _world_list(world: Any, worlds: Optional[Tuple[int, int]]) -> list:
    """The session's worlds: ``world`` as ``amnav.run`` takes it, or worlds A..B of a family
    (a ``Family``, a family file, or the name of one under ``worlds/families/``)."""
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
    if isinstance(world, Family):
        family = world
    else:
        path = os.fspath(world)
        if not os.path.exists(path) and os.sep not in path and not path.endswith(".toml"):
            path = os.path.join("worlds", "families", path + ".toml")
        family = Family.load(path)
    return family.worlds(start, stop)


def _weights(given: Optional[dict]) -> Tuple[float, float, float, float, float]:
    w = dict(DEFAULT_REWARD_WEIGHTS)
    for key, value in (given or {}).items():
        if key not in w:
            raise ValueError(f"reward_weights: no weight is called `{key}` (the weights: {', '.join(w)})")
        w[key] = float(value)
    return (w["reached"], w["reward"], w["obstacle"], w["target"], w["stall"])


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


class NavVectorEnv(VectorEnv):
    """``num_envs`` robots in ``world`` (a World, a world file, a shipped name, a family file
    or a shipped family's name with ``worlds=(A, B)``), each driven by the agent's actions.

    ``autoreset_mode`` is Gymnasium's: ``next_step`` (the default: the step after an episode's
    end resets it), ``same_step`` (reset within the step, the last observation in
    ``infos["final_obs"]``) or ``disabled`` (``reset(options={"reset_mask": mask})``).
    ``retreat`` applies the model's retreat after a punishment to the agent's moves too.
    ``backend`` is ``cpu``, ``gpu`` or ``auto``; every other keyword is a model parameter.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 50, "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(
        self,
        num_envs: int = 16,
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
        **params: object,
    ):
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ValueError(f"num_envs: must be a whole number of at least 1, not {num_envs!r}")
        if num_envs > _amnav.MAX_ENVS:
            raise ValueError(f"num_envs: {num_envs} is more than {_amnav.MAX_ENVS} environments")
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode: {render_mode!r} is not one of None, 'rgb_array'")
        self.num_envs = int(num_envs)
        self.autoreset_mode = _mode(autoreset_mode)
        self.metadata = {**self.metadata, "autoreset_mode": self.autoreset_mode}
        self.render_mode = render_mode
        self._worlds = _world_list(world, worlds)
        # Until the first reset says otherwise, environment i has seed i.
        self._session = _amnav.NativeSession(
            self._worlds, preset, _settings(params), list(range(self.num_envs)), bool(retreat),
            backend, gpu_api, _weights(reward_weights), threads,
        )
        self._shortest = np.array(self._session.shortest_paths, dtype=np.float64)
        self.single_observation_space = _space(self._session)
        self.single_action_space = spaces.Discrete(4)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        n = self.num_envs
        self._out = (
            np.zeros((n, len(OBSERVATION_FIELDS)), dtype=np.float32),
            np.zeros(n, dtype=np.float32),
            np.zeros(n, dtype=bool),
            np.zeros(n, dtype=bool),
            np.zeros((n, len(SIGNALS)), dtype=np.uint8),
            np.zeros((n, len(_STATS)), dtype=np.float64),
        )
        self._buffers = dict(zip(("obs", "rewards", "terminated", "truncated", "signals", "stats"), self._out))
        self._autoreset = np.zeros(n, dtype=bool)
        self._closed = False
        # Environment 0's path in its episode so far, for render().
        self._trail: list = []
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
        seeds = None
        if seed is not None:
            if isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
                seeds = [int(seed) + i for i in range(n)]
            else:
                seeds = [int(s) for s in seed]
                if len(seeds) != n:
                    raise ValueError(f"seed: {len(seeds)} seeds for {n} environments")
            if any(s < 0 or s > 0xFFFFFFFF for s in seeds):
                raise ValueError("seed: every seed must be from 0 to 4294967295")
        self._session.reset(None if mask is None else np.ascontiguousarray(mask), seeds, self._buffers)
        if mask is None:
            self._autoreset[:] = False
        else:
            self._autoreset[mask] = False
        if mask is None or mask[0]:
            self._track(began=True, reseeded=seeds is not None)
        return self._out[0].copy(), {}

    def step(self, actions):
        self._check_open()
        actions = self._actions(actions)
        obs, rewards, terminated, truncated, signals, stats = self._out
        # Under next-step autoreset the environments whose episode ended last step begin their
        # next one in the same native call, their action ignored, as Gymnasium's vector envs do.
        next_step = self.autoreset_mode == AutoresetMode.NEXT_STEP and self._autoreset.any()
        self._session.step(actions, self._autoreset.copy() if next_step else None, self._buffers)
        began = bool(next_step and self._autoreset[0])
        # What the step gave back, before a same-step reset overwrites the buffers.
        result = [obs.copy(), rewards.copy(), terminated.copy(), truncated.copy()]
        ended = terminated | truncated
        infos = {"signals": signals.copy()}
        if ended.any():
            infos.update(self._episode_infos(ended, terminated, stats))
        if self.autoreset_mode == AutoresetMode.SAME_STEP and ended.any():
            final = result[0]
            self._session.reset(ended.copy(), None, self._buffers)
            result[0] = obs.copy()
            final_obs = np.full(self.num_envs, None, dtype=object)
            for i in np.flatnonzero(ended):
                final_obs[i] = final[i]
            infos["final_obs"] = final_obs
            infos["_final_obs"] = ended.copy()
            infos["final_info"] = {k: v for k, v in infos.items() if k not in ("final_obs", "_final_obs")}
            infos["_final_info"] = ended.copy()
            began = bool(ended[0])
        self._autoreset = ended.copy()
        self._track(began=began)
        return result[0], result[1], result[2], result[3], infos

    def render(self):
        """Environment 0 as ``trajectory.png`` draws a frame (its world, its path in this
        episode, its sonar cones, its disc and heading): an RGB array (height, width, 3)."""
        self._check_open()
        if self.render_mode != "rgb_array":
            return None
        readings = [float(v) for v in self._out[0][0, :3]]
        caption = f"environment 0, episode {self._first_episode}, decision {self._first_decisions}"
        return self._session.frame(0, readings, self._trail, caption, RENDER_SIZE)

    def _track(self, began: bool, reseeded: bool = False):
        """Follows environment 0 for render(): its position after this call."""
        if self.render_mode is None:
            return
        if began:
            self._trail = []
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

    def _actions(self, actions) -> np.ndarray:
        a = np.asarray(actions)
        if a.shape != (self.num_envs,):
            raise ValueError(f"actions: an array of shape ({self.num_envs},) was expected, not {a.shape}")
        if not np.issubdtype(a.dtype, np.integer):
            raise ValueError(f"actions: integer actions 0..3 were expected, not dtype {a.dtype}")
        a = np.ascontiguousarray(a, dtype=np.int64)
        bad = np.flatnonzero((a < 0) | (a > 3))
        if bad.size:
            i = int(bad[0])
            raise ValueError(f"actions[{i}] is {int(a[i])}, not one of the actions 0, 1, 2, 3")
        return a

    def _episode_infos(self, ended, terminated, stats) -> dict:
        world = stats[:, 0].astype(np.int64)
        length = stats[:, 2]
        shortest = self._shortest[world]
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
        self._vec = NavVectorEnv(1, render_mode=render_mode, autoreset_mode=AutoresetMode.DISABLED, **kwargs)
        self.render_mode = render_mode
        self.observation_space = self._vec.single_observation_space
        self.action_space = self._vec.single_action_space

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        super().reset(seed=seed)
        obs, _ = self._vec.reset(seed=seed)
        return obs[0], {}

    def step(self, action):
        a = np.asarray([action])
        if not np.issubdtype(a.dtype, np.integer):
            raise ValueError(f"action: an integer action 0..3 was expected, not {action!r}")
        obs, rewards, terminated, truncated, infos = self._vec.step(a)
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

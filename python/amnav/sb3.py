"""amnav as a stable-baselines3 ``VecEnv``: thousands of robots, one native call a step.

``NavVecEnv`` takes the keywords of :class:`amnav.gym.NavVectorEnv` (``num_envs``, ``world``,
``worlds``, ``action_type``, the model's parameters, ...) and gives SB3's interface over the
same native session, so that a learner of SB3's trains on every environment at once::

    from stable_baselines3 import PPO
    from amnav.sb3 import NavVecEnv
    env = NavVecEnv(num_envs=1024, world="forest", worlds=(0, 30), action_type="wheels")
    model = PPO("MlpPolicy", env, seed=0).learn(200_000)

What an environment sees, does and is rewarded with is what a row of the VectorEnv sees, does
and is rewarded with (``amnav.gym``'s module text). The conventions are SB3's:

- ``step`` returns ``(obs, rewards, dones, infos)``: ``dones`` is terminated or truncated, and
  an environment whose episode ended has already begun its next one, so its row of ``obs`` is
  the new episode's first observation; its info holds ``terminal_observation`` (the last one of
  the old episode) and ``TimeLimit.truncated`` (it ran out of decisions without reaching the
  target), as SB3's own ``DummyVecEnv`` gives them.
- An ended episode's info also holds ``episode`` (``r``, its return; ``l``, its decisions;
  ``t``, seconds since the env was made), which SB3's logger shows as ``ep_rew_mean`` and
  ``ep_len_mean``, and ``is_success`` (it reached the target) for ``success_rate``; the
  engine's own statistics of it are under ``episode_stats`` (``success``, ``spl``,
  ``decisions``, ``punishments``, ``collisions``, ``world``). The step's model signals, one
  row an environment and one column each of ``amnav.gym.SIGNALS``, are ``env.signals`` (an
  info of each environment's would cost more than the engine's step).
- ``seed(s)`` gives environment i the seed ``s + i`` (modulo 2^32, the seeds' range) at the
  next ``reset``, as SB3's VecEnvs do; ``reset`` without one goes on to each environment's next
  episode.

In worlds of several robots (``robots=R``) the rows are worlds x robots, as the VectorEnv's: a
row whose robot is done waits, its reward 0, until its world's episode ends, and only then is
it done for SB3 (its ``episode`` length is its robot's decisions, not the steps it waited).

The arrays ``step`` and ``reset`` return are the caller's own (SB3 keeps the observations it is
given across a step), copied once from the buffers the native session writes into. Rendering
draws environment 0 only (``render_mode="rgb_array"``).
"""

from __future__ import annotations

import time
from typing import Any, List, Optional, Sequence

import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices, VecEnvStepReturn

from .gym import SIGNALS, NavVectorEnv

__all__ = ["NavVecEnv"]

_SEEDS = 1 << 32


class NavVecEnv(VecEnv):
    """``num_envs`` robots driven by an SB3 learner: see the module."""

    def __init__(self, num_envs: Optional[int] = 16, *, render_mode: Optional[str] = None, **kwargs: Any):
        for key in ("autoreset_mode", "copy"):
            if key in kwargs:
                raise TypeError(f"{key}: SB3's VecEnv resets an ended episode within the step, and returns copies")
        self._vec = NavVectorEnv(num_envs, render_mode=render_mode, autoreset_mode="disabled", copy=False, **kwargs)
        # Set before VecEnv's constructor, which asks every environment's render_mode.
        self.render_mode = render_mode
        super().__init__(self._vec.num_envs, self._vec.single_observation_space, self._vec.single_action_space)
        n = self.num_envs
        #: Each environment's return in its episode so far.
        self._returns = np.zeros(n, dtype=np.float64)
        self._actions: Optional[np.ndarray] = None
        #: The last step's model signals: a row an environment, a column each of ``SIGNALS``.
        self.signals = np.zeros((n, len(SIGNALS)), dtype=np.uint8)
        self._began = time.perf_counter()

    # -- SB3's interface ---------------------------------------------------------------------

    def reset(self) -> np.ndarray:
        for i, options in enumerate(self._options):
            if options:
                raise ValueError(f"set_options: environment {i} was given {options!r}; amnav's environments take no reset options")
        given = [int(s) % _SEEDS for s in self._seeds if s is not None]
        seeds = given if len(given) == len(self._seeds) else None
        obs, _ = self._vec.reset(seed=seeds)
        self._reset_seeds()
        self._reset_options()
        self._returns[:] = 0.0
        self.reset_infos = [{} for _ in range(self.num_envs)]
        return obs.copy()

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self) -> VecEnvStepReturn:
        if self._actions is None:
            raise RuntimeError("step_wait: no step_async(actions) is pending")
        actions, self._actions = self._actions, None
        if self._vec.action_type == "discrete":
            # SB3 gives Discrete actions as (n,) or, from some wrappers, (n, 1).
            actions = np.asarray(actions).reshape(self.num_envs) if np.size(actions) == self.num_envs else actions
        obs, rewards, terminated, truncated, infos = self._vec.step(actions)
        rewards = rewards.copy()
        dones = terminated | truncated
        self._returns += rewards
        np.copyto(self.signals, infos["signals"])
        out: List[dict] = [{} for _ in range(self.num_envs)]
        if dones.any():
            ended = np.flatnonzero(dones)
            final = obs[ended].copy()
            stats = infos["episode_stats"]
            now = round(time.perf_counter() - self._began, 6)
            for k, i in enumerate(ended):
                info = out[i]
                info["terminal_observation"] = final[k]
                info["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
                info["is_success"] = bool(terminated[i])
                episode = {key: v[i].item() for key, v in stats.items() if not key.startswith("_")}
                # Its length is its robot's decisions: in a world of several robots, the steps
                # a row waited after its robot was done are not its robot's.
                info["episode"] = {"r": float(self._returns[i]), "l": int(episode["decisions"]), "t": now}
                info["episode_stats"] = episode
            self._returns[ended] = 0.0
            obs, _ = self._vec.reset(options={"reset_mask": dones})
        return obs.copy(), rewards, dones, out

    def close(self) -> None:
        self._vec.close()

    def get_images(self) -> Sequence[Optional[np.ndarray]]:
        """Environment 0's frame (the only one drawn), then None for the others."""
        frame = self._vec.render()
        return [frame] + [None] * (self.num_envs - 1) if frame is not None else [None] * self.num_envs

    def render(self, mode: Optional[str] = None) -> Optional[np.ndarray]:
        """Environment 0's frame, as :meth:`amnav.gym.NavVectorEnv.render` draws it."""
        if mode not in (None, self.render_mode):
            raise ValueError(f"render: mode {mode!r} is not the env's render_mode {self.render_mode!r}")
        return self._vec.render()

    # The environments are rows of one native session: an attribute is the session's, the same
    # for every index, and there is no environment object of each to call or to wrap.

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> List[Any]:
        value = getattr(self._vec, attr_name)
        return [value for _ in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        raise AttributeError(f"set_attr: {attr_name!r} cannot be set; the environments are rows of one native session")

    def env_method(self, method_name: str, *method_args, indices: VecEnvIndices = None, **method_kwargs) -> List[Any]:
        raise AttributeError(f"env_method: {method_name!r} cannot be called; the environments are rows of one native session")

    def env_is_wrapped(self, wrapper_class: type, indices: VecEnvIndices = None) -> List[bool]:
        return [False for _ in self._get_indices(indices)]

    # -- amnav's -----------------------------------------------------------------------------

    @property
    def unwrapped_vector_env(self) -> NavVectorEnv:
        """The Gymnasium VectorEnv this steps (``copy=False``, autoreset disabled)."""
        return self._vec

    @property
    def decisions(self) -> int:
        """Decisions made so far, over all environments."""
        return self._vec.decisions

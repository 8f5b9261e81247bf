"""One world's robots as a PettingZoo ``ParallelEnv``: each robot an agent.

``parallel_env(world=..., robots=R, ...)`` takes the keywords of
:class:`amnav.gym.NavVectorEnv` (but ``num_envs`` and ``autoreset_mode``) and steps one world
of R robots through the same native session::

    from amnav.pettingzoo import parallel_env
    env = parallel_env(world="forest", worlds=(0, 100), robots=4)
    observations, infos = env.reset(seed=0)
    while env.agents:
        actions = {agent: env.action_space(agent).sample() for agent in env.agents}
        observations, rewards, terminations, truncations, infos = env.step(actions)

The agents are ``robot_0`` .. ``robot_{R-1}``, robot 0 first, and what each sees and does is
what a row of the VectorEnv sees and does: the same observation (the others are seen through
the sonar, as the model's robot sees them), the same ``Discrete(4)`` actions and the same
rewards, step for step. An agent's episode ends when its robot does (``terminations``: it
reached its target; ``truncations``: it ran out of decisions), and the agent leaves
``agents``, as PettingZoo's agents do; what its robot then does is the world's ``arrived``
rule (``stay``, an obstacle to the others, or ``leave``). The world's episode is over when
``agents`` is empty; ``reset`` begins the next one, in the next world of the episode keys
(``H(seed, e) mod n`` of the n worlds, as the VectorEnv's robot 0 row).
"""

from __future__ import annotations

import functools
from typing import Any, Dict, Optional

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from .gym import SIGNALS, NavVectorEnv

__all__ = ["NavParallelEnv", "parallel_env"]


class NavParallelEnv(ParallelEnv):
    """The robots of one world, each an agent: see the module."""

    metadata = {"name": "amnav_nav_v0", "render_modes": ["rgb_array"], "render_fps": 50, "is_parallelizable": True}

    def __init__(
        self,
        *,
        world: Any = "sparse6",
        worlds: Any = None,
        robots: Optional[int] = None,
        render_mode: Optional[str] = None,
        **kwargs: Any,
    ):
        for key in ("num_envs", "autoreset_mode"):
            if key in kwargs:
                raise TypeError(f"{key}: a ParallelEnv is one world, whose episodes end when its agents' do")
        self._vec = NavVectorEnv(
            None, world=world, worlds=worlds, robots=robots, render_mode=render_mode,
            autoreset_mode="disabled", **kwargs,
        )
        self.render_mode = render_mode
        self.possible_agents = [f"robot_{k}" for k in range(self._vec.robots)]
        self.agents: list = []
        self._row = {agent: k for k, agent in enumerate(self.possible_agents)}
        self._observation_space = self._vec.single_observation_space
        self._action_space = self._vec.single_action_space
        # Each row's action, in the action type's shape (a wheel pair for "wheels" and "graded").
        space = self._action_space
        dtype = np.float64 if isinstance(space, spaces.Box) else np.int64
        self._actions = np.zeros((len(self.possible_agents),) + (space.shape or ()), dtype=dtype)

    @functools.lru_cache(maxsize=None)
    def observation_space(self, agent: str) -> spaces.Space:
        return self._observation_space

    @functools.lru_cache(maxsize=None)
    def action_space(self, agent: str) -> spaces.Space:
        return self._action_space

    def reset(self, seed: Optional[int] = None, options: Optional[dict] = None):
        """Begins the world's next episode (with ``seed``, its episode 0 of that seed): every
        robot an agent again."""
        obs, infos = self._vec.reset(seed=seed)
        self.agents = list(self.possible_agents)
        return {a: obs[k] for a, k in self._row.items()}, {a: self._info(infos, k) for a, k in self._row.items()}

    def step(self, actions: Dict[str, Any]):
        """Applies each agent's action (one for every agent in the episode); returns what each
        of them saw, and drops those whose episode ended from ``agents``."""
        if not self.agents:
            raise RuntimeError("the world's episode is over: reset it before stepping it again")
        unknown = set(actions) - set(self.agents)
        if unknown:
            raise ValueError(f"actions: {sorted(unknown)} are not agents in the episode (the agents: {self.agents})")
        missing = set(self.agents) - set(actions)
        if missing:
            raise ValueError(f"actions: no action for {sorted(missing)}")
        for agent, action in actions.items():
            self._actions[self._row[agent]] = self._action(agent, action)
        obs, rewards, _, _, infos = self._vec.step(self._actions)
        done, reached = self._vec._out[6], self._vec._out[7]
        out: tuple = ({}, {}, {}, {}, {})
        for agent in self.agents:
            k = self._row[agent]
            out[0][agent] = obs[k]
            out[1][agent] = float(rewards[k])
            out[2][agent] = bool(done[k] and reached[k])
            out[3][agent] = bool(done[k] and not reached[k])
            out[4][agent] = self._info(infos, k)
        self.agents = [a for a in self.agents if not done[self._row[a]]]
        return out

    def render(self):
        """The world as the VectorEnv's ``render`` draws robot 0's view: an RGB array."""
        return self._vec.render()

    def close(self):
        self._vec.close()

    def state(self) -> np.ndarray:
        """Every robot's last observation, robot after robot: (R, observation size)."""
        return self._vec._out[0].copy()

    def _action(self, agent: str, action: Any):
        a = np.asarray(action)
        if self._vec.action_type != "discrete":
            # Checked, with its row named, by the vector env's step.
            if a.shape != (2,) or not np.issubdtype(a.dtype, np.number):
                raise ValueError(f"actions[{agent!r}]: a pair of wheel actions was expected, not {action!r}")
            return a
        if a.shape != () or not np.issubdtype(a.dtype, np.integer) or not 0 <= int(a) <= 3:
            raise ValueError(f"actions[{agent!r}]: one of the actions 0, 1, 2, 3 was expected, not {action!r}")
        return int(a)

    def _info(self, infos: dict, k: int) -> dict:
        """Row k's part of the VectorEnv's infos."""
        info: Dict[str, Any] = {"world": int(self._vec._rows["world"][k]), "robot": k}
        if "signals" in infos:
            info["signals"] = {name: int(v) for name, v in zip(SIGNALS, infos["signals"][k])}
        return info


def parallel_env(**kwargs: Any) -> NavParallelEnv:
    """One world's robots as a PettingZoo ``ParallelEnv`` (the keywords of
    :class:`NavParallelEnv`)."""
    return NavParallelEnv(**kwargs)

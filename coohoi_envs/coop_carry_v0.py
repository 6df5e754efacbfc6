"""``coop_carry_v0``: N humanoids carry one object together (PettingZoo parallel API, SPEC §9).

A thin adapter over one ``CarryCore`` with a single world; all physics, rewards and terminations
live in the core. Agents are ``humanoid_0 .. humanoid_{N-1}``, each assigned one handle of the
object. One agent's fall (or a kick) ends the episode for everyone, so the agent list empties all
at once::

    from coohoi_envs import coop_carry_v0
    env = coop_carry_v0.parallel_env(num_agents=2, object="long_box")
    obs, infos = env.reset(seed=0)
    while env.agents:
        actions = {a: env.action_space(a).sample() for a in env.agents}
        obs, rewards, terminations, truncations, infos = env.step(actions)
"""

from __future__ import annotations

from typing import Any, Optional

import gymnasium
import numpy as np
from gymnasium.utils import EzPickle
from pettingzoo import ParallelEnv
from pettingzoo.utils.conversions import parallel_to_aec, parallel_to_aec_wrapper

from .config import CarryConfig
from .faces.coop_common import INFO_KEYS, agent_info, agent_names, make_coop_config
from .faces.core_face import CoreFace
from .core import CarryCore, StepResult
from .humanoid import NUM_DOF
from .rendering.render import WorldRenderer

__all__ = ["parallel_env", "env", "raw_env", "CoopCarryParallelEnv", "INFO_KEYS"]


class CoopCarryParallelEnv(CoreFace, ParallelEnv, EzPickle):
    """N humanoids and one object in one MuJoCo world; kwargs are ``CarryConfig`` fields.

    Defaults are ``COOP_DEFAULTS`` (2 agents, long box 15–40 kg, scale 0.9–1.0, distances
    2–20 m); with ``num_agents=1`` the single-agent defaults apply, so
    ``parallel_env(num_agents=1, object="box")`` reproduces ``CooHOI-Carry-v0`` exactly.
    ``max_cycles`` (PettingZoo's name) is accepted as an alias of ``max_episode_steps``.
    """

    metadata = {
        "name": "coop_carry_v0",
        "render_modes": ["rgb_array", "human"],
        "render_fps": 30,
        "is_parallelizable": True,
    }

    def __init__(self, num_agents: int = 2, object: Any = "long_box", config: Optional[CarryConfig] = None,
                 seed: Optional[int] = None, **config_kwargs: Any) -> None:
        EzPickle.__init__(self, num_agents=num_agents, object=object, config=config, seed=seed, **config_kwargs)
        self.config = make_coop_config(num_agents, object, config, **config_kwargs)
        self.core = CarryCore(self.config, num_worlds=1, nthread=1, seed=seed)
        n = self.config.num_agents
        self.possible_agents = agent_names(n)
        self.agents: list[str] = []
        self._index = {a: i for i, a in enumerate(self.possible_agents)}
        # one space object per agent, created once (PettingZoo's seeding relies on identity)
        d = self.core.obs_dim
        self.observation_spaces = {
            a: gymnasium.spaces.Box(-np.inf, np.inf, shape=(d,), dtype=np.float32) for a in self.possible_agents
        }
        self.action_spaces = {
            a: gymnasium.spaces.Box(-1.0, 1.0, shape=(NUM_DOF,), dtype=np.float32) for a in self.possible_agents
        }
        self.state_space = gymnasium.spaces.Box(-np.inf, np.inf, shape=(n * d,), dtype=np.float32)
        self._setup_rendering()
        self._obs = np.zeros((1, n, d), dtype=np.float32)

    # ------------------------------------------------------------------ spaces and layout
    def observation_space(self, agent: str) -> gymnasium.spaces.Box:
        return self.observation_spaces[agent]

    def action_space(self, agent: str) -> gymnasium.spaces.Box:
        return self.action_spaces[agent]

    def state(self) -> np.ndarray:
        """All agents' current observations concatenated in ``possible_agents`` order."""
        return self.core.global_state(self._obs)[0].copy()

    # ------------------------------------------------------------------ episode
    def reset(self, seed: Optional[int] = None, options: Optional[dict] = None):
        res = self._restart(seed)
        self.agents = list(self.possible_agents)
        return self._observations(res), self._infos(res)

    def step(self, actions: dict[str, Any]):
        if not self.agents:
            # PettingZoo: stepping a finished episode is a no-op with empty dicts
            return {}, {}, {}, {}, {}
        missing = [a for a in self.agents if a not in actions]
        if missing:
            raise ValueError(f"actions missing for agents {missing} (the core steps all agents together)")
        unknown = sorted(set(actions) - set(self.possible_agents))
        if unknown:
            raise ValueError(f"actions for unknown agents {unknown}; agents are {self.possible_agents}")
        a = np.stack([self._checked(actions[ag]) for ag in self.possible_agents])[None]
        res = self.core.step(a)
        obs, infos = self._observations(res), self._infos(res)
        rewards = {ag: float(res.reward[0, i]) for i, ag in enumerate(self.possible_agents)}
        term, trunc = bool(res.terminated[0]), bool(res.truncated[0])
        terminations = dict.fromkeys(self.possible_agents, term)
        truncations = dict.fromkeys(self.possible_agents, trunc)
        if term or trunc:
            self.agents = []
        return obs, rewards, terminations, truncations, infos

    @staticmethod
    def _checked(action: Any) -> np.ndarray:
        a = np.asarray(action)
        if a.shape != (NUM_DOF,):
            raise ValueError(f"action shape {a.shape} != expected ({NUM_DOF},)")
        return a

    def _observations(self, res: StepResult) -> dict[str, np.ndarray]:
        self._obs = res.obs
        return {ag: res.obs[0, i] for i, ag in enumerate(self.possible_agents)}

    def _infos(self, res: StepResult) -> dict[str, dict]:
        h = self.core.handle[0]
        return {ag: agent_info(res, 0, i, h[i], self.core) for i, ag in enumerate(self.possible_agents)}

    # ------------------------------------------------------------------ rendering
    def render(self) -> Optional[np.ndarray]:
        """An (H, W, 3) frame of all humanoids, the object and the target marker (``rgb_array``);
        ``human`` opens MuJoCo's passive viewer."""
        if self.render_mode is None:
            gymnasium.logger.warn("render() called without render_mode; pass render_mode='rgb_array'")
            return None
        if self._renderer is None:
            self._renderer = WorldRenderer(self.core, self.config.render_width, self.config.render_height)
        if self.render_mode == "human":
            self._renderer.show()  # warns once and shows nothing without a display
            return None
        return self._renderer.rgb()

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


def parallel_env(num_agents: int = 2, object: Any = "long_box", **kwargs: Any) -> CoopCarryParallelEnv:
    """The parallel env (PettingZoo convention); see ``CoopCarryParallelEnv``."""
    return CoopCarryParallelEnv(num_agents=num_agents, object=object, **kwargs)


def raw_env(**kwargs: Any) -> parallel_to_aec_wrapper:
    """The AEC version without PettingZoo's order-enforcing wrapper (PettingZoo convention)."""
    return parallel_to_aec_wrapper(parallel_env(**kwargs))


def env(**kwargs: Any):
    """The AEC version, through PettingZoo's ``parallel_to_aec`` (order-enforced)."""
    return parallel_to_aec(parallel_env(**kwargs))

"""Gymnasium faces over the batched core: ``CarryEnv`` (one world) and ``CarryVectorEnv`` (N).

The vector env runs all N worlds in one process and one ``mujoco.batch.Batch`` call, with
same-step autoreset: a world that ends is reset inside ``step``; its last observation and info
are returned under ``info["final_obs"]`` / ``info["final_info"]`` (masks ``_final_obs`` ...).
"""

from __future__ import annotations

from typing import Any, Optional

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.utils import EzPickle

from ..config import CarryConfig
from ..core import REASONS, TERM_NAMES, CarryCore, StepResult
from ..humanoid import NUM_DOF
from ..rendering.render import WorldRenderer
from .core_face import CoreFace
from ..terms.stage_metrics import INFO_KEYS as STAGE_KEYS

_REASON_NAMES = np.array(REASONS, dtype=object)
TERM_KEYS = TERM_NAMES


def _spaces(core: CarryCore) -> tuple[gym.spaces.Box, gym.spaces.Box]:
    obs = gym.spaces.Box(-np.inf, np.inf, shape=(core.obs_dim,), dtype=np.float32)
    act = gym.spaces.Box(-1.0, 1.0, shape=(NUM_DOF,), dtype=np.float32)
    return obs, act


def world_info(res: StepResult, world: int, agent: int = 0, core: Optional[CarryCore] = None) -> dict[str, Any]:
    """The info dict of one agent in one world (SPEC §9); with ``core``, also the running stage
    flags of its episode (``stage_fell`` ... ``stage_success``, SPEC §6), its ``start_type``
    (a code into ``config.START_TYPES``) and ``episode_step`` (control steps since its reset).
    ``grip_distance``: the farther hand's distance from its grip point, m (SPEC §6's gripped reads it)."""
    info: dict[str, Any] = {k: float(res.terms[k][world, agent]) for k in TERM_KEYS}
    info["reward_task"] = float(res.reward[world, agent])
    info["success"] = bool(res.success[world])
    info["distance_to_target"] = float(res.distance[world])
    info["amp_obs"] = res.amp_obs[world, agent]
    info["grip_distance"] = float(res.grip_distance[world, agent])
    if core is not None:
        info.update({k: bool(v) for k, v in zip(STAGE_KEYS, core.stage_flags[world])})
        info["start_type"] = int(core.start_type[world])
        info["episode_step"] = int(core.steps[world])
    if res.reason[world]:
        info["termination_reason"] = REASONS[res.reason[world]]
    return info


def _check_single_action(action: Any) -> np.ndarray:
    a = np.asarray(action)
    if a.shape != (NUM_DOF,):
        raise ValueError(f"action shape {a.shape} != expected ({NUM_DOF},)")
    return a


class CarryEnv(CoreFace, gym.Env, EzPickle):
    """Single-agent carry (``CooHOI-Carry-v0`` and per-category ids); kwargs are ``CarryConfig`` fields."""

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 30}

    def __init__(self, **kwargs: Any) -> None:
        EzPickle.__init__(self, **kwargs)
        self.config = CarryConfig.from_kwargs(**kwargs)
        if self.config.num_agents != 1:
            raise ValueError(f"CarryEnv is single-agent; num_agents={self.config.num_agents} (use coop_carry_v0)")
        self.core = CarryCore(self.config, num_worlds=1)
        self.observation_space, self.action_space = _spaces(self.core)
        self._setup_rendering()

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        super().reset(seed=seed)
        res = self._restart(seed)
        return res.obs[0, 0], world_info(res, 0, core=self.core)

    def step(self, action):
        a = _check_single_action(action)
        res = self.core.step(a[None, None])
        if self.render_mode == "human":
            self.render()
        return res.obs[0, 0], float(res.reward[0, 0]), bool(res.terminated[0]), bool(res.truncated[0]), world_info(res, 0, core=self.core)

    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() called without render_mode; pass render_mode='rgb_array' or 'human'")
            return None
        if self._renderer is None:
            self._renderer = WorldRenderer(self.core, self.config.render_width, self.config.render_height)
        if self.render_mode == "human":
            self._renderer.show()
            return None
        return self._renderer.rgb()

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


class CarryVectorEnv(CoreFace, VectorEnv, EzPickle):
    """N carry worlds in one batched core (``gymnasium.make_vec(id, num_envs=N)``)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 30, "autoreset_mode": AutoresetMode.SAME_STEP}

    def __init__(self, num_envs: int = 1, nthread: Optional[int] = None, **kwargs: Any) -> None:
        EzPickle.__init__(self, num_envs=num_envs, nthread=nthread, **kwargs)
        self.config = CarryConfig.from_kwargs(**kwargs)
        if self.config.num_agents != 1:
            raise ValueError(f"CarryVectorEnv is single-agent; num_agents={self.config.num_agents}")
        self.num_envs = num_envs
        self.core = CarryCore(self.config, num_worlds=num_envs, nthread=nthread)
        self.single_observation_space, self.single_action_space = _spaces(self.core)
        self.observation_space = gym.vector.utils.batch_space(self.single_observation_space, num_envs)
        self.action_space = gym.vector.utils.batch_space(self.single_action_space, num_envs)
        self._setup_rendering()

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        super().reset(seed=seed)
        res = self._restart(seed)
        return res.obs[:, 0], self._infos(res)

    def step(self, actions):
        a = np.asarray(actions)
        if a.shape != (self.num_envs, NUM_DOF):
            raise ValueError(f"actions shape {a.shape} != expected {(self.num_envs, NUM_DOF)}")
        res = self.core.step(a[:, None])
        done = res.terminated | res.truncated
        infos = self._infos(res)
        obs = res.obs[:, 0]
        if done.any():
            ids = np.flatnonzero(done)
            infos["final_obs"] = np.where(done[:, None], obs, np.float32(0.0))  # float32, one pass
            infos["_final_obs"] = done
            infos["final_info"] = self._infos(res)
            infos["_final_info"] = done
            self.core.reset(ids)
            fresh = self.core.compute(ids, rewards=False)
            obs = obs.copy()
            obs[ids] = fresh.obs[:, 0]
            # the new episodes' first state; reward terms stay those of the step that ended
            infos["amp_obs"][ids] = fresh.amp_obs[:, 0]
            infos["success"][ids] = fresh.success
            infos["distance_to_target"][ids] = fresh.distance
            infos["grip_distance"][ids] = fresh.grip_distance[:, 0]
        return obs, res.reward[:, 0].copy(), res.terminated.copy(), res.truncated.copy(), infos

    def _infos(self, res: StepResult) -> dict[str, Any]:
        info: dict[str, Any] = {k: res.terms[k][:, 0].copy() for k in TERM_KEYS}
        info["reward_task"] = res.reward[:, 0].copy()
        info["success"] = res.success.copy()
        info["distance_to_target"] = res.distance.copy()
        info["amp_obs"] = res.amp_obs[:, 0].copy()
        info["grip_distance"] = res.grip_distance[:, 0].copy()
        info["termination_reason"] = _REASON_NAMES[res.reason]
        info["_termination_reason"] = res.reason > 0
        for k, v in zip(STAGE_KEYS, self.core.stage_flags.T):
            info[k] = v.copy()
        info["start_type"] = self.core.start_type.astype(np.int64)
        info["episode_step"] = self.core.steps.copy()
        return info

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        if self._renderer is None:
            self._renderer = WorldRenderer(self.core, self.config.render_width, self.config.render_height)
        return self._renderer.rgb()

    def close_extras(self, **kwargs):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

"""One episode per world under a controller: the stepping loop the core-level diagnostics share.

``episode_steps`` steps a freshly reset ``CarryCore`` and yields each step's result with the worlds
whose episode was still running before it (``live``) and those ended by it or earlier (``done``),
so a diagnostic accumulates its own per-episode quantities over live worlds only (an ended world
auto-resets and must not count twice). ``hold_start_pose`` is the reference controller that keeps
the PD targets at the start's joint angles (SPEC §8's hold-the-start-pose).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Iterator

import numpy as np

from ..core import CarryCore
from ..humanoid import action_map
from ..step_result import StepResult

Controller = Callable[[np.ndarray, CarryCore], np.ndarray]  # (obs (B, D) float32, core) -> actions (B, 28)


@dataclass(frozen=True)
class EpisodeStep:
    """One step of ``episode_steps``: ``t`` (0-based), the core's step result, and (B,) masks."""

    t: int
    result: StepResult
    live: np.ndarray  # the world's episode had not ended before this step
    done: np.ndarray  # it has ended, at this step or before


def episode_steps(core: CarryCore, act: Controller, steps: int) -> Iterator[EpisodeStep]:
    """Yield ``steps`` steps (at most the episode length) of ``core``, already reset, under ``act``
    fed the first agent's observations."""
    res = core.compute(rewards=False)
    done = np.zeros(core.B, dtype=bool)
    for t in range(min(steps, core.cfg.max_episode_steps)):
        res = core.step(np.asarray(act(np.asarray(res.obs[:, 0], np.float32), core))[:, None])
        live = ~done
        done = done | (live & (res.terminated | res.truncated))
        yield EpisodeStep(t, res, live, done)


def hold_start_pose() -> Controller:
    """The reference controller: PD targets at the start's joint angles (fixed at its first call)."""
    amap, held = action_map(), {}

    def act(obs: np.ndarray, core: CarryCore) -> np.ndarray:
        if "targets" not in held:
            held["targets"] = amap.actions(core.dof_pos()).astype(np.float32).reshape(core.B, -1)
        return held["targets"]
    return act


def policy_controller(policy) -> Controller:
    """A deterministic torch policy (observations -> actions) as a controller."""
    import torch

    def act(obs: np.ndarray, core: CarryCore) -> np.ndarray:
        with torch.no_grad():
            return policy(torch.from_numpy(obs)).numpy()
    return act


__all__ = ["Controller", "EpisodeStep", "episode_steps", "hold_start_pose", "policy_controller"]

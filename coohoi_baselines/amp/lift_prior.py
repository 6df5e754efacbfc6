"""A behaviour-cloning prior for the lift from the floor: the pick-up clip's lift as action targets.

No trained policy has lifted the box from grip starts (box resting, hands squeezed into its grip
faces): lifted 0 % in every run since session 8. The pick-up clip's lift, played open loop as PD
targets from the same starts (``benchmarks/lift_playback.py``), raises the box's bottom above
5–10 cm in most worlds but topples the humanoid — a motion to start from, not a controller. This
term pulls the actor's Gaussian means on grip-start steps towards that motion's actions:

    L_prior = mean over prior rows of Σ_dims (μ − a_clip(t))²

where a row is a prior row when its episode started as ``grip`` and its ``episode_step`` t is
below ``steps``, and a_clip(t) = ``action_map().actions`` of the clip's joint angles at frame
grip + min(⌊t · speed⌋, top − grip) (``starts.builders.lift_frames``: the grip frame to the top
of the lift, then held). PPO's own objective stays; the trainer weights this term by
``lift_prior_coeff`` (0: off). Sum over dims and mean over rows, as the action-bounds loss.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np
import torch

from coohoi_envs.config import START_TYPES, CarryConfig
from coohoi_envs.humanoid import action_map
from coohoi_envs.motions import DEFAULT_MOTION_SET, MotionLibrary
from coohoi_envs.starts.builders import lift_frames

GRIP_CODE = START_TYPES.index("grip")


@dataclass
class LiftPrior:
    """The clip's lift as an action table, and the rows of a batch it applies to."""

    table: torch.Tensor  # (F, 28) actions of clip frames grip … top
    speed: float  # clip frames per control step
    steps: int  # episode steps from the start the prior covers

    @classmethod
    def from_env_kwargs(cls, env_kwargs: Mapping[str, Any], speed: float = 1.0, steps: int = 60,
                        device: Any = "cpu") -> "LiftPrior":
        """The prior of the motion set the env with ``env_kwargs`` starts its grip episodes from."""
        ms = CarryConfig(**dict(env_kwargs)).motion_set
        library = ms if hasattr(ms, "qpos") else MotionLibrary.from_file(ms or DEFAULT_MOTION_SET)
        grip, top = lift_frames(library)
        actions = action_map().actions(library.qpos[grip: top + 1, 7:])  # qpos: free root, then the 28 hinges
        return cls(torch.as_tensor(actions, dtype=torch.float32, device=device), float(speed), int(steps))

    def targets(self, start_type: torch.Tensor, episode_step: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(actions (..., 28), mask (...) bool) for rows with these start codes and episode steps."""
        t = episode_step.round().long().clamp_min(0)
        frame = torch.floor(t.float() * self.speed).long().clamp_max(self.table.shape[0] - 1)
        mask = (start_type.round().long() == GRIP_CODE) & (t < self.steps)
        return self.table[frame], mask


def lift_prior_loss(loc: torch.Tensor, target: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """Σ over the last dim of (loc − target)², mean over the rows where ``mask`` holds (0 if none)."""
    m = mask.to(loc.dtype)
    per_row = (loc - target).square().sum(-1)
    return (per_row * m).sum() / m.sum().clamp_min(1.0)


__all__ = ["GRIP_CODE", "LiftPrior", "lift_prior_loss"]

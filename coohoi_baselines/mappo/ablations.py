"""The paper's ablation switches, implemented in the trainer (the environment stays fixed).

- ``no_stand_point``: the stand-point observation (``obs_layout["stand_point"]``, 3 numbers) is
  zeroed for the actor and, inside the global state, for the critic.
- ``no_dynamics_obs``: the object velocity and angular velocity (``object_vel``,
  ``object_ang_vel``) are zeroed. The paper's version replaces each agent's end box by the whole
  object's bounding box; the env has no switch for that (see docs/baselines.md), so this is the
  closest trainer-side ablation: the agents lose the object-dynamics feedback channel.
- ``no_reverse_walk``: the discriminator's motion data lose every backward clip (tag
  ``reverse`` or a name containing ``backward``), and the face reward counts forward walking
  only. r_face = max(0, σ f·v̂) (SPEC §5) is positive while walking backwards exactly when
  f·v̂ < 0, i.e. when the root moves backwards in its heading frame; the heading-frame root
  velocity is in the observation (``body_vel``[0:3], noise-free), so the forward-only term
  r_face' = r_face · 1[v_x ≥ 0] is exact, and r_G changes by 0.2 · (mean r_face' − mean r_face)
  (r_G uses the team's mean face reward).
"""

from __future__ import annotations

from typing import Mapping, Optional

import torch
from torch import nn

from coohoi_envs.motions import DEFAULT_MOTION_SET, MotionClip, MotionLibrary
from coohoi_envs.motions.library import load_motion_set

FACE_WEIGHT_IN_TASK = 0.4 * 0.5  # r_G = ... + 0.4 (0.5 r_carry + 0.5 mean r_face)


def observation_mask(layout: Mapping[str, slice], obs_dim: int, no_stand_point: bool = False,
                     no_dynamics_obs: bool = False) -> Optional[torch.Tensor]:
    """A (obs_dim,) float mask of 0/1, or None when no switch is on."""
    fields = (["stand_point"] if no_stand_point else []) + (["object_vel", "object_ang_vel"] if no_dynamics_obs else [])
    if not fields:
        return None
    mask = torch.ones(obs_dim)
    for f in fields:
        mask[layout[f]] = 0.0
    return mask


class MaskedInput(nn.Module):
    """``module(x * mask)``; the wrapped module's state dict is untouched (the mask is not saved)."""

    def __init__(self, module: nn.Module, mask: torch.Tensor) -> None:
        super().__init__()
        self.module = module
        self.register_buffer("mask", mask, persistent=False)

    def forward(self, x: torch.Tensor, *rest: torch.Tensor):
        return self.module(x * self.mask.to(x.dtype), *rest)


def is_backward(clip: MotionClip) -> bool:
    """A backward (reverse-walk) clip: tagged ``reverse`` or named ``*backward*``."""
    name = (clip.name or "").lower()
    return "reverse" in tuple(clip.tags or ()) or "backward" in name


def motion_library(motion_set: str = "", no_reverse_walk: bool = False) -> MotionLibrary:
    """The motion set (default: the bundled mix), minus backward clips when ``no_reverse_walk``."""
    path = motion_set or DEFAULT_MOTION_SET
    if not no_reverse_walk:
        return MotionLibrary.from_file(path)
    entries = load_motion_set(path)
    clips, weights = [], []
    for e in entries:
        c = MotionClip.load(e.path)
        if not is_backward(c):
            clips.append(c), weights.append(e.weight)
    if not clips:
        raise ValueError(f"{path}: no clip left after removing the backward ones")
    return MotionLibrary(clips, weights)


def forward_only_face_correction(next_obs: torch.Tensor, r_face: torch.Tensor, body_vel: slice) -> torch.Tensor:
    """The change of r_G when r_face becomes forward-only, per agent: shape (..., N, 1).

    ``next_obs`` (..., N, D) are the post-step observations (the reward's state), ``r_face``
    (..., N) the env's face reward. The root's heading-frame x velocity is ``body_vel``'s first entry.
    """
    vx = next_obs[..., body_vel.start]
    r_fwd = r_face * (vx >= 0).to(r_face.dtype)
    delta = FACE_WEIGHT_IN_TASK * (r_fwd.mean(-1, keepdim=True) - r_face.mean(-1, keepdim=True))
    return delta.expand_as(r_face).unsqueeze(-1)


def backward_clip_names(motion_set: str = "") -> list[str]:
    """Names of the clips ``no_reverse_walk`` removes (for logs and docs)."""
    return [MotionClip.load(e.path).name for e in load_motion_set(motion_set or DEFAULT_MOTION_SET)
            if is_backward(MotionClip.load(e.path))]


__all__ = ["observation_mask", "MaskedInput", "motion_library", "forward_only_face_correction", "is_backward",
           "backward_clip_names"]

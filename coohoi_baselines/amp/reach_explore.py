"""Exploration for the reach: a larger σ on the arms only where a walk ends at the box.

Session 35: the walks that end upright at the pick-up clip's spot keep their hands 0.95 m from
the grip points and never move them, while from the clip's first frame (hands over the box) the
same actor grips 87 %. The actor's σ is fixed at e^-3.7 ≈ 0.025, so raising the arms from the
sides is hardly ever tried. Session 36: a larger σ on the arms everywhere (0.1) broke the squeeze
(grip-start lifts 70 → 2 %, holding starts' hands off their grips 76 %) and ended episodes on the
upper arms' contact with the box; a larger σ on every joint stops the walk short (session 29).

So the arms' log σ is raised on the rows where reaching is what is left to learn, read from the
observation alone (the actor's input, so the PPO loss recomputes the same σ): the root within
``radius`` of its stand point, the object still on the floor (the handle box's lowest vertex less
than ``floor`` above its height at the target pose, where the object rests) and the hands not at
their grip points (the nearer pairing of the two hands with the handle box's two side-face
centres, SPEC §5's grip points, has a hand farther than ``grip_far``).
Deterministic actions (evaluation, shipped policies) are the means and do not change.
"""

from __future__ import annotations

from typing import Optional

import numpy as np
import torch

from coohoi_envs.humanoid import HAND_INDEX
from coohoi_envs.terms.observations import BOX_VERTEX_SIGNS, observation_layout

from ..common.networks import arm_mask

# handle-box vertices (BOX_VERTEX_SIGNS order) on its -y and +y side faces, whose centres are the grip points
_SIDE = (np.flatnonzero(BOX_VERTEX_SIGNS[:, 1] < 0), np.flatnonzero(BOX_VERTEX_SIGNS[:, 1] > 0))


class ReachExploration:
    """``(obs, scale) → scale`` with the arms' σ set to ``exp(log_std)`` on reach rows (``rows``)."""

    def __init__(self, log_std: float, radius: float, act_dim: int, observe_mass: bool = False,
                 grip_far: float = 0.1, floor: float = 0.05) -> None:
        self.sigma, self.radius, self.grip_far, self.floor = float(np.exp(log_std)), radius, grip_far, floor
        layout = observation_layout(observe_mass)
        self._stand, self._bbox, self._body = layout["stand_point"], layout["handle_bbox"], layout["body_pos"]
        self._target = layout["target_bbox"]
        self._arms = torch.as_tensor(arm_mask(act_dim, "reach_explore_log_std"))

    def grip_distance(self, obs: torch.Tensor) -> torch.Tensor:
        """(...,) m: the farther hand's distance to its grip point, the hands paired with the handle
        box's side-face centres the nearer way round; the env's ``grip_distance`` (a fixed pairing)
        wherever each hand is on its own side (tests: within 2 mm on start states)."""
        verts = obs[..., self._bbox].unflatten(-1, (8, 3))
        grips = torch.stack([verts[..., list(s), :].mean(-2) for s in _SIDE], dim=-2)  # (..., 2, 3)
        body = obs[..., self._body].unflatten(-1, (-1, 3))
        hands = body[..., [i - 1 for i in HAND_INDEX], :]  # body_pos leaves the root out
        d = torch.linalg.vector_norm(hands[..., :, None, :] - grips[..., None, :, :], dim=-1)  # (..., hand, grip)
        return torch.minimum(torch.maximum(d[..., 0, 0], d[..., 1, 1]), torch.maximum(d[..., 0, 1], d[..., 1, 0]))

    def rows(self, obs: torch.Tensor) -> torch.Tensor:
        """(...,) bool: rows at their stand point, box on the floor, hands not at their grip points."""
        near = obs[..., self._stand][..., :2].square().sum(-1) <= self.radius ** 2
        # the handle box's height over its height at the target pose, where the object rests on the floor
        rise = (obs[..., self._bbox].unflatten(-1, (8, 3))[..., 2].amin(-1)
                - obs[..., self._target].unflatten(-1, (8, 3))[..., 2].amin(-1))
        return near & (rise < self.floor) & (self.grip_distance(obs) > self.grip_far)

    def __call__(self, obs: torch.Tensor, scale: torch.Tensor) -> torch.Tensor:
        mask = self.rows(obs)[..., None] & self._arms.to(scale.device)
        return torch.where(mask, torch.full_like(scale, self.sigma), scale)


def reach_exploration(log_std: Optional[float], radius: float, act_dim: int,
                      observe_mass: bool = False) -> Optional[ReachExploration]:
    """The rule for ``AmpConfig.reach_explore_log_std`` / ``reach_explore_radius`` (None: off)."""
    return None if log_std is None else ReachExploration(log_std, radius, act_dim, observe_mass)


__all__ = ["ReachExploration", "reach_exploration"]

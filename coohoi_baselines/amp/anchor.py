"""An action anchor: a frozen copy of the policy its rows' Gaussian means are pulled towards.

Every continuation of a shipped checkpoint so far traded a learnt stage back within 8-16 minutes
(session 30: holding-start success from 79 % to 19-42 %; session 31's larger batch kept the walk
and the grip and lost it too) while it practised another. The anchor keeps chosen start types
(``AmpConfig.anchor_starts``, e.g. ``"holding"``) near what the policy did there when the run
began: a loss ``anchor_coeff`` · Σ (μ_θ(s) − μ_anchor(s))², mean over those rows, beside PPO's,
as the lift prior pulls grip rows towards the clip. The lift prior's rows are where a run is meant
to learn something new, so the trainer never anchors them. The anchor is the actor (its observation
normaliser included) as it was when this run first built it, and it is saved with the
checkpoint, so a resumed run keeps the same anchor.
"""

from __future__ import annotations

import copy
from typing import Any, Mapping

import torch

from coohoi_envs.config import START_TYPES, start_types_of


def anchor_codes(starts: str) -> tuple[int, ...]:
    """Start-type codes of ``starts``, START_TYPES names joined by '+' (e.g. "holding+lift"), or
    "all" for every start type."""
    names = START_TYPES if starts == "all" else start_types_of(starts, "anchor_starts")
    return tuple(START_TYPES.index(s) for s in names)


class ActionAnchor:
    """A frozen copy of a ``PolicyNet`` and the start types whose rows it anchors."""

    def __init__(self, policy: torch.nn.Module, starts: str) -> None:
        self.codes = anchor_codes(starts)
        self.policy = copy.deepcopy(policy).eval()
        for p in self.policy.parameters():
            p.requires_grad_(False)

    @torch.no_grad()
    def targets(self, obs: torch.Tensor, start_type: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(the anchor's means (..., act), mask (...) bool: rows whose start is anchored) for
        observations ``obs`` (..., obs) and start codes ``start_type`` (...; float or int)."""
        loc, _ = self.policy(obs)
        codes = torch.tensor(self.codes, device=start_type.device)
        return loc, torch.isin(start_type.round().long(), codes)

    def state_dict(self) -> dict[str, Any]:
        return self.policy.state_dict()

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        self.policy.load_state_dict(state)


__all__ = ["ActionAnchor", "anchor_codes"]

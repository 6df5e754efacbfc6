"""PPO loss with rl_games-style value normalisation on top of TorchRL's ``ClipPPOLoss``."""

from __future__ import annotations

from typing import Optional

import torch
from torchrl.modules import ValueNorm
from torchrl.objectives import ClipPPOLoss

GROUP = "humanoid"


class ValueNormClipPPOLoss(ClipPPOLoss):
    """``ClipPPOLoss`` whose critic regresses in normalised space.

    The critic outputs values in reward units (``ValueNet`` denormalises its MLP's output), so
    GAE needs no special handling; here target and prediction go back through ``value_norm``
    before the distance. Statistics are *not* updated in the loss: the trainer updates them once
    per rollout (so repeated epochs see fixed statistics and resumes are exact).
    """

    def __init__(self, *args, value_norm: Optional[ValueNorm] = None, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.value_norm = value_norm

    def _critic_loss_inputs(self, target_return: torch.Tensor, state_value: torch.Tensor,
                            old_state_value: Optional[torch.Tensor]):
        vn = self.value_norm
        if vn is None:
            return target_return, state_value, old_state_value
        old = None if old_state_value is None else vn.normalize(old_state_value)
        return vn.normalize(target_return.detach()), vn.normalize(state_value), old


def group_keys(group: str = GROUP) -> dict:
    """The multi-agent keys ``ClipPPOLoss.set_keys`` / ``GAE.set_keys`` take for ``group``."""
    return dict(
        action=(group, "action"), sample_log_prob=(group, "action_log_prob"), value=(group, "state_value"),
        advantage=(group, "advantage"), value_target=(group, "value_target"), reward=(group, "reward"),
        done=(group, "done"), terminated=(group, "terminated"),
    )

"""AMP discriminator objective and style reward (paper appendix; Peng et al. 2021; ASE's code).

    loss = ½ (BCE(D(motion), 1) + BCE(D(policy), 0))                    (logits, BCE-with-logits)
         + w_gp · E_motion |∇_x logit(x)|²        (x: normalised motion features)
         + w_logit · Σ W_last²                    (logit regularisation on the last layer)
         + w_decay · Σ_layers Σ W²                (weight decay on every linear weight)
    r_S  = −log(max(1 − sigmoid(logit), 1e-4)) · scale
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
import torch.nn.functional as F

from ..common.networks import Discriminator

STYLE_REWARD_FLOOR = 1e-4


def style_reward(logits: torch.Tensor, scale: float = 2.0) -> torch.Tensor:
    """r_S = −log(max(1 − D, 1e-4)) · scale with D = sigmoid(logit)."""
    d = torch.sigmoid(logits.float())
    return -torch.log(torch.clamp(1.0 - d, min=STYLE_REWARD_FLOOR)) * scale


def gradient_penalty(disc: Discriminator, motion_norm: torch.Tensor) -> torch.Tensor:
    """E |∂ logit / ∂ x|² over motion samples x (already normalised), differentiable (create_graph)."""
    x = motion_norm.detach().requires_grad_(True)
    logits = disc.logits_normalised(x)
    (grad,) = torch.autograd.grad(logits.sum(), x, create_graph=True)
    return grad.square().sum(-1).mean()


@dataclass
class DiscLoss:
    """Discriminator loss and its parts (tensors); accuracies are fractions in [0, 1]."""

    loss: torch.Tensor
    bce_motion: torch.Tensor
    bce_policy: torch.Tensor
    grad_penalty: torch.Tensor
    logit_reg: torch.Tensor
    weight_decay: torch.Tensor
    acc_motion: torch.Tensor
    acc_policy: torch.Tensor
    logit_motion: torch.Tensor
    logit_policy: torch.Tensor


def discriminator_loss(disc: Discriminator, motion: torch.Tensor, policy: torch.Tensor, w_gp: float = 5.0,
                       w_logit: float = 0.01, w_decay: float = 1e-4) -> DiscLoss:
    """The full objective on raw (un-normalised) stacked features ``motion`` and ``policy``."""
    m_norm, p_norm = disc.amp_norm(motion), disc.amp_norm(policy)
    lm = disc.logits_normalised(m_norm)
    lp = disc.logits_normalised(p_norm)
    bce_m = F.binary_cross_entropy_with_logits(lm, torch.ones_like(lm))
    bce_p = F.binary_cross_entropy_with_logits(lp, torch.zeros_like(lp))
    gp = gradient_penalty(disc, m_norm) if w_gp > 0 else lm.new_zeros(())
    logit_reg = disc.logit_weights().square().sum()
    decay = sum(w.square().sum() for w in disc.all_weights())
    loss = 0.5 * (bce_m + bce_p) + w_gp * gp + w_logit * logit_reg + w_decay * decay
    with torch.no_grad():
        acc_m, acc_p = (lm > 0).float().mean(), (lp < 0).float().mean()
    return DiscLoss(loss, bce_m, bce_p, gp, logit_reg, decay, acc_m, acc_p, lm.detach().mean(), lp.detach().mean())

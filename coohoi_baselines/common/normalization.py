"""Running normalisers kept as module buffers, so their statistics travel in ``state_dict``.

Both are updated explicitly by the trainer (once per iteration, never inside ``forward``), so a
forward pass is a pure function of the parameters and buffers: collection, the loss and
evaluation see the same normalisation, and a resumed run reproduces an uninterrupted one.
"""

from __future__ import annotations

import torch
from torch import nn
from torchrl.modules import RunningValueNorm

__all__ = ["RunningNorm", "RunningValueNorm"]


class RunningNorm(nn.Module):
    """Per-feature running mean/variance (Chan et al. parallel update, float64 statistics).

    ``forward(x) = clamp((x - mean) / sqrt(var + eps), -clip, clip)`` in ``x``'s dtype.
    """

    def __init__(self, dim: int, clip: float = 5.0, eps: float = 1e-5) -> None:
        super().__init__()
        self.dim, self.clip, self.eps = int(dim), float(clip), float(eps)
        self.register_buffer("mean", torch.zeros(dim, dtype=torch.float64))
        self.register_buffer("var", torch.ones(dim, dtype=torch.float64))
        self.register_buffer("count", torch.zeros((), dtype=torch.float64))

    @torch.no_grad()
    def update(self, x: torch.Tensor) -> None:
        """Fold the rows of ``x`` (any leading shape, last dim ``dim``) into the statistics."""
        x = x.detach().reshape(-1, self.dim).to(self.mean.device, torch.float64)
        n = x.shape[0]
        if n == 0:
            return
        b_mean, b_var = x.mean(0), x.var(0, unbiased=False)
        if self.count == 0:
            self.mean.copy_(b_mean), self.var.copy_(b_var), self.count.fill_(n)
            return
        total = self.count + n
        delta = b_mean - self.mean
        m2 = self.var * self.count + b_var * n + delta.square() * self.count * n / total
        self.mean.add_(delta * n / total)
        self.var.copy_(m2 / total)
        self.count.copy_(total)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        mean, std = self.mean.to(x.dtype), (self.var + self.eps).sqrt().to(x.dtype)
        return ((x - mean) / std).clamp(-self.clip, self.clip)

    def extra_repr(self) -> str:
        return f"dim={self.dim}, clip={self.clip}, count={int(self.count)}"

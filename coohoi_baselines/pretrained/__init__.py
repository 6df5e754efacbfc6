"""Shipped policies: small policy-only files (tensors and plain data, ``weights_only`` loadable).

A file holds the actor's MLP weights with its observation normaliser folded in (mean, std and
clip as tensors), the config it was evaluated on (``env_kwargs``) and a card (training command,
commit, frames, wall time, evaluation table). No optimiser, replay, critic or world state.

    from coohoi_baselines import pretrained
    policy = pretrained.load("carry_easy")          # or a path to a .pt file
    actions = policy(obs)                           # (B, 298) float32 -> (B, 28) deterministic
    env = gymnasium.make_vec("CooHOI-Carry-v0", num_envs=8, **policy.env_kwargs)
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Optional, Union

import numpy as np
import torch
from torch import nn

FORMAT = "coohoi-policy/1"
NORM_EPS = 1e-5  # RunningNorm's eps: std = sqrt(var + eps) when the normaliser is folded in
HERE = Path(__file__).resolve().parent
_ACTIVATIONS = {"relu": nn.ReLU, "elu": nn.ELU, "tanh": nn.Tanh, "silu": nn.SiLU}


def available() -> list[str]:
    """Names of the policies shipped in the package."""
    return sorted(p.stem for p in HERE.glob("*.pt"))


class PretrainedPolicy(nn.Module):
    """Deterministic actor: normalise (clip) observations, MLP, action means clipped to [-1, 1]."""

    def __init__(self, blob: dict[str, Any]) -> None:
        super().__init__()
        self.register_buffer("obs_mean", blob["obs_mean"].float())
        self.register_buffer("obs_std", blob["obs_std"].float())
        self.obs_clip = float(blob["obs_clip"])
        weights = blob["weights"]
        layers: list[nn.Module] = []
        act = _ACTIVATIONS[blob["activation"]]
        for i in range(0, len(weights), 2):
            w, b = weights[i], weights[i + 1]
            lin = nn.Linear(w.shape[1], w.shape[0])
            with torch.no_grad():
                lin.weight.copy_(w), lin.bias.copy_(b)
            layers += [lin] if i + 2 == len(weights) else [lin, act()]
        self.mlp = nn.Sequential(*layers).requires_grad_(False)
        self.obs_dim, self.act_dim = int(weights[0].shape[1]), int(weights[-1].shape[0])
        self.env_kwargs: dict[str, Any] = dict(blob.get("env_kwargs", {}))
        self.card: dict[str, Any] = dict(blob.get("card", {}))
        self.name: str = str(blob.get("name", ""))

    @torch.no_grad()
    def forward(self, obs: Union[torch.Tensor, np.ndarray]) -> Union[torch.Tensor, np.ndarray]:
        """(B, obs_dim) observations → (B, act_dim) actions; numpy in, numpy out."""
        as_numpy = isinstance(obs, np.ndarray)
        x = torch.as_tensor(obs, dtype=torch.float32)
        if x.shape[-1] != self.obs_dim:
            raise ValueError(f"observation has {x.shape[-1]} features; policy {self.name!r} expects {self.obs_dim}")
        x = ((x - self.obs_mean) / self.obs_std).clamp(-self.obs_clip, self.obs_clip)
        a = self.mlp(x).clamp(-1.0, 1.0)
        return a.numpy() if as_numpy else a


def export(checkpoint: dict[str, Any], path: Union[str, Path], name: str, env_kwargs: dict[str, Any],
           card: dict[str, Any]) -> Path:
    """Write the policy of a trainer checkpoint (``AmpTrainer.state_dict()``) as a policy-only file."""
    cfg = checkpoint["config"]
    state = checkpoint["models"]["policy"]
    idx = sorted(int(k.split(".")[1]) for k in state if k.startswith("mlp.") and k.endswith(".weight"))
    weights = []
    for i in idx:
        weights += [state[f"mlp.{i}.weight"].float().clone(), state[f"mlp.{i}.bias"].float().clone()]
    var, eps = state["obs_norm.var"], NORM_EPS
    blob = {
        "format": FORMAT, "name": name,
        "obs_mean": state["obs_norm.mean"].float().clone(), "obs_std": (var + eps).sqrt().float(),
        "obs_count": float(state["obs_norm.count"]) if "obs_norm.count" in state else 0.0,
        "obs_clip": float(cfg["net"]["obs_clip"]), "activation": str(cfg["net"]["activation"]),
        "weights": weights, "env_kwargs": dict(env_kwargs), "card": dict(card),
    }
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp")
    torch.save(blob, tmp)
    tmp.replace(path)
    return path


def policy_path(name: Union[str, Path]) -> Optional[Path]:
    """The file ``name`` stands for as a policy: a shipped policy's (a name without a suffix) or
    an existing file; None when it is neither (a run directory, a missing name or file)."""
    p = Path(name)
    if not p.suffix:
        p = HERE / f"{name}.pt"
    return p if p.is_file() else None


def is_policy_blob(blob: Any) -> bool:
    """Whether a loaded file is a policy file (not a trainer checkpoint)."""
    return isinstance(blob, dict) and blob.get("format") == FORMAT


def load(name: Union[str, Path]) -> PretrainedPolicy:
    """A shipped policy by name (``available()``) or a policy file by path."""
    p = policy_path(name)
    if p is None:
        raise ValueError(f"no pretrained policy {str(name)!r}; shipped: {available() or 'none'}")
    blob = torch.load(p, map_location="cpu", weights_only=True)
    if not is_policy_blob(blob):
        raise ValueError(f"{p} is not a coohoi policy file (format {FORMAT!r})")
    return PretrainedPolicy(blob).eval()


def load_all(names) -> list[tuple[str, PretrainedPolicy]]:
    """(name, policy) for each of ``names`` (``load``'s), or a ValueError naming the first that fails."""
    out = []
    for name in names:
        try:
            out.append((name, load(name)))
        except (ValueError, OSError) as err:
            raise ValueError(f"{str(name)!r}: {err}") from None
    return out


def as_init_checkpoint(blob: dict[str, Any]) -> dict[str, Any]:
    """A loaded policy file as the part of a trainer checkpoint that ``--init`` reads: the actor's
    state dict (normaliser unfolded, its sample count kept so training refines rather than resets
    it) and the network config fields of its shape. The file holds no log-std, so the state dict
    has none: the actor keeps the fixed one its own config sets (``leg_log_std`` included). There
    is no discriminator in a policy file either: it starts untrained."""
    weights = blob["weights"]
    state: dict[str, torch.Tensor] = {
        "obs_norm.mean": blob["obs_mean"].double(),
        "obs_norm.var": (blob["obs_std"].double() ** 2 - NORM_EPS).clamp_min(0.0),
        # a file without a count: as if from a long run, so the first update does not overwrite it
        "obs_norm.count": torch.tensor(float(blob.get("obs_count") or 1e6), dtype=torch.float64),
    }
    for i in range(0, len(weights), 2):  # build_mlp: Linear at 0, 2, 4, ... with activations between
        state[f"mlp.{i}.weight"], state[f"mlp.{i}.bias"] = weights[i].float(), weights[i + 1].float()
    hidden = [int(w.shape[0]) for w in weights[0:-2:2]]
    net = {"actor_hidden": hidden, "activation": str(blob["activation"]), "obs_clip": float(blob["obs_clip"]),
           "distribution": "normal", "learn_log_std": False}
    return {"kind": "pretrained", "config": {"net": net}, "models": {"policy": state}, "name": blob.get("name", "")}


__all__ = ["FORMAT", "NORM_EPS", "PretrainedPolicy", "as_init_checkpoint", "available", "export", "is_policy_blob",
           "load", "load_all", "policy_path"]

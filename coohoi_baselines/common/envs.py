"""Building the batched TorchRL carry env from a Gymnasium id and ``CarryConfig`` overrides."""

from __future__ import annotations

import warnings
from typing import Any, Optional

import gymnasium as gym

import coohoi_envs  # noqa: F401  (registers the ids)


def env_id_kwargs(env_id: str) -> dict[str, Any]:
    """The ``CarryConfig`` kwargs a registered id stands for (e.g. ``{"object": "box"}``)."""
    try:
        spec = gym.spec(env_id)
    except gym.error.Error as err:
        raise ValueError(f"unknown env id {env_id!r}: {err}") from None
    return dict(spec.kwargs)


def make_env(env_id: str, num_worlds: int, num_agents: int = 1, device: Any = "cpu", seed: Optional[int] = None,
             **config_kwargs: Any):
    """``CoopCarryTorchEnv`` with the id's kwargs under ``config_kwargs``; seeded when ``seed`` is given."""
    from coohoi_envs.faces.torchrl_env import CoopCarryTorchEnv

    kwargs = env_id_kwargs(env_id)
    kwargs.update(config_kwargs)
    env = CoopCarryTorchEnv(num_worlds=num_worlds, num_agents=num_agents, device=device, seed=seed, **kwargs)
    return env


def init_available(mode: str, env_id: str = "CooHOI-Carry-v0") -> bool:
    """Whether reference-state init ``mode`` ("reference" | "mixed") works in this install."""
    try:
        env = make_env(env_id, 1, init=mode, seed=0)
        env.reset()
        return True
    except (ValueError, NotImplementedError, TypeError):
        return False


def best_init(preferred: str = "mixed", env_id: str = "CooHOI-Carry-v0") -> str:
    """``preferred`` when available, else ``"default"`` (with a warning)."""
    if preferred == "default" or init_available(preferred, env_id):
        return preferred
    warnings.warn(f"init={preferred!r} is not available in this install (no reference sampler); using 'default'")
    return "default"

"""Snapshot and restore of a ``CoopCarryTorchEnv`` mid-episode, bit-exactly.

``--resume`` must continue *exactly* (same next update as an uninterrupted run), so the
checkpoint carries the physics of every world: the ``mujoco.batch`` integration state
(qpos, qvel, warm start, controls, mocap, ...), every per-world (expanded) model field (object
size and mass), the core's per-episode draws (scale, mass, variant, handle, target, step
counters) and its reset/noise RNGs, and the env's output caches.

The physics part is ``CarryCore.get_state()`` / ``set_state()``; this module adds the env's
output caches and turns arrays into tensors for the checkpoint.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch

from .checkpoint import generator_state

def _tensors(x: Any) -> Any:
    """numpy arrays → tensors, recursively (checkpoints load with weights_only=True)."""
    if isinstance(x, dict):
        return {k: _tensors(v) for k, v in x.items()}
    if isinstance(x, np.ndarray):
        return torch.from_numpy(np.array(x, copy=True))
    return x


def _arrays(x: Any) -> Any:
    if isinstance(x, dict):
        return {k: _arrays(v) for k, v in x.items()}
    if isinstance(x, torch.Tensor):
        return x.numpy()
    return x


def _t(a: np.ndarray) -> torch.Tensor:
    return torch.from_numpy(np.array(a, copy=True))


def get_env_state(env: Any) -> dict[str, Any]:
    """The restorable state of a ``CoopCarryTorchEnv`` (tensors and plain Python)."""
    core = env.core
    # the core's own snapshot: integration state, per-world model fields, draws, RNG states
    core_state = _tensors({k: v for k, v in core.get_state().items() if k not in ("rng", "noise_rng")})
    core_state["rng"] = generator_state(core.rng)
    core_state["noise_rng"] = generator_state(core._noise_rng)
    caches = {"obs": _t(env._obs), "amp": _t(env._amp), "info": {k: _t(v) for k, v in env._info.items()}}
    return {"num_worlds": int(env.num_worlds), "core": core_state, "caches": caches}


def set_env_state(env: Any, state: dict[str, Any]) -> None:
    """Restore ``get_env_state``'s output into an env built with the same config and size."""
    if int(state["num_worlds"]) != env.num_worlds:
        raise ValueError(f"env state is for {state['num_worlds']} worlds, this env has {env.num_worlds}")
    core, cs = env.core, state["core"]
    core.set_state(_arrays(cs))
    env._obs[...] = state["caches"]["obs"].numpy()
    env._amp[...] = state["caches"]["amp"].numpy()
    for k, v in state["caches"]["info"].items():
        env._info[k][...] = v.numpy()

"""Checkpoint I/O: atomic writes, ``torch.load(weights_only=True)`` loads, RNG state capture.

A checkpoint holds only tensors and plain Python (dict, list, tuple, str, int, float, bool,
None), so it loads with ``weights_only=True`` and never executes pickled code.
"""

from __future__ import annotations

import os
import random
from pathlib import Path
from typing import Any, Optional, Union

import numpy as np
import torch

PathLike = Union[str, os.PathLike]
CHECKPOINT_NAME = "checkpoint.pt"


def save_checkpoint(path: PathLike, payload: dict[str, Any]) -> Path:
    """Write ``payload`` to ``path`` atomically: a temporary file beside it, fsync, ``os.replace``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    try:
        with open(tmp, "wb") as f:
            torch.save(payload, f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


def resolve_checkpoint(run_or_checkpoint: PathLike) -> Path:
    """A run directory (→ its ``checkpoint.pt``) or a checkpoint file."""
    p = Path(run_or_checkpoint)
    if p.is_dir():
        p = p / CHECKPOINT_NAME
    if not p.is_file():
        raise FileNotFoundError(f"no checkpoint at {p}")
    return p


def load_checkpoint(run_or_checkpoint: PathLike, map_location: Any = "cpu") -> dict[str, Any]:
    """Load with ``weights_only=True`` (tensors and plain Python only)."""
    return torch.load(resolve_checkpoint(run_or_checkpoint), map_location=map_location, weights_only=True)


# ---------------------------------------------------------------------------- RNG states
def generator_state(g: np.random.Generator) -> dict[str, Any]:
    """A numpy Generator's bit-generator state as plain Python (ints, strs, dicts)."""
    return _plain(g.bit_generator.state)


def set_generator_state(g: np.random.Generator, state: dict[str, Any]) -> None:
    g.bit_generator.state = state


def _plain(x: Any) -> Any:
    if isinstance(x, dict):
        return {k: _plain(v) for k, v in x.items()}
    if isinstance(x, np.ndarray):
        return torch.from_numpy(x.copy())
    if isinstance(x, np.integer):
        return int(x)
    return x


def rng_state(numpy_generators: Optional[dict[str, np.random.Generator]] = None) -> dict[str, Any]:
    """torch (CPU and CUDA), Python ``random`` and named numpy Generators."""
    out: dict[str, Any] = {"torch": torch.get_rng_state(), "python": list(_py_state())}
    if torch.cuda.is_available() and torch.cuda.is_initialized():
        out["cuda"] = torch.cuda.get_rng_state_all()
    out["numpy"] = {k: generator_state(g) for k, g in (numpy_generators or {}).items()}
    return out


def _py_state() -> tuple:
    version, internal, gauss = random.getstate()
    return version, list(internal), gauss


def set_rng_state(state: dict[str, Any], numpy_generators: Optional[dict[str, np.random.Generator]] = None) -> None:
    torch.set_rng_state(state["torch"])
    if "cuda" in state and torch.cuda.is_available():
        torch.cuda.set_rng_state_all(state["cuda"])
    if "python" in state:
        version, internal, gauss = state["python"]
        random.setstate((version, tuple(internal), gauss))
    for k, g in (numpy_generators or {}).items():
        if k in state.get("numpy", {}):
            set_generator_state(g, state["numpy"][k])

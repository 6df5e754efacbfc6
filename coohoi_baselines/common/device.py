"""Where networks, replay buffers and env outputs live: ``"auto"`` = CUDA when present, else CPU."""

from __future__ import annotations

import torch


def check_device_name(name: str) -> None:
    """Raise ``ValueError`` naming ``name`` unless it is ``"auto"`` or a device torch can parse."""
    if name == "auto" or isinstance(name, torch.device):
        return
    try:
        torch.device(name)
    except (RuntimeError, TypeError) as err:
        raise ValueError(f"device={name!r} is not a torch device ({err})") from None


def resolve_device(name: str | torch.device) -> torch.device:
    """``"auto"`` → ``cuda`` if torch sees a GPU, else ``cpu``; other names as torch reads them.

    Raises ``ValueError`` naming the value for a device torch does not know or cannot use here.
    """
    if isinstance(name, torch.device):
        return name
    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    check_device_name(name)
    dev = torch.device(name)
    if dev.type == "cuda" and not torch.cuda.is_available():
        raise ValueError(f"device={name!r}: torch sees no CUDA GPU here (use 'cpu' or 'auto')")
    return dev

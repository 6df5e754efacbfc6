"""The one check behind every compiled kernel that takes named bundles unpacked in field order.

numba types a plain array argument in C but a namedtuple field by field in Python, so the faces
build namedtuple bundles by field name and unpack them (``*bundle``) into the kernel's plain
parameters. This holds the kernel's parameter list to the bundles' fields: a bundle whose fields
and the kernel's parameters drift apart fails on import, not as a silently wrong argument order.
"""

from __future__ import annotations

import inspect
from typing import Callable, Sequence


def check_kernel_parameters(kernel: Callable, leading: Sequence[str], bundles: Sequence[type]) -> None:
    """Raise RuntimeError unless the njit ``kernel``'s parameters are ``leading`` then every
    bundle's fields, in order."""
    want = tuple(leading) + tuple(f for b in bundles for f in b._fields)
    func = getattr(kernel, "py_func", kernel)
    got = tuple(inspect.signature(func).parameters)
    if got != want:
        raise RuntimeError(f"{func.__module__}.{func.__name__} parameters {got} != the bundles' fields {want}")


__all__ = ["check_kernel_parameters"]

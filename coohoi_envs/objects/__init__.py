"""Object library: a registry from category name to parameter dataclass (SPEC §3)."""

from __future__ import annotations

from typing import Any, Union

from .base import Handle, ObjectAsset, Primitive, assign_handles, end_handles, face_handles
from .box import BoxParams, LongBoxParams

# Category name → parameter dataclass whose ``build()`` returns an ObjectAsset.
OBJECT_CATEGORIES: dict[str, type] = {
    "box": BoxParams,
    "long_box": LongBoxParams,
}

ObjectLike = Union[str, ObjectAsset, Any]


def make_object(obj: ObjectLike) -> ObjectAsset:
    """An ObjectAsset from a category name, a parameter dataclass or an asset."""
    if isinstance(obj, ObjectAsset):
        return obj
    if isinstance(obj, str):
        if obj not in OBJECT_CATEGORIES:
            raise ValueError(f"unknown object {obj!r}; known: {sorted(OBJECT_CATEGORIES)}")
        return OBJECT_CATEGORIES[obj]().build()
    if hasattr(obj, "build"):
        return obj.build()
    raise ValueError(f"object must be a category name, parameters or an ObjectAsset, got {obj!r}")


__all__ = [
    "Handle", "ObjectAsset", "Primitive", "BoxParams", "LongBoxParams", "OBJECT_CATEGORIES",
    "make_object", "face_handles", "end_handles", "assign_handles",
]

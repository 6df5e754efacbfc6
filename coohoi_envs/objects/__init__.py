"""Object library: a registry from category name to parameter dataclass (SPEC §3)."""

from __future__ import annotations

from typing import Any, Union

from .base import (
    Handle, ObjectAsset, Primitive, assign_handles, end_handles, face_handles, long_handles, primitives_aabb,
    side_handles,
)
from .box import BoxParams, LongBoxParams
from .furniture import HighStoolParams, TableParams
from .mesh import load_mesh_object
from .pool import ObjectPool
from .seating import ArmchairParams, SofaParams

# Category name → parameter dataclass whose ``build()`` returns an ObjectAsset and whose
# ``sample(rng)`` draws dimensions from its realistic ranges.
OBJECT_CATEGORIES: dict[str, type] = {
    "box": BoxParams,
    "long_box": LongBoxParams,
    "table": TableParams,
    "armchair": ArmchairParams,
    "high_stool": HighStoolParams,
    "sofa": SofaParams,
}
LONG_CATEGORIES = ("long_box", "sofa")  # carried from the ends (2 agents) or sides (4)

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
    "Handle", "ObjectAsset", "Primitive", "BoxParams", "LongBoxParams", "TableParams", "HighStoolParams",
    "ArmchairParams", "SofaParams", "OBJECT_CATEGORIES", "LONG_CATEGORIES", "make_object", "load_mesh_object",
    "ObjectPool", "face_handles", "end_handles", "side_handles", "long_handles", "assign_handles", "primitives_aabb",
]

"""Termination and success terms (SPEC §6): pure numpy over leading batch dimensions."""

from __future__ import annotations

import numpy as np


def fallen(floor_contacts: np.ndarray, head_height: np.ndarray, min_head_height: float = 0.3) -> np.ndarray:
    """A body other than hands and feet touches the floor (contact counts (..., F)), or the head is low."""
    return np.any(floor_contacts > 0, axis=-1) | (head_height < min_head_height)


def kicked(object_pos: np.ndarray, object_vel: np.ndarray, max_height: float = 0.3, min_speed: float = 1.0) -> np.ndarray:
    """The object is low and sliding fast: kicked rather than carried (KET)."""
    return (object_pos[..., 2] < max_height) & (np.linalg.norm(object_vel[..., :2], axis=-1) > min_speed)


def distance_to_target(object_pos: np.ndarray, target_pos: np.ndarray) -> np.ndarray:
    """3-D distance of the object centre from its target centre, metres."""
    return np.linalg.norm(object_pos - target_pos, axis=-1)


def succeeded(object_pos: np.ndarray, target_pos: np.ndarray, radius: float = 0.2) -> np.ndarray:
    return distance_to_target(object_pos, target_pos) < radius


def lifted(object_height: np.ndarray, rest_height: np.ndarray, threshold: float = 0.1) -> np.ndarray:
    """Object centre at least ``threshold`` above its resting height."""
    return object_height >= rest_height + threshold


def placed(object_pos: np.ndarray, target_pos: np.ndarray, is_lifted: np.ndarray, radius: float = 0.2) -> np.ndarray:
    """Object set down within ``radius`` (xy) of its target."""
    return (np.linalg.norm((object_pos - target_pos)[..., :2], axis=-1) <= radius) & ~np.asarray(is_lifted, bool)

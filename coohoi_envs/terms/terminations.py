"""Termination and success terms (SPEC §6): pure numpy over leading batch dimensions."""

from __future__ import annotations

import numpy as np


def fallen(floor_contacts: np.ndarray, head_height: np.ndarray, min_head_height: float = 0.3,
           root_height: np.ndarray | None = None, min_root_height: float = 0.0) -> np.ndarray:
    """A body other than hands and feet touches the floor (contact counts (..., F)), or the head is
    low, or (``root_height`` given) the pelvis is below ``min_root_height``."""
    out = np.any(floor_contacts > 0, axis=-1) | (head_height < min_head_height)
    return out if root_height is None else out | (root_height < min_root_height)


def kicked(object_pos: np.ndarray, object_vel: np.ndarray, max_height: float = 0.3, min_speed: float = 1.0) -> np.ndarray:
    """The object is low and sliding fast: kicked rather than carried (KET)."""
    return (object_pos[..., 2] < max_height) & (np.linalg.norm(object_vel[..., :2], axis=-1) > min_speed)


def dropped(was_lifted: np.ndarray, is_lifted: np.ndarray, object_pos: np.ndarray, target_pos: np.ndarray,
            radius: float = 0.5) -> np.ndarray:
    """The object had been lifted (``was_lifted``, e.g. SPEC §6's lifted stage) and is down again
    (not ``is_lifted``) away from its target (not ``near`` it): set down in the wrong place."""
    return (np.asarray(was_lifted, bool) & ~np.asarray(is_lifted, bool)
            & ~near(object_pos, target_pos, radius))


# m: how deep into the object a body must press to count as resting on it (its distance sensors read
# min(signed distance, 0): 0 clear of it or just touching, below 0 pressed in, as a weight on a soft contact)
LEAN_DEPTH = 1e-4


def leaning(object_gaps: np.ndarray, gripped: np.ndarray, grip_distance: np.ndarray, bottom: np.ndarray,
            grip_radius: float = 0.1, lift_threshold: float = 0.05, depth: float = LEAN_DEPTH) -> np.ndarray:
    """(B,) A humanoid resting on the object instead of gripping it: some body of ``object_gaps``
    (B, A, k: the object distance sensors, min(signed distance, 0)) pressed deeper than ``depth``
    into it, while the episode has not gripped (``gripped`` (B,)), that agent's farther hand is off
    its grip point (``grip_distance`` (B, A) > ``grip_radius``) and the object rests (``bottom`` (B,)
    below ``lift_threshold``)."""
    pressed = np.any(object_gaps < -depth, axis=-1) & (grip_distance > grip_radius)
    return np.any(pressed, axis=-1) & ~np.asarray(gripped, bool) & (np.asarray(bottom) < lift_threshold)


def distance_to_target(object_pos: np.ndarray, target_pos: np.ndarray) -> np.ndarray:
    """3-D distance of the object centre from its target centre, metres."""
    return np.linalg.norm(object_pos - target_pos, axis=-1)


def succeeded(object_pos: np.ndarray, target_pos: np.ndarray, radius: float = 0.2) -> np.ndarray:
    return distance_to_target(object_pos, target_pos) < radius


def bottom_height(object_pos: np.ndarray, object_mat: np.ndarray, bbox_center: np.ndarray,
                  half_extents: np.ndarray) -> np.ndarray:
    """b of SPEC §5: height of the lowest corner of the object's bounding box.

    ``object_mat`` (..., 3, 3) rotates the object frame into the world; ``bbox_center`` and
    ``half_extents`` (..., 3) are the (scaled) bounding box in the object frame. 0 when the object
    rests on the floor, upright or tipped onto an edge.
    """
    up = object_mat[..., 2, :]  # world z of each object axis
    return (object_pos[..., 2] + np.sum(up * bbox_center, axis=-1)
            - np.sum(np.abs(up) * half_extents, axis=-1))


def lifted(bottom: np.ndarray, threshold: float = 0.05) -> np.ndarray:
    """The object's lowest corner is at least ``threshold`` above the floor (SPEC §5's b >= 0.05)."""
    return np.asarray(bottom) >= threshold


def near(object_pos: np.ndarray, target_pos: np.ndarray, radius: float = 0.5) -> np.ndarray:
    """The object centre is within ``radius`` (xy) of its target centre."""
    return np.linalg.norm((target_pos - object_pos)[..., :2], axis=-1) <= radius


def placed(object_pos: np.ndarray, target_pos: np.ndarray, is_lifted: np.ndarray, radius: float = 0.2) -> np.ndarray:
    """Object set down (not lifted) within ``radius`` (xy) of its target."""
    return near(object_pos, target_pos, radius) & ~np.asarray(is_lifted, bool)

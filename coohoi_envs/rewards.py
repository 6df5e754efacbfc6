"""Task reward terms (SPEC §5): pure numpy, batched over leading dimensions, each in [0, 1].

Vectors are (..., 3), quaternions (..., 4) wxyz; every function returns an array of shape (...).
"""

from __future__ import annotations

import numpy as np

TASK_WEIGHTS = (0.2, 0.4, 0.4)  # walk, held, target
MIN_FACE_SPEED = 0.1  # m/s: below it the root is not "moving" for the face reward


def _unit_xy(v: np.ndarray, min_norm: float = 1e-9) -> tuple[np.ndarray, np.ndarray]:
    """Unit xy part of v and its norm; zero where the norm is below ``min_norm``."""
    xy = v[..., :2]
    n = np.linalg.norm(xy, axis=-1)
    safe = np.where(n > min_norm, n, 1.0)
    return np.where((n > min_norm)[..., None], xy / safe[..., None], 0.0), n


def walk_reward(
    root_pos: np.ndarray,
    root_vel: np.ndarray,
    heading: np.ndarray,
    stand_point: np.ndarray,
    lifted: np.ndarray,
    target_speed: float = 1.0,
) -> np.ndarray:
    """r_walk: approach the stand point facing it; 1 within 0.2 m or once the object is lifted."""
    f = heading[..., :2]
    u, d = _unit_xy(stand_point - root_pos)
    speed = np.sum(u * root_vel[..., :2], axis=-1)
    approach = (
        0.4 * np.exp(-0.5 * d**2)
        + 0.4 * np.exp(-2.0 * np.maximum(0.0, target_speed - speed) ** 2)
        + 0.2 * np.maximum(0.0, np.sum(u * f, axis=-1)) ** 2
    )
    return np.where((d <= 0.2) | np.asarray(lifted, dtype=bool), 1.0, approach)


def held_reward(hand_pos: np.ndarray, held_point: np.ndarray, placed: np.ndarray) -> np.ndarray:
    """r_held: mean hand position at the held point; 1 once the object is placed."""
    r = np.exp(-5.0 * np.sum((hand_pos - held_point) ** 2, axis=-1))
    return np.where(np.asarray(placed, dtype=bool), 1.0, r)


def carry_reward(
    object_pos: np.ndarray, target_pos: np.ndarray, object_quat: np.ndarray, target_quat: np.ndarray
) -> np.ndarray:
    """r_carry: the object's position and orientation against the target pose."""
    diff = target_pos - object_pos
    e2 = np.sum(diff**2, axis=-1)
    exy2 = np.sum(diff[..., :2] ** 2, axis=-1)
    r_dir = np.sum(target_quat * object_quat, axis=-1) ** 2
    far = 0.5 * np.exp(-10.0 * e2) + 0.25 * np.exp(-0.5 * exy2) + 0.25 * r_dir
    near = 0.5 * np.exp(-10.0 * e2) + 0.25 * r_dir + 0.25
    return np.where(np.sqrt(e2) > 0.1, far, near)


def face_reward(
    root_pos: np.ndarray, root_vel: np.ndarray, heading: np.ndarray, target_pos: np.ndarray, backward: bool = True
) -> np.ndarray:
    """r_face: move along the facing direction, forwards or (``backward``) backwards towards the target.

    ``backward=False`` is the paper's "no reverse walk" ablation: only forward walking counts.
    """
    f = heading[..., :2]
    g = (target_pos - root_pos)[..., :2]
    sigma = np.where(np.sum(f * g, axis=-1) >= 0.0, 1.0, -1.0) if backward else 1.0
    v_hat, _ = _unit_xy(root_vel, MIN_FACE_SPEED)
    return np.maximum(0.0, sigma * np.sum(f * v_hat, axis=-1))


def target_reward(r_carry: np.ndarray, r_face: np.ndarray) -> np.ndarray:
    return 0.5 * r_carry + 0.5 * r_face


def task_reward(r_walk: np.ndarray, r_held: np.ndarray, r_carry: np.ndarray, r_face: np.ndarray) -> np.ndarray:
    """r_G = 0.2 r_walk + 0.4 r_held + 0.4 (0.5 r_carry + 0.5 r_face)."""
    w_walk, w_held, w_target = TASK_WEIGHTS
    return w_walk * r_walk + w_held * r_held + w_target * target_reward(r_carry, r_face)

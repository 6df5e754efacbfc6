"""Analytic limb IK on our humanoid (two-link chains: hip-knee-ankle, shoulder-elbow-hand)."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

# Rest offsets from SPEC §2 (metres).
PELVIS_TO_TORSO = np.array([0.0, 0.0, 0.236151])
HIP_OFFSET = {"right": np.array([0.0, -0.084887, 0.0]), "left": np.array([0.0, 0.084887, 0.0])}
SHOULDER_OFFSET = {"right": np.array([-0.02405, -0.18311, 0.2435]), "left": np.array([-0.02405, 0.18311, 0.2435])}
THIGH, SHIN = 0.421546, 0.40987
UPPER_ARM, LOWER_ARM = 0.274788, 0.258947


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def two_link_ik(base: np.ndarray, parent: Rotation, target: np.ndarray, l1: float, l2: float,
                pole: np.ndarray, bend: float) -> tuple[Rotation, np.ndarray]:
    """Chain base → joint (l1 along −z) → end (l2 along −z of a y-hinge) reaching ``target``.

    Batched over frames: base/target/pole (T, 3) world, parent (T,) world rotation of the chain's
    parent body. ``bend`` = +1 for a knee (shin swings back, knee points forward), −1 for an
    elbow. The middle joint is displaced towards ``pole``. Returns (local rotation of the first
    body relative to its parent (T,), hinge angle (T,)); out-of-reach targets are clipped to
    99.9 % of the chain length.
    """
    a = target - base
    d = np.clip(np.linalg.norm(a, axis=1), abs(l1 - l2) + 1e-6, 0.999 * (l1 + l2))
    cos_t = np.clip((d**2 - l1**2 - l2**2) / (2 * l1 * l2), -1.0, 1.0)
    theta = bend * np.arccos(cos_t)
    # Chain in the first body's frame with identity rotation: end at p0, joint at (0, 0, -l1).
    p0 = np.stack((-l2 * np.sin(theta), np.zeros_like(theta), -l1 - l2 * np.cos(theta)), axis=1)
    e1 = _unit(p0)
    e2 = np.tile([0.0, 1.0, 0.0], (len(theta), 1))
    e3 = np.cross(e1, e2)
    mid = np.array([0.0, 0.0, -1.0]) - e1 * e1[:, 2:3] * -1.0  # joint direction ⟂ e1
    sign = np.sign(np.sum(mid * e3, axis=1, keepdims=True))
    f1 = _unit(a)
    o = pole - f1 * np.sum(pole * f1, axis=1, keepdims=True)
    f3 = sign * _unit(o)
    f2 = np.cross(f3, f1)
    world = np.stack((f1, f2, f3), axis=2) @ np.stack((e1, e2, e3), axis=1)  # F1 · F0ᵀ
    return parent.inv() * Rotation.from_matrix(world), theta


def euler_xyz(r: Rotation, low: np.ndarray | None = None, high: np.ndarray | None = None) -> np.ndarray:
    """Intrinsic XYZ Euler angles (T, 3) of a 3-hinge joint.

    Of the two equivalent triples (a, b, c) and (a ± π, π − b, c ± π), each frame takes the one
    that violates the joint limits least (then the smaller angles): near b = ±π/2 scipy's
    principal branch can flip a and c by π although the other branch is well inside the limits.
    """
    e1 = r.as_euler("XYZ")
    if low is None:
        return e1
    wrap = lambda x: (x + np.pi) % (2 * np.pi) - np.pi  # noqa: E731
    e2 = wrap(np.stack((e1[:, 0] + np.pi, np.pi - e1[:, 1], e1[:, 2] + np.pi), axis=1))
    viol = lambda e: np.sum(np.maximum(low - e, 0) + np.maximum(e - high, 0), axis=1)  # noqa: E731
    score1 = viol(e1) * 100 + np.sum(np.abs(e1), axis=1)
    score2 = viol(e2) * 100 + np.sum(np.abs(e2), axis=1)
    return np.where((score2 < score1)[:, None], e2, e1)

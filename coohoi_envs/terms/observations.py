"""Observation terms (SPEC §4): pure, vectorised functions over leading batch dimensions.

Every function takes world-frame arrays and returns features local to the agent's heading frame
(origin: the root projected to the floor, rotated by the root's yaw only).
"""

from __future__ import annotations

from collections import OrderedDict

import numpy as np

from ..humanoid import JOINTS, JOINT_DOF_START, NUM_BODIES
from ..rotations import quat_to_tan_norm, yaw_of

HUMANOID_STATE_FIELDS: tuple[tuple[str, int], ...] = (
    ("root_height", 1),
    ("body_pos", 3 * (NUM_BODIES - 1)),
    ("body_rot", 6 * NUM_BODIES),
    ("body_vel", 3 * NUM_BODIES),
    ("body_ang_vel", 3 * NUM_BODIES),
)
TASK_FIELDS: tuple[tuple[str, int], ...] = (
    ("handle_bbox", 24),
    ("handle_pos", 3),
    ("handle_rot", 6),
    ("object_vel", 3),
    ("object_ang_vel", 3),
    ("target_bbox", 24),
    ("target_pos", 3),
    ("target_rot", 6),
    ("stand_point", 3),
)
HUMANOID_STATE_DIM = sum(n for _, n in HUMANOID_STATE_FIELDS)  # 223
TASK_DIM = sum(n for _, n in TASK_FIELDS)  # 75
AMP_FEATURE_DIM = 105
# joint rotations inside an AMP frame (amp_features' layout: root height 1, root rotation and
# velocities 12, then 16 three-dof joints as tan/norm 48 + 4 hinges)
AMP_JOINT_FEATURES = slice(13, 13 + 52)

# Vertex order of a handle box, as signs of its half-extents in the handle frame (x towards the
# object, z up). Fixed so that every handle presents its corners in the same order.
BOX_VERTEX_SIGNS = np.array(
    [[sx, sy, sz] for sx in (-1.0, 1.0) for sy in (-1.0, 1.0) for sz in (-1.0, 1.0)]
)


def observation_layout(observe_mass: bool = False) -> "OrderedDict[str, slice]":
    """Field name → slice into the observation vector (SPEC §9 ``obs_layout``)."""
    layout: OrderedDict[str, slice] = OrderedDict()
    start = 0
    fields = HUMANOID_STATE_FIELDS + TASK_FIELDS + ((("object_mass", 1),) if observe_mass else ())
    for name, size in fields:
        layout[name] = slice(start, start + size)
        start += size
    return layout


def heading_cos_sin(root_quat: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """cos and sin of the root's yaw (...)."""
    yaw = yaw_of(root_quat)
    return np.cos(yaw), np.sin(yaw)


def heading_from_mat(root_mat: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """cos and sin of the yaw of root rotation matrices (..., 3, 3): the x-axis's xy direction."""
    x, y = root_mat[..., 0, 0], root_mat[..., 1, 0]
    n = np.hypot(x, y)
    n = np.where(n > 1e-9, n, 1.0)  # x-axis vertical: any heading will do, keep it finite
    return x / n, y / n


def yaw_rotate_inv(v: np.ndarray, c: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Rotate vectors v (..., K, 3) by minus the yaw whose cos/sin are c, s (...)."""
    c = c[..., None]
    s = s[..., None]
    x, y = v[..., 0], v[..., 1]
    return np.stack((c * x + s * y, c * y - s * x, v[..., 2]), axis=-1)


def to_heading_frame(points: np.ndarray, root_pos: np.ndarray, c: np.ndarray, s: np.ndarray) -> np.ndarray:
    """World points (..., K, 3) → heading frames whose origins are roots (..., 3) on the floor."""
    origin = root_pos * np.array([1.0, 1.0, 0.0])
    return yaw_rotate_inv(points - origin[..., None, :], c, s)


def humanoid_state(
    body_pos: np.ndarray, body_mat: np.ndarray, body_vel: np.ndarray, body_ang_vel: np.ndarray,
    c: np.ndarray, s: np.ndarray,
) -> np.ndarray:
    """Humanoid state s (..., 223) from world-frame body arrays; body 0 is the root.

    ``body_mat`` (..., 15, 3, 3) are the bodies' rotation matrices (MuJoCo ``xmat``); the
    tan/norm rotation of a body is its rotated x- and z-axis, i.e. matrix columns 0 and 2.
    ``c``, ``s``: cos/sin of the root yaw (``heading_cos_sin``).
    """
    lead = body_pos.shape[:-2]
    n = body_pos.shape[-2]
    local_pos = to_heading_frame(body_pos[..., 1:, :], body_pos[..., 0, :], c, s)
    axes = np.concatenate((body_mat[..., :, 0], body_mat[..., :, 2]), axis=-1).reshape(*lead, 2 * n, 3)
    vels = np.concatenate((axes, body_vel, body_ang_vel), axis=-2)
    local = yaw_rotate_inv(vels, c, s).reshape(*lead, -1)
    return np.concatenate((body_pos[..., 0, 2:3], local_pos.reshape(*lead, -1), local), axis=-1)


def handle_world_geometry(
    object_pos: np.ndarray,
    object_mat: np.ndarray,
    handle_center: np.ndarray,
    handle_half: np.ndarray,
    handle_mat: np.ndarray,
    stand_offset: float | np.ndarray = 0.2,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """World geometry of a handle on an object at a pose.

    ``handle_center`` / ``handle_half`` are the handle box in the object frame, ``handle_half``
    along the handle frame's axes, ``handle_mat`` the handle frame's rotation in the object
    frame; ``object_mat`` the object's rotation (..., 3, 3). Returns (vertices (..., 8, 3) in
    ``BOX_VERTEX_SIGNS`` order, held point (..., 3), handle frame rotation (..., 3, 3), stand
    point (..., 3) on the floor, ``stand_offset`` outside the handle's outer face).
    """
    frame = object_mat @ handle_mat
    held = object_pos + np.einsum("...ij,...j->...i", object_mat, handle_center)
    corners = BOX_VERTEX_SIGNS * handle_half[..., None, :]  # (..., 8, 3)
    vertices = held[..., None, :] + corners @ np.swapaxes(frame, -1, -2)
    stand = held - (handle_half[..., 0:1] + stand_offset) * frame[..., :, 0]
    stand = stand * np.array([1.0, 1.0, 0.0])
    return vertices, held, frame, stand


def task_features(
    root_pos: np.ndarray,
    c: np.ndarray,
    s: np.ndarray,
    handle: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    target_handle: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    object_vel: np.ndarray,
    object_ang_vel: np.ndarray,
) -> np.ndarray:
    """Task features g (..., 75) from world-frame handle geometry (``handle_world_geometry``)."""
    verts, held, frame, stand = handle
    t_verts, t_held, t_frame, _ = target_handle
    lead = root_pos.shape[:-1]
    pts = np.concatenate((verts, held[..., None, :], t_verts, t_held[..., None, :], stand[..., None, :]), axis=-2)
    local = to_heading_frame(pts, root_pos, c, s)  # (..., 19, 3)
    dirs = np.stack((frame[..., :, 0], frame[..., :, 2], object_vel, object_ang_vel,
                     t_frame[..., :, 0], t_frame[..., :, 2]), axis=-2)
    ld = yaw_rotate_inv(dirs, c, s)  # (..., 6, 3)
    return np.concatenate(
        (
            local[..., 0:9, :].reshape(*lead, 27),
            ld[..., 0:4, :].reshape(*lead, 12),
            local[..., 9:18, :].reshape(*lead, 27),
            ld[..., 4:6, :].reshape(*lead, 6),
            local[..., 18, :],
        ),
        axis=-1,
    )


def euler_xyz_tan_norm(angles: np.ndarray) -> np.ndarray:
    """tan/norm (..., 6) of the intrinsic XYZ Euler rotation Rx(a)·Ry(b)·Rz(c), in closed form."""
    cos, sin = np.cos(angles), np.sin(angles)  # two ufunc calls, not six: small arrays are overhead-bound
    ca, cb, cc = cos[..., 0], cos[..., 1], cos[..., 2]
    sa, sb, sc = sin[..., 0], sin[..., 1], sin[..., 2]
    return np.stack(
        (cb * cc, ca * sc + sa * sb * cc, sa * sc - ca * sb * cc, sb, -sa * cb, ca * cb), axis=-1
    )


_THREE = np.array([s + k for (_, _, n), s in zip(JOINTS, JOINT_DOF_START) if n == 3 for k in range(3)])
_ONE = np.array([s for (_, _, n), s in zip(JOINTS, JOINT_DOF_START) if n == 1])


def joint_features(dof_pos: np.ndarray) -> np.ndarray:
    """Joint rotations for AMP (..., 52): 8 three-hinge joints as tan/norm, then 4 hinge angles."""
    lead = dof_pos.shape[:-1]
    three = euler_xyz_tan_norm(dof_pos[..., _THREE].reshape(*lead, -1, 3)).reshape(*lead, -1)
    return np.concatenate((three, dof_pos[..., _ONE]), axis=-1)


def amp_features(
    root_pos: np.ndarray,
    root_quat: np.ndarray,
    root_vel: np.ndarray,
    root_ang_vel: np.ndarray,
    dof_pos: np.ndarray,
    dof_vel: np.ndarray,
    key_body_pos: np.ndarray,
    heading: tuple[np.ndarray, np.ndarray] | None = None,
) -> np.ndarray:
    """AMP discriminator features of one frame (..., 105), SPEC §4.

    Layout: root height (1), root rotation without heading, tan/norm (6), local root linear and
    angular velocity (3 + 3), joint rotations (48 + 4), joint velocities (28), local positions of
    the hands and feet (12, order right hand, left hand, right foot, left foot).
    The same function serves the simulator (``info["amp_obs"]``) and motion clips.
    ``heading``: the root yaw's (cos, sin) when the caller already has them.
    """
    c, s = heading if heading is not None else heading_cos_sin(root_quat)
    lead = root_pos.shape[:-1]
    tn = quat_to_tan_norm(root_quat).reshape(*lead, 2, 3)
    vecs = np.concatenate(
        (tn, root_vel[..., None, :], root_ang_vel[..., None, :], key_body_pos - root_pos[..., None, :]), axis=-2
    )
    local = yaw_rotate_inv(vecs, c, s)
    return np.concatenate(
        (
            root_pos[..., 2:3],
            local[..., 0:4, :].reshape(*lead, 12),
            joint_features(dof_pos),
            dof_vel,
            local[..., 4:, :].reshape(*lead, -1),
        ),
        axis=-1,
    )

"""Forward kinematics and finite-difference velocities of clips on our humanoid (MuJoCo)."""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from scipy.spatial.transform import Rotation

from ..humanoid import BODY_NAMES, humanoid_model

FOOT_GEOMS = ("right_foot", "left_foot")
_BOX_CORNERS = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=np.float64)


def body_ids(model: mujoco.MjModel | None = None) -> np.ndarray:
    m = model or humanoid_model()
    return np.array([m.body(n).id for n in BODY_NAMES])


def finite_difference_qvel(qpos: np.ndarray, fps: float) -> np.ndarray:
    """MuJoCo qvel (T, 34) of a trajectory of free-root qpos (T, 35), central differences.

    Free-joint convention: linear velocity world-frame, angular velocity in the root's local frame
    (so that integrating qvel reproduces the clip), hinge rates.
    """
    t = qpos.shape[0]
    qvel = np.zeros((t, 34))
    if t < 2:
        return qvel
    qvel[:, 0:3] = np.gradient(qpos[:, 0:3], 1.0 / fps, axis=0)
    qvel[:, 6:] = np.gradient(qpos[:, 7:], 1.0 / fps, axis=0)
    r = Rotation.from_quat(qpos[:, 3:7], scalar_first=True)
    # Local angular velocity over each interval: rotvec(q_t^-1 q_t+1) * fps.
    w_mid = (r[:-1].inv() * r[1:]).as_rotvec() * fps  # (T-1, 3), local to frame t
    # A constant-rate interval's rotation vector is the same in the body frames at both ends
    # (it is the rotation's own axis), so neighbouring intervals average directly.
    w = np.empty((t, 3))
    w[0], w[-1] = w_mid[0], w_mid[-1]
    w[1:-1] = 0.5 * (w_mid[:-1] + w_mid[1:])
    qvel[:, 3:6] = w
    return qvel


@dataclass
class ClipKinematics:
    """Per-frame world-frame body quantities of a clip (15 bodies in SPEC order)."""

    body_pos: np.ndarray  # (T, 15, 3)
    body_quat: np.ndarray  # (T, 15, 4) wxyz
    body_vel: np.ndarray  # (T, 15, 3) linear velocity of each body origin
    body_ang_vel: np.ndarray  # (T, 15, 3) world angular velocity
    foot_lowest: np.ndarray  # (T, 2) lowest z of the right/left foot box geoms


def forward_kinematics(qpos: np.ndarray, qvel: np.ndarray | None = None) -> ClipKinematics:
    """MuJoCo FK (mj_kinematics, mj_comPos, mj_comVel) of every frame of the bare humanoid."""
    m = humanoid_model()
    d = mujoco.MjData(m)
    t = qpos.shape[0]
    ids = body_ids(m)
    geoms = [m.geom(g).id for g in FOOT_GEOMS]
    half = np.stack([m.geom_size[g] for g in geoms])  # (2, 3)
    pos = np.empty((t, len(ids), 3))
    quat = np.empty((t, len(ids), 4))
    vel = np.zeros((t, len(ids), 3))
    ang = np.zeros((t, len(ids), 3))
    low = np.empty((t, 2))
    # One C call chain per frame: cheap (≈10 µs), done once per clip at load.
    for i in range(t):
        d.qpos[:] = qpos[i]
        mujoco.mj_kinematics(m, d)
        pos[i] = d.xpos[ids]
        quat[i] = d.xquat[ids]
        for j, g in enumerate(geoms):
            corners = d.geom_xpos[g] + (_BOX_CORNERS * half[j]) @ d.geom_xmat[g].reshape(3, 3).T
            low[i, j] = corners[:, 2].min()
        if qvel is not None:
            d.qvel[:] = qvel[i]
            mujoco.mj_comPos(m, d)
            mujoco.mj_comVel(m, d)
            cvel = d.cvel[ids]  # (rot, lin) at the subtree COM of the root, world orientation
            com = d.subtree_com[m.body_rootid[ids]]
            ang[i] = cvel[:, :3]
            vel[i] = cvel[:, 3:] + np.cross(cvel[:, :3], pos[i] - com)
    return ClipKinematics(pos, quat, vel, ang, low)


def lowest_foot_height(qpos: np.ndarray) -> np.ndarray:
    """Lowest z of the two foot box geoms per frame, (T,)."""
    return forward_kinematics(qpos).foot_lowest.min(axis=1)

"""Walk-end starts: the humanoid states in which the policy's own walks reach the stand point, replayed.

Every clip-made start at the box (``stand_point``, ``grip``) stands where the pick-up clip stands;
a trained walk ends elsewhere (session 30: crouched, root 0.46-0.53 m high, the farther hand
0.24-0.32 m from its grip point), so the grip after a walk is never practised from where walks end.
A ``WalkEndBuffer`` keeps the humanoid state of the last ``CarryConfig.walk_end_capacity``
default and walking starts at the step SPEC §6's "reached" became true, relative to the frame of
the handle they walked to (origin: the centre of its outer face, x towards the object); a
``walk_end`` start puts one of them, drawn uniformly, at a fresh draw's handle. The box rests at
the draw's own size and mass; the state keeps its velocities. Until a walk has ended, the rows
start as ``stand_point`` starts.

The buffer lives in the core, one per env process, and is part of its snapshots (``CarryCore.get_state``),
so a checkpoint keeps it: before session 36 a resumed run started with it empty, and its walk_end
starts were stand-point starts until a walk reached (all of them in a run whose walks stopped
reaching).
"""

from __future__ import annotations

import numpy as np

from ..rotations import quat_from_yaw, quat_mul


def handle_face(object_xy: np.ndarray, object_mat: np.ndarray, h_center: np.ndarray, h_half_x: np.ndarray,
                h_mat: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(n, 2) xy of the centre of each handle's outer face and (n,) the heading of its frame's x
    axis (stand point → object), world frame, from the object's xy (n, 2) and rotation (n, 3, 3)
    and the handle's centre (n, 3, object frame), half depth (n,) and frame (n, 3, 3), all scaled."""
    frame = np.einsum("nij,njk->nik", object_mat, h_mat)
    heading = np.arctan2(frame[:, 1, 0], frame[:, 0, 0])
    fwd = np.stack((np.cos(heading), np.sin(heading)), axis=-1)
    held = object_xy + np.einsum("nij,nj->ni", object_mat, h_center)[:, :2]
    return held - h_half_x[:, None] * fwd, heading


def to_face_frame(xy: np.ndarray, heading: np.ndarray) -> np.ndarray:
    """(k, 2) world-frame vectors ``xy`` in the frames of headings ``heading`` (k,): (along, left)."""
    c, s = np.cos(heading), np.sin(heading)
    return np.stack((c * xy[:, 0] + s * xy[:, 1], -s * xy[:, 0] + c * xy[:, 1]), axis=-1)


def from_face_frame(xy: np.ndarray, heading: np.ndarray) -> np.ndarray:
    """(k, 2) (along, left) vectors ``xy`` of the frames of headings ``heading`` (k,) in the world frame."""
    return to_face_frame(xy, -heading)


class WalkEndBuffer:
    """A ring of single-agent humanoid states, each relative to its handle's face frame."""

    def __init__(self, capacity: int, nq: int, nv: int):
        self.capacity = int(capacity)
        self.qpos = np.zeros((self.capacity, nq))  # root xy, z, quat (yaw relative to the handle), dofs
        self.qvel = np.zeros((self.capacity, nv))  # root linear (handle frame), angular (local), dofs
        self.size = 0  # entries filled
        self.added = 0  # entries ever added (the next write goes to added % capacity)

    def add(self, qpos: np.ndarray, qvel: np.ndarray, face_xy: np.ndarray, heading: np.ndarray) -> None:
        """Keep humanoid states ``qpos`` (k, nq) / ``qvel`` (k, nv), world frame, relative to the
        faces at ``face_xy`` (k, 2) with headings ``heading`` (k,)."""
        k = qpos.shape[0]
        if k == 0:
            return
        q, v = qpos.copy(), qvel.copy()
        q[:, :2] = to_face_frame(qpos[:, :2] - face_xy, heading)
        q[:, 3:7] = quat_mul(quat_from_yaw(-heading), qpos[:, 3:7])
        v[:, :2] = to_face_frame(qvel[:, :2], heading)  # a free joint's linear velocity is world-frame
        slots = (self.added + np.arange(k)) % self.capacity
        self.qpos[slots], self.qvel[slots] = q, v
        self.added += k
        self.size = min(self.capacity, self.size + k)

    def entries(self) -> tuple[np.ndarray, np.ndarray]:
        """(size, nq), (size, nv): the kept states, oldest first, in their face frames (snapshots)."""
        order = (self.added - self.size + np.arange(self.size)) % self.capacity
        return self.qpos[order].copy(), self.qvel[order].copy()

    def load(self, qpos: np.ndarray, qvel: np.ndarray) -> None:
        """Replace the contents with ``entries()``'s output (of a buffer of any capacity: the latest
        ``capacity`` are kept), so that the next writes and draws continue as in the saved buffer."""
        q, v = np.asarray(qpos)[-self.capacity:], np.asarray(qvel)[-self.capacity:]
        if q.shape[1:] != self.qpos.shape[1:] or v.shape[1:] != self.qvel.shape[1:] or len(q) != len(v):
            raise ValueError(f"walk-end states of shapes {q.shape} / {v.shape} do not fit a buffer of "
                             f"{self.qpos.shape} / {self.qvel.shape}")
        self.qpos[:] = 0.0
        self.qvel[:] = 0.0
        self.qpos[:len(q)], self.qvel[:len(q)] = q, v
        self.size = self.added = len(q)

    def draw(self, rng: np.random.Generator, face_xy: np.ndarray, heading: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(k, nq), (k, nv): uniformly drawn states placed at faces ``face_xy`` (k, 2) / ``heading`` (k,)."""
        if self.size == 0:
            raise ValueError("walk_end starts: no walk has reached the stand point yet")
        pick = rng.integers(0, self.size, face_xy.shape[0])
        q, v = self.qpos[pick].copy(), self.qvel[pick].copy()
        q[:, :2] = face_xy + from_face_frame(q[:, :2], heading)
        q[:, 3:7] = quat_mul(quat_from_yaw(heading), q[:, 3:7])
        v[:, :2] = from_face_frame(v[:, :2], heading)
        return q, v


def world_faces(core, worlds: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``handle_face`` of the first agent's handle in worlds ``worlds`` of a CarryCore, now."""
    body = core.idx.object_body
    return handle_face(core._xpos[worlds, body, :2], core._xmat[worlds, body].reshape(-1, 3, 3),
                       core._h_center[worlds, 0], core._h_half[worlds, 0, 0], core._h_mat[worlds, 0])


def record_walk_ends(core, worlds: np.ndarray) -> None:
    """Keep the humanoid state of worlds ``worlds`` (single agent), relative to its handle's face."""
    if worlds.size == 0:
        return
    ix = core.idx
    r, v = ix.root_qpos[0], ix.root_qvel[0]
    qpos = np.concatenate((core._qpos[worlds, r:r + 7], core._qpos[worlds[:, None], ix.dof_qpos[0]]), axis=1)
    qvel = np.concatenate((core._qvel[worlds, v:v + 6], core._qvel[worlds[:, None], ix.dof_qvel[0]]), axis=1)
    core.walk_ends.add(qpos, qvel, *world_faces(core, worlds))


__all__ = ["WalkEndBuffer", "from_face_frame", "handle_face", "record_walk_ends", "to_face_frame", "world_faces"]

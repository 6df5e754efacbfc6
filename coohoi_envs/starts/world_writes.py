"""The per-world writes of an episode start, compiled: the default pose into MuJoCo's bound state
rows, and the episode's handle geometry into the core's per-world caches.

A reset touches one or two worlds at a time (random actions end ≈ 2 of 64 episodes a step), so
its numpy fancy-index writes cost per call, not per world: ≈ 30 of them were ≈ 0.1 ms of each
such env step (docs/benchmarks.md, issue 15). Each kernel takes named bundles unpacked in field
order, its parameter list checked on import (as ``terms.fused_terms``), and does every product in
the order the numpy version did: the same bits (``tests/test_world_writes.py``).
"""

from __future__ import annotations

from collections import namedtuple

from numba import njit

from ..kernel_args import check_kernel_parameters

PoseLayout = namedtuple("PoseLayout", "qpos0 root_qpos root_z object_qpos object_qvel target_mocap")
"""Where a world's pose lives: the model's qpos0 (nq,), each agent's root qpos address (A,), the
standing root height, the object's free-joint qpos / qvel addresses, the target's mocap body."""
StartPose = namedtuple("StartPose", "agent_pos agent_quat object_pos object_quat target_pos target_quat")
"""One reset's draws, rows = its worlds: root xy (n, A, 2), root quat (n, A, 4), object and target pose."""
SimRows = namedtuple("SimRows", "qpos qvel ctrl mocap_pos mocap_quat")
"""MuJoCo's bound per-world arrays the start writes (B, ...)."""
HandleSource = namedtuple("HandleSource", "handle_center handle_half handle_mat grip_points bbox_center half_extents")
"""The object pool's per-variant handle boxes (K, H, ...), grip points (K, H, 2, 3) and bounding boxes (K, 3)."""
HandleCache = namedtuple("HandleCache", "variant handle scale h_center h_half h_mat o_center o_half grip bbox_c bbox_e")
"""The core's per-world episode arrays: its draws (variant, handle, scale) and the caches filled from them."""


@njit(cache=True)
def _place_worlds(ids,
                  qpos0, root_qpos, root_z, object_qpos, object_qvel, target_mocap,
                  agent_pos, agent_quat, object_pos, object_quat, target_pos, target_quat,
                  qpos, qvel, ctrl, mocap_pos, mocap_quat):
    for i in range(ids.size):
        w = ids[i]
        qpos[w, :] = qpos0
        qvel[w, :] = 0.0
        ctrl[w, :] = 0.0
        for a in range(root_qpos.size):
            r = root_qpos[a]
            qpos[w, r] = agent_pos[i, a, 0]
            qpos[w, r + 1] = agent_pos[i, a, 1]
            qpos[w, r + 2] = root_z
            for c in range(4):
                qpos[w, r + 3 + c] = agent_quat[i, a, c]
        for c in range(3):
            qpos[w, object_qpos + c] = object_pos[i, c]
            mocap_pos[w, target_mocap, c] = target_pos[i, c]
        for c in range(4):
            qpos[w, object_qpos + 3 + c] = object_quat[i, c]
            mocap_quat[w, target_mocap, c] = target_quat[i, c]


def place_worlds(ids, layout: PoseLayout, pose: StartPose, sim: SimRows) -> None:
    """Worlds ``ids`` (rows of ``pose``) at the default start: qpos0 with each root at its drawn
    xy, standing height and heading, the object and the target marker at theirs, no velocity and
    zero controls."""
    _place_worlds(ids, *layout, *pose, *sim)


@njit(cache=True)
def _cache_handles(ids,
                   handle_center, handle_half, handle_mat, grip_points, bbox_center, half_extents,
                   variant, handle, scale, h_center, h_half, h_mat, o_center, o_half, grip, bbox_c, bbox_e):
    for i in range(ids.size):
        w = ids[i]
        v, s = variant[w], scale[w]
        for a in range(handle.shape[1]):
            h = handle[w, a]
            for c in range(3):
                h_center[w, a, c] = o_center[w, a, c] = handle_center[v, h, c] * s
                h_half[w, a, c] = o_half[w, a, c] = handle_half[v, h, c] * s
                for k in range(3):
                    h_mat[w, a, c, k] = handle_mat[v, h, c, k]
                for side in range(2):
                    grip[w, a, side, c] = grip_points[v, h, side, c] * s
        for c in range(3):
            bbox_c[w, c] = bbox_center[v, c] * s
            bbox_e[w, c] = half_extents[v, c] * s


def cache_handles(ids, source: HandleSource, cache: HandleCache) -> None:
    """Worlds ``ids``' handle boxes (observed boxes = the handle boxes), grip points and bounding
    box, object frame, scaled by each world's ``scale``."""
    _cache_handles(ids, *source, *cache)


def _check_arguments() -> None:
    """Each kernel's parameters must be its bundles' fields in order: a wrong order cannot pass."""
    check_kernel_parameters(_place_worlds, ("ids",), (PoseLayout, StartPose, SimRows))
    check_kernel_parameters(_cache_handles, ("ids",), (HandleSource, HandleCache))


_check_arguments()

__all__ = ["HandleCache", "HandleSource", "PoseLayout", "SimRows", "StartPose", "cache_handles", "place_worlds"]

"""Reference-state initialisation (issue 5 part 4): start episodes from motion-library frames.

A reference start puts each humanoid in a random library frame at its drawn position and
heading. A frame from a human–object clip (single agent, box-like object) also places the
object where the clip holds it relative to the humanoid — mid-carry with the box between the
hands — and picks the handle that faces the humanoid; the target keeps its drawn offset from
the object. The clip's box size fixes that world's size scale so the hands meet its faces.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .config import CarryConfig
from .objects import ObjectAsset
from .resets import EpisodeDraw
from .rotations import quat_rotate_inv, quat_to_mat

HOI_CATEGORIES = ("box",)  # objects whose shape the bundled HOI clips were made for


@dataclass
class ReferenceStart:
    rows: np.ndarray  # (k,) indices into the reset's n worlds that start from a reference frame
    qpos: np.ndarray  # (k, A, 35) humanoid root + dofs
    qvel: np.ndarray  # (k, A, 34)
    object_rows: np.ndarray  # (j,) subset of rows (positions into rows) whose object follows the clip
    object_qvel: np.ndarray  # (j, 6) free-joint velocity of the object (linear world, angular local)


def reference_start(
    cfg: CarryConfig, asset: ObjectAsset, library, d: EpisodeDraw, handle_mats: np.ndarray, rng: np.random.Generator
) -> ReferenceStart | None:
    """Choose reference starts for a reset of n worlds and edit ``d`` for those with an object."""
    n, A = d.agent_yaw.shape
    if cfg.init == "reference":
        rows = np.arange(n)
    else:
        rows = np.flatnonzero(rng.random(n) < cfg.reference_prob)
    if rows.size == 0:
        return None
    k = rows.size
    with_object = A == 1 and asset.name in HOI_CATEGORIES
    weights = library.weights if with_object else np.where(library.clip_has_object, 0.0, library.weights)
    if weights.sum() <= 0:
        raise ValueError("init reference: the motion set has no clips usable here (all human–object clips)")
    clip_ids = rng.choice(library.num_clips, size=k * A, p=weights / weights.sum())
    from .motions import place_states  # local: the env core does not need the motion package otherwise

    states = library.sample_states(k * A, rng, clip_ids=clip_ids)
    placed = place_states(states, d.agent_pos[rows].reshape(-1, 2), d.agent_yaw[rows].reshape(-1))
    qpos = placed["qpos"].reshape(k, A, -1)
    qvel = placed["qvel"].reshape(k, A, -1)

    obj = np.flatnonzero(placed["has_object"]) if with_object else np.zeros(0, dtype=np.int64)
    object_qvel = np.zeros((obj.size, 6))
    if obj.size:
        w = rows[obj]
        old_xy = d.object_pos[w, :2].copy()
        d.scale[w] = placed["object_size"][obj].mean(axis=1) / (2.0 * asset.half_extents.mean())
        d.object_pos[w] = placed["object_pos"][obj]
        d.object_quat[w] = placed["object_quat"][obj]
        d.target_pos[w, :2] += d.object_pos[w, :2] - old_xy
        d.target_pos[w, 2] = asset.rest_height * d.scale[w]
        # the handle facing the humanoid: its frame's x axis (towards the object) along the root heading
        heading = np.stack((np.cos(d.agent_yaw[w, 0]), np.sin(d.agent_yaw[w, 0]), np.zeros(obj.size)), axis=-1)
        hx = np.einsum("nij,hj->nhi", quat_to_mat(d.object_quat[w]), handle_mats[:, :, 0])  # (j, H, 3)
        d.handle[w, 0] = np.argmax(np.einsum("nhi,ni->nh", hx, heading), axis=1)
        object_qvel[:, :3] = placed["object_vel"][obj]
        object_qvel[:, 3:] = quat_rotate_inv(d.object_quat[w], placed["object_ang_vel"][obj])
    return ReferenceStart(rows=rows, qpos=qpos, qvel=qvel, object_rows=obj, object_qvel=object_qvel)


__all__ = ["ReferenceStart", "reference_start"]

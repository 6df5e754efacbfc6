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

from ..objects import ObjectAsset
from .resets import EpisodeDraw
from ..rotations import quat_rotate_inv, quat_to_mat

HOI_CATEGORIES = ("box",)  # objects whose shape the bundled HOI clips were made for
HOLD_TAG = "carry"  # clips whose frames hold the box lifted (carry_forward, carry_backward)


@dataclass
class Start:
    """One start type's part of a reset: ``rows`` index the reset's n worlds."""

    rows: np.ndarray  # (k,)
    qpos: np.ndarray  # (k, A, 35) root + dofs
    qvel: np.ndarray  # (k, A, 34)
    object_rows: np.ndarray  # (j,) positions into rows whose object pose the start set
    object_qvel: np.ndarray  # (j, 6) free-joint velocity (linear world, angular local)


def clips_tagged(library, tag: str) -> np.ndarray:
    """(C,) bool: the library's clips carrying ``tag`` (clip names and tags, not file positions)."""
    return np.array([tag in (c.tags or ()) or c.name == tag for c in library.clips], dtype=bool)


def reference_start(
    asset: ObjectAsset, library, d: EpisodeDraw, handle_mats: np.ndarray, rng: np.random.Generator,
    rows: np.ndarray, clips: np.ndarray | None = None, velocity_scale: float = 1.0,
    time_range: tuple[float, float] | None = None,
) -> Start:
    """Reference starts for worlds ``rows`` of a reset (single agent with a box: HOI frames place
    the object); edits ``d`` for those whose object follows the clip.

    ``clips``: (C,) bool, the library clips allowed (all by default); ``velocity_scale`` multiplies
    the clip's humanoid and object velocities (0: start at rest in the frame's pose);
    ``time_range``: (t0, t1) s, clip times drawn uniformly from it (all clips allowed must be long
    enough), instead of anywhere in the clip.
    """
    n, A = d.agent_yaw.shape
    with_object = A == 1 and asset.name in HOI_CATEGORIES
    weights = library.weights if with_object else np.where(library.clip_has_object, 0.0, library.weights)
    if clips is not None:
        weights = np.where(clips, weights, 0.0)
    if weights.sum() <= 0:
        raise ValueError("reference starts: the motion set has no clips usable here "
                         "(cooperative or non-box worlds take only clips without an object)")
    k = rows.size
    clip_ids = rng.choice(library.num_clips, size=k * A, p=weights / weights.sum())
    from ..motions import place_states  # local: the env core does not need the motion package otherwise

    times = None if time_range is None else rng.uniform(*time_range, size=k * A)
    states = library.sample_states(k * A, rng, clip_ids=clip_ids, times=times)
    placed = place_states(states, d.agent_pos[rows].reshape(-1, 2), d.agent_yaw[rows].reshape(-1))
    qpos = placed["qpos"].reshape(k, A, -1)
    qvel = placed["qvel"].reshape(k, A, -1) * velocity_scale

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
        object_qvel *= velocity_scale
    return Start(rows=rows, qpos=qpos, qvel=qvel, object_rows=obj, object_qvel=object_qvel)


def holding_start(asset: ObjectAsset, library, d: EpisodeDraw, handle_mats: np.ndarray,
                  rng: np.random.Generator, rows: np.ndarray) -> Start:
    """Holding starts: a frame of a carry clip (tag ``carry``), box squeezed between the hands and
    lifted, humanoid and box at rest (at the clip's walking speed, frozen PD targets drop the box)."""
    if d.agent_yaw.shape[1] != 1 or asset.name not in HOI_CATEGORIES:
        raise ValueError(f"holding starts need a single agent and one of {HOI_CATEGORIES} "
                         f"(the carry clips hold a box), got {d.agent_yaw.shape[1]} agent(s), {asset.name!r}")
    carry = clips_tagged(library, HOLD_TAG) & library.clip_has_object
    if not carry.any():
        raise ValueError("holding starts need carry clips (tag 'carry', with a box) in the motion set")
    return reference_start(asset, library, d, handle_mats, rng, rows, clips=carry, velocity_scale=0.0)


__all__ = ["HOI_CATEGORIES", "HOLD_TAG", "Start", "clips_tagged", "holding_start", "reference_start"]

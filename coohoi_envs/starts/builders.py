"""Curriculum starts (docs/env.md "Task layouts and starts"): where an episode begins.

Nine start types (config.START_TYPES), mixed per reset by ``CarryConfig.start_mix``:

- ``default``: standing at rest at the drawn position and heading (SPEC §3);
- ``reference``: a random motion-library frame (``reference_init``), velocities × ``reference_velocity_scale``;
- ``stand_point``: at the drawn handle, facing it, in the pick-up clip's pre-grasp pose (crouched,
  hands open beside the grip faces), box resting, at rest — the start of the lift;
- ``grip``: as ``stand_point``, in the pick-up clip's last frame before the lift (hands squeezed
  into the grip faces, box still resting, at the clip's size) — the start of the lift alone; with
  ``CarryConfig.grip_phase`` (training only), a frame of the reach-in before it instead, from the
  clip's first (standing at the box) to the grip frame — the grip's reverse curriculum;
- ``lift``: a pick-up clip frame during the lift, from the grip frame to the box's highest point
  (hands squeezing, box bottom 0–0.7 m up), at rest — the lift's reverse curriculum between
  ``grip`` (box on the floor) and ``holding`` (box up);
- ``holding``: a carry-clip frame with the box squeezed between the hands and lifted, at rest
  (zero velocities: at the clip's walking speed, frozen PD targets drop the box) — the start of the carry;
- ``walking``: at the default start's position and heading, mid-stride in a frame of one of
  ``CarryConfig.walking_clips`` (forward walks) at the clip's velocity — the walk from inside it;
- ``put_down``: a ``lift`` pose (the bundled put_down clip is the pick-up clip reversed, so its
  frames are these) with the target within ``near_radius`` of the held box, along its drawn
  offset — the put-down's reverse curriculum, from the box almost down to the top of the lift;
- ``walk_end``: a recorded state of the policy's own walk as it reached the stand point
  (``walk_end.WalkEndBuffer``), at the drawn handle — the grip from where walks end; with
  ``CarryConfig.walk_end_blend``, moved part of the way to the reach-in's first frame there.

Every builder returns a ``Start``: the humanoid state of its rows, PD targets at that pose, and the
object velocity of the rows whose object it placed. The core writes them and redoes any start that
puts a body inside the object as a default start.
"""

from __future__ import annotations

import weakref
from functools import lru_cache
from typing import Optional

import numpy as np

from ..config import START_TYPES
from ..humanoid import HAND_INDEX, humanoid_model
from ..motions.kinematics import lowest_foot_height
from ..objects import ObjectAsset
from .reference_init import HOI_CATEGORIES, Start, clips_tagged, holding_start, reference_start
from .resets import EpisodeDraw
from .walk_end import from_face_frame, handle_face
from ..rotations import quat_from_yaw, quat_mul, quat_rotate, quat_rotate_inv, quat_slerp, quat_to_mat, yaw_of

PRE_GRASP_GAP = 0.03  # m: a pre-grasp frame has both hands at least this far outside the grip faces
GRIP_DEPTH = 0.01  # m: a grip frame has both hand spheres at least this far into the grip faces
HAND_CLEARANCE = 0.01  # m: stand-point starts keep the hands this far outside the box's side faces
PICK_UP_TAG = "pick_up"
LIFT_TOP_TOL = 0.01  # m: the lift ends where the pick-up clip's box is this close to its highest point


@lru_cache(maxsize=1)
def hand_radius() -> float:
    """Radius of the humanoid's sphere hands (m)."""
    return float(humanoid_model().geom("right_hand").size[0])


_FRAMES: "weakref.WeakKeyDictionary[object, dict]" = weakref.WeakKeyDictionary()


def pre_grasp_frame(library) -> int:
    """Global frame index (cached per library) of the pick-up clip's pre-grasp pose: see ``_pick_up_frames``."""
    return _cached_frames(library)["pre_grasp"]


def lift_frames(library) -> tuple[int, int]:
    """(first, last) global frame indices (cached per library) of the pick-up clip's lift: from the
    grip frame to the first frame with the box within LIFT_TOP_TOL of its highest point."""
    f = _cached_frames(library)
    return f["grip"], f["top"]


def grip_frame(library) -> int:
    """Global frame index (cached per library) of the pick-up clip's grip pose: see ``_pick_up_frames``."""
    return _cached_frames(library)["grip"]


def _cached_frames(library) -> dict:
    if library not in _FRAMES:
        _FRAMES[library] = _pick_up_frames(library)
    return _FRAMES[library]


def _pick_up_frames(library) -> dict:
    """The pick-up clip (``clip``, its library index) and global frame indices in it: two start
    poses, the box still at rest in both:
    ``pre_grasp``, both hands at least PRE_GRASP_GAP outside its side faces, hands lowest (reached
    down, not yet closed); ``grip``, the last frame with both hands GRIP_DEPTH or more into the
    faces (closed, about to lift); ``top``, the first frame after it with the box within
    LIFT_TOP_TOL of its highest point (the lift done)."""
    ids = np.flatnonzero(clips_tagged(library, PICK_UP_TAG) & library.clip_has_object)
    if ids.size == 0:
        raise ValueError("stand_point starts need a pick-up clip (tag 'pick_up', with a box) in the motion set")
    c = int(ids[0])
    sl = slice(library.frame_offset[c], library.frame_offset[c] + library.num_frames[c])
    obj, quat = library.object_pos[sl], library.object_quat[sl]
    hands = library.body_pos[sl][:, list(HAND_INDEX)]  # (T, 2, 3)
    local = quat_rotate_inv(quat[:, None], hands - obj[:, None])
    half = 0.5 * library.object_size[c]
    gap = np.abs(local[..., 1]) - half[1] - hand_radius()  # beside the faces across the box
    resting = np.linalg.norm(obj - obj[0], axis=-1) < 1e-3
    ok = resting & (gap.min(axis=1) >= PRE_GRASP_GAP)
    closed = resting & (gap.max(axis=1) <= -GRIP_DEPTH)
    if not ok.any() or not closed.any():
        raise ValueError(f"clip {library.clip_names[c]!r} has no pre-grasp frame (box at rest, hands open) "
                         "or no grip frame (box at rest, hands closed on it)")
    z = hands[..., 2].mean(axis=1)
    grip = int(np.flatnonzero(closed)[-1])
    top = grip + int(np.argmax(obj[grip:, 2] >= obj[grip:, 2].max() - LIFT_TOP_TOL))
    return {"clip": c, "pre_grasp": int(sl.start + np.flatnonzero(ok)[np.argmin(z[ok])]),
            "grip": int(sl.start + grip), "top": int(sl.start + top)}


def clip_frame_at_box(library, frames: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Global pick-up clip ``frames`` (k,) relative to the clip's box, in the heading frame of the
    humanoid, which faces it: (k,) root yaw, (k, 3) box centre → root, (k, 2, 3) box centre → hands
    (HAND_INDEX order) and (k,) the root's distance behind the box's near face, m."""
    g = np.asarray(frames, dtype=np.int64)
    clip_half = 0.5 * library.object_size[_cached_frames(library)["clip"]]
    yaw0 = yaw_of(library.qpos[g, 3:7])
    to_local = quat_from_yaw(-yaw0)
    root_rel = quat_rotate(to_local, library.qpos[g, :3] - library.object_pos[g])
    hands_rel = quat_rotate(to_local[:, None], library.body_pos[g][:, list(HAND_INDEX)] - library.object_pos[g][:, None])
    return yaw0, root_rel, hands_rel, -root_rel[:, 0] - clip_half[0]


def clip_root_at_face(library, frames: np.ndarray, face: np.ndarray, heading: np.ndarray) -> np.ndarray:
    """(k, 7) root position and quaternion of pick-up clip ``frames`` (k,) placed at handle faces
    ``face`` (k, 2, the outer face's centre) with headings ``heading`` (k,, towards the object): the
    clip's distance behind the face and beside its line, facing it as in the clip; the clip's height."""
    g = np.asarray(frames, dtype=np.int64)
    yaw0, root_rel, _, face_dist = clip_frame_at_box(library, g)
    root = library.qpos[g, :7].copy()
    root[:, :2] = face + from_face_frame(np.stack((-face_dist, root_rel[:, 1]), axis=-1), heading)
    root[:, 3:7] = quat_mul(quat_from_yaw(heading - yaw0), library.qpos[g, 3:7])
    return root


def blend_towards_reach_in(st: Start, library, face: np.ndarray, heading: np.ndarray, alpha: np.ndarray) -> None:
    """Move the first humanoid of ``st``'s rows, in place, the share ``alpha`` (k,) of the way from
    its state to the pick-up clip's reach-in first frame (upright, hands over the box) at its handle
    (``face``, ``heading`` as ``clip_root_at_face``'s) and at rest: root position and joint angles
    linearly, root rotation by slerp, velocities times 1 - alpha (``CarryConfig.walk_end_blend``);
    then the root's height shifted so the lower foot is as high as the same share between the two
    ends' lower feet. Why: the linear blend of a crouch and the upright frame sinks the feet up to
    4.4 cm into the floor half way (the pick-up clip's own pre-grasp and first frames), and the
    contacts throw the humanoid off it: from session 34's R34D walk ends at shares 0.5-0.75,
    45-51 % fell (``benchmarks/walk_end_blend.py``)."""
    k = st.rows.size
    first = np.full(k, reach_frames(library)[0])
    clip = library.qpos[first].copy()
    clip[:, :7] = clip_root_at_face(library, first, face, heading)
    q, a = st.qpos[:, 0], np.asarray(alpha, dtype=np.float64)
    out = q + a[:, None] * (clip - q)
    out[:, 3:7] = quat_slerp(q[:, 3:7], clip[:, 3:7], a)
    # heights are placement-free (root xy and yaw): the clip frame's lower foot is one number
    low = lowest_foot_height(np.concatenate((q, out, library.qpos[first[:1]])))
    out[:, 2] += (1.0 - a) * low[:k] + a * low[-1] - low[k:2 * k]
    st.qpos[:, 0] = out
    st.qvel[:, 0] *= (1.0 - a)[:, None]


def stand_point_start(asset: ObjectAsset, library, d: EpisodeDraw, rows: np.ndarray, handle_mats: np.ndarray,
                      squeeze: bool = False, frames: Optional[np.ndarray] = None) -> Start:
    """Humanoids of ``rows`` in the pre-grasp pose at their drawn handle, facing it; box at rest.

    The pose keeps the clip's distance from the handle's outer face (the crouch's knees stay
    clear of it) and the clip's hand spacing. A box larger than the clip's is shrunk to the clip's
    size scale (the arms pass just over its top edges; larger boxes measured penetrating) or less,
    so the hands stay HAND_CLEARANCE outside its side faces; smaller boxes keep their scale.
    ``squeeze``: the grip pose instead (``grip_frame``), the box at the clip's size so the hands
    press into its faces as in the clip; ``frames`` (len(rows),): with ``squeeze``, these global
    pick-up clip frames instead of the grip frame (``reach_frames``' range: the reach-in practice
    of ``CarryConfig.grip_phase``), the box at the clip's size too.
    """
    w = rows
    k, A = w.size, d.agent_yaw.shape[1]
    if frames is None:
        g = np.full(k, grip_frame(library) if squeeze else pre_grasp_frame(library))
    elif squeeze:
        g = np.asarray(frames, dtype=np.int64)
    else:
        raise ValueError("stand_point_start: frames need squeeze=True (the box at the clip's size)")
    clip_half = 0.5 * library.object_size[_cached_frames(library)["clip"]]
    hands_rel = clip_frame_at_box(library, g)[2]  # the root's place: clip_root_at_face

    h_half = np.stack([x.half_extents for x in asset.handles])[d.handle[w, 0]]  # along the handle frame's axes
    reach = np.abs(hands_rel[..., 1]).min(axis=1) - hand_radius() - HAND_CLEARANCE
    clip_scale = clip_half.mean() / asset.half_extents.mean()  # the upper arms pass just over its top edges
    d.scale[w] = clip_scale if squeeze else np.minimum(d.scale[w], np.minimum(reach / h_half[:, 1], clip_scale))
    d.object_pos[w, 2] = d.target_pos[w, 2] = asset.rest_height * d.scale[w]
    face, heading = draw_faces(asset, d, w, handle_mats)  # the handle's outer face; heading: → object
    d.agent_yaw[w, 0] = heading
    qpos = np.repeat(library.qpos[g][:, None], A, axis=1)
    qpos[:, 0, :7] = clip_root_at_face(library, g, face, heading)
    d.agent_pos[w, 0] = qpos[:, 0, :2]
    return Start(rows=w, qpos=qpos, qvel=np.zeros((k, A, library.qvel.shape[1])),
                 object_rows=np.zeros(0, dtype=np.int64), object_qvel=np.zeros((0, 6)))


def draw_faces(asset: ObjectAsset, d: EpisodeDraw, rows: np.ndarray, handle_mats: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``walk_end.handle_face`` of each of ``rows``' drawn handle (first agent) at its drawn pose and scale."""
    h = d.handle[rows, 0]
    s = d.scale[rows]
    h_center = np.stack([x.center for x in asset.handles])[h] * s[:, None]
    h_half_x = np.stack([x.half_extents for x in asset.handles])[h, 0] * s
    return handle_face(d.object_pos[rows, :2], quat_to_mat(d.object_quat[rows]), h_center, h_half_x, handle_mats[h])


def reach_frames(library) -> tuple[int, int]:
    """(first, last) global frame indices of the pick-up clip's reach-in: its first frame (standing
    up at the box, hands over it) to the grip frame (crouched, hands squeezed into the faces)."""
    f = _cached_frames(library)
    return int(library.frame_offset[f["clip"]]), f["grip"]


def reach_in_frames(library, rng: np.random.Generator, n: int, phase: tuple[float, float]) -> np.ndarray:
    """(n,) global frames drawn uniformly from the share ``phase`` (lo, hi) of ``reach_frames``
    (0: the clip's first frame, 1: the grip frame; ``CarryConfig.grip_phase``)."""
    first, last = reach_frames(library)
    lo, hi = (int(round(first + p * (last - first))) for p in phase)
    return rng.integers(lo, hi + 1, size=n)


def lift_start(asset: ObjectAsset, library, d: EpisodeDraw, handle_mats: np.ndarray, rng: np.random.Generator,
               rows: np.ndarray, phase: tuple[float, float] = (0.0, 1.0)) -> Start:
    """Lift starts: a pick-up clip frame between its grip frame and the top of the lift (``lift_frames``),
    placed at the drawn position and heading with the box in the hands, humanoid and box at rest.
    ``phase`` (lo, hi): the share of the lift's time the frame is drawn from (``CarryConfig.lift_phase``)."""
    first, last = lift_frames(library)
    c = _cached_frames(library)["clip"]
    fps = float(library.fps[c])
    t0, t1 = (first - library.frame_offset[c]) / fps, (last - library.frame_offset[c]) / fps
    t = (t0 + phase[0] * (t1 - t0), t0 + phase[1] * (t1 - t0))
    clips = np.arange(library.num_clips) == c
    return reference_start(asset, library, d, handle_mats, rng, rows, clips=clips, velocity_scale=0.0, time_range=t)


def _put_down_rows(core, d: EpisodeDraw, rows: np.ndarray) -> Start:
    """Put-down starts: a lift pose, the target a uniform share of the way to ``near_radius``
    along its drawn offset from the held box (so near from the first step: set it down)."""
    st = lift_start(core.asset, core.motions, d, core.pool.handle_mat[0], core.rng, rows)
    if st.object_rows.size:
        w = rows[st.object_rows]
        dist = np.linalg.norm(d.target_pos[w, :2] - d.object_pos[w, :2], axis=1)
        reach = np.minimum(1.0, core.cfg.near_radius / np.maximum(dist, 1e-9))
        _target_along(d, w, (core.near_rng.random(w.size) * reach)[:, None])
    return st


def hand_clearance(core, worlds: np.ndarray) -> np.ndarray:
    """(k,) smallest distance of a hand sphere's surface outside the object's bounding box in
    worlds ``worlds`` of a CarryCore (m; negative: a hand is inside)."""
    hands = core._xpos[worlds][:, core.idx.body[0][list(HAND_INDEX)]]  # (k, 2, 3)
    obj = core._xpos[worlds, core.idx.object_body]
    mat = core._xmat[worlds, core.idx.object_body].reshape(-1, 3, 3)
    v, sc = core.variant[worlds], core.scale[worlds]
    local = np.einsum("kji,khj->khi", mat, hands - obj[:, None]) - (core._bbox_center[v] * sc[:, None])[:, None]
    half = (core.pool.half_extents[v] * sc[:, None])[:, None]
    outside = np.linalg.norm(np.maximum(np.abs(local) - half, 0.0), axis=-1)
    return outside.min(axis=1) - hand_radius()


def check_mix_supported(core, probs: np.ndarray, mix) -> None:
    """Fail now, with the reason, if a core cannot build a start its mix ``probs`` (over START_TYPES) asks for."""

    for name in ("holding", "grip", "lift", "put_down", "walk_end"):
        if probs[START_TYPES.index(name)] > 0 and (core.A != 1 or core.asset.name not in HOI_CATEGORIES):
            raise ValueError(f"start_mix {dict(mix)!r}: {name} starts need a single agent and one of "
                             f"{HOI_CATEGORIES} (the clips hold a box)")
    if any(probs[START_TYPES.index(name)] > 0 for name in ("stand_point", "grip", "lift", "put_down", "walk_end")):
        if core.A != 1:
            raise ValueError(f"start_mix {dict(mix)!r}: stand_point, grip, lift, put_down and walk_end starts are single-agent")
        pre_grasp_frame(core.motions)  # raises if the motion set has no pick-up clip
    if probs[START_TYPES.index("walking")] > 0:
        walking_clip_mask(core.motions, core.cfg.walking_clips)  # raises naming a missing clip


def _reference_rows(core, d: EpisodeDraw, rows: np.ndarray) -> Start:

    return reference_start(core.asset, core.motions, d, core.pool.handle_mat[0], core.rng, rows,
                           velocity_scale=core.cfg.reference_velocity_scale)


def walking_clip_mask(library, names) -> np.ndarray:
    """(C,) bool: the library's clips named in ``names`` (``CarryConfig.walking_clips``); each must
    be there and carry no object."""
    have = list(library.clip_names)
    missing = [n for n in names if n not in have]
    if missing:
        raise ValueError(f"walking_clips {missing} not in the motion set (its clips: {have})")
    mask = np.isin(np.asarray(have, dtype=object), list(names))
    if (mask & library.clip_has_object).any():
        raise ValueError(f"walking_clips {list(names)}: walking starts take clips without an object")
    return mask


def _walking_rows(core, d: EpisodeDraw, rows: np.ndarray) -> Start:
    mask = walking_clip_mask(core.motions, core.cfg.walking_clips)
    return reference_start(core.asset, core.motions, d, core.pool.handle_mat[0], core.rng, rows, clips=mask,
                           velocity_scale=1.0)


def _stand_point_rows(core, d: EpisodeDraw, rows: np.ndarray) -> Start:
    return stand_point_start(core.asset, core.motions, d, rows, core.pool.handle_mat[0])


def _walk_end_rows(core, d: EpisodeDraw, rows: np.ndarray) -> Start:
    # a recorded walk's end at the drawn handle; stand-point starts until a walk has ended
    if core.walk_ends.size == 0:
        return _stand_point_rows(core, d, rows)
    face, heading = draw_faces(core.asset, d, rows, core.pool.handle_mat[0])
    qpos, qvel = core.walk_ends.draw(core.rng, face, heading)
    st = Start(rows=rows, qpos=qpos[:, None], qvel=qvel[:, None], object_rows=np.zeros(0, dtype=np.int64),
               object_qvel=np.zeros((0, 6)))
    lo, hi = core.cfg.walk_end_blend
    if hi > 0:
        blend_towards_reach_in(st, core.motions, face, heading, core.rng.uniform(lo, hi, rows.size))
    d.agent_pos[rows, 0] = st.qpos[:, 0, :2]
    d.agent_yaw[rows, 0] = yaw_of(st.qpos[:, 0, 3:7])
    return st


def _grip_rows(core, d: EpisodeDraw, rows: np.ndarray) -> Start:
    phase = core.cfg.grip_phase
    frames = None if phase == (1.0, 1.0) else reach_in_frames(core.motions, core.rng, rows.size, phase)
    st = stand_point_start(core.asset, core.motions, d, rows, core.pool.handle_mat[0], squeeze=True, frames=frames)
    if frames is not None and any(core.cfg.grip_jitter):
        first, last = reach_frames(core.motions)
        jitter_root(st, d, core.rng, core.cfg.grip_jitter, 1.0 - (frames - first) / max(last - first, 1))
    return st


def jitter_root(st: Start, d: EpisodeDraw, rng: np.random.Generator, jitter: tuple[float, float],
                scale: np.ndarray) -> None:
    """Move the first humanoid of ``st``'s rows, in place, by uniform offsets of up to ``jitter``
    (metres along and beside its heading, degrees of heading) times ``scale`` (k,), turning the
    whole body about its root; ``d``'s agent pose follows (``CarryConfig.grip_jitter``)."""
    k = st.rows.size
    metres, degrees = jitter
    off = rng.uniform(-1.0, 1.0, (k, 2)) * (metres * scale)[:, None]
    turn = np.radians(degrees) * scale * rng.uniform(-1.0, 1.0, k)
    heading = d.agent_yaw[st.rows, 0]
    st.qpos[:, 0, :2] += from_face_frame(off, heading)
    st.qpos[:, 0, 3:7] = quat_mul(quat_from_yaw(turn), st.qpos[:, 0, 3:7])
    d.agent_pos[st.rows, 0] = st.qpos[:, 0, :2]
    d.agent_yaw[st.rows, 0] = heading + turn


def _holding_rows(core, d: EpisodeDraw, rows: np.ndarray) -> Start:
    st = _nearer_target(core, d, rows, holding_start(core.asset, core.motions, d, core.pool.handle_mat[0],
                                                     core.rng, rows))
    share = core.cfg.near_target_share
    if share > 0 and st.object_rows.size:  # put-down practice: a share of targets a random way along
        w = rows[st.object_rows]
        near = core.near_rng.random(w.size) < share
        _target_along(d, w[near], core.near_rng.random(int(near.sum()))[:, None])
    return st


def _lift_rows(core, d: EpisodeDraw, rows: np.ndarray) -> Start:
    return _nearer_target(core, d, rows, lift_start(core.asset, core.motions, d, core.pool.handle_mat[0],
                                                    core.rng, rows, core.cfg.lift_phase))


def _nearer_target(core, d: EpisodeDraw, rows: np.ndarray, st: Start) -> Start:
    """Starts with the box in the hands (holding, lift) take the carry curriculum's target distance."""
    s = core.holding_target_scale
    if s != 1.0 and st.object_rows.size:  # the carry curriculum: the target nearer the held box
        _target_along(d, rows[st.object_rows], s)
    return st


def _target_along(d: EpisodeDraw, worlds: np.ndarray, fraction) -> None:
    """Worlds ``worlds``' targets moved to ``fraction`` (a scalar or (k, 1)) of their xy offset from the box."""
    d.target_pos[worlds, :2] = d.object_pos[worlds, :2] + fraction * (d.target_pos[worlds, :2] - d.object_pos[worlds, :2])


# start-type code (config.START_TYPES) → builder(core, draw, rows) of those rows' Start; the
# default start is the draw itself
START_BUILDERS = {START_TYPES.index(name): build for name, build in (
    ("reference", _reference_rows), ("stand_point", _stand_point_rows), ("holding", _holding_rows),
    ("grip", _grip_rows), ("lift", _lift_rows), ("walking", _walking_rows),
    ("put_down", _put_down_rows), ("walk_end", _walk_end_rows))}

LIFTED_BOTTOM = 0.05  # m: SPEC §5's "lifted", the object's lowest bounding-box corner this high


def bottom_height(core) -> np.ndarray:
    """(B,) height above the floor of the lowest corner of each world's object bounding box (b of SPEC §5)."""
    from ..terms.observations import BOX_VERTEX_SIGNS

    v, sc = core.variant, core.scale[:, None]
    corners = (core._bbox_center[v] * sc)[:, None] + BOX_VERTEX_SIGNS * (core.pool.half_extents[v] * sc)[:, None]
    mat = core._xmat[:, core.idx.object_body].reshape(-1, 3, 3)
    world = core._xpos[:, core.idx.object_body][:, None] + np.einsum("bij,bkj->bki", mat, corners)
    return world[..., 2].min(axis=1)


__all__ = ["blend_towards_reach_in", "clip_root_at_face", "LIFTED_BOTTOM", "START_BUILDERS", "Start", "bottom_height", "check_mix_supported", "hand_clearance",
           "clip_frame_at_box", "clips_tagged", "draw_faces", "grip_frame", "reach_frames", "reach_in_frames", "walking_clip_mask", "hand_radius", "lift_frames", "lift_start", "pre_grasp_frame", "stand_point_start"]

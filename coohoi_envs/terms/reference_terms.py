"""``CarryCore.compute`` composed from the numpy term functions of SPEC §4–6.

This is the definition the compiled pass (``fused_terms``) is tested against
(tests/test_fused_terms.py): the same observation, AMP, reward, termination and stage-input
outputs, written with the pure functions of ``observations``, ``rewards`` and ``terminations``
over the core's bound simulator arrays. It draws no observation noise: the core adds that after
either pass, so a test can hold a noisy observation against a noise-free one of the same state.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Optional

import numpy as np

from . import observations as obs_terms
from . import rewards, terminations
from .fused_terms import LEFT_HAND, RIGHT_HAND
from ..humanoid import HEAD_INDEX, KEY_BODY_INDEX
from ..rotations import quat_to_mat

from ..step_result import REASONS, TERM_NAMES, StepResult

# a ``coohoi_envs.core.CarryCore``: the terms sit below the core, so its type is not imported here
CarryCore = Any


@dataclass
class Kinematics:
    """World-frame state of selected worlds, gathered once per compute."""

    body_pos: np.ndarray
    body_mat: np.ndarray
    body_vel: np.ndarray
    body_ang: np.ndarray
    root_pos: np.ndarray
    root_quat: np.ndarray
    root_vel: np.ndarray
    c: np.ndarray  # cos / sin of each root's yaw
    s: np.ndarray
    dof_pos: np.ndarray
    dof_vel: np.ndarray
    obj_pos: np.ndarray
    obj_quat: np.ndarray
    obj_vel: np.ndarray
    obj_ang: np.ndarray
    handle: tuple  # world geometry of each agent's handle now (verts, held, frame, stand)
    handle_half: np.ndarray  # (B, A, 3) each agent's handle box half-extents, scaled, handle frame
    seen: tuple  # ... as the observation describes it (the whole object under whole_object_obs)
    obj_mat: np.ndarray
    target: tuple  # ... and at the target pose
    grip: np.ndarray  # (B, A, 2, 3) each agent's grip points, left then right, world
    bottom: np.ndarray  # (B,) b of SPEC §5
    bbox_center: np.ndarray  # (B, 3) scaled, object frame
    bbox_half: np.ndarray
    target_pos: np.ndarray
    target_quat: np.ndarray
    mass: np.ndarray
    steps: np.ndarray
    floor_contacts: np.ndarray


def kinematics(core: "CarryCore", sel) -> Kinematics:
    """The state of worlds ``sel`` (a slice or index array) of ``core``."""
    ix, cfg = core.idx, core.cfg
    xpos, xmat, sensor = core._xpos[sel], core._xmat[sel], core._sensor[sel]
    B = xpos.shape[0]
    body_pos = xpos[:, ix.body]  # (B, A, 15, 3)
    body_mat = xmat[:, ix.body].reshape(B, core.A, -1, 3, 3)
    body_vel = sensor[:, ix.body_linvel]
    c, s = obs_terms.heading_from_mat(body_mat[:, :, 0])
    obj_pos = xpos[:, ix.object_body]
    obj_mat = xmat[:, ix.object_body].reshape(B, 1, 3, 3)
    h_mat = core._h_mat[sel]
    handle = obs_terms.handle_world_geometry(
        obj_pos[:, None], obj_mat, core._h_center[sel], core._h_half[sel], h_mat, cfg.stand_offset,
    )
    seen = handle
    if cfg.whole_object_obs:
        seen = obs_terms.handle_world_geometry(
            obj_pos[:, None], obj_mat, core._o_center[sel], core._o_half[sel], h_mat, cfg.stand_offset,
        )[:3] + (handle[3],)  # the stand point stays the handle's
    # the target pose's handle as the observation describes it (the whole object under whole_object_obs)
    target = obs_terms.handle_world_geometry(
        core.target_pos[sel][:, None], quat_to_mat(core.target_quat[sel])[:, None],
        core._o_center[sel], core._o_half[sel], h_mat, cfg.stand_offset,
    )
    grip = obj_pos[:, None, None] + np.einsum("bij,bakj->baki", obj_mat[:, 0], core._grip[sel])
    bbox_c, bbox_e = core._bbox_c[sel], core._bbox_e[sel]
    qpos, qvel = core._qpos[sel], core._qvel[sel]
    return Kinematics(
        body_pos=body_pos, body_mat=body_mat, body_vel=body_vel, body_ang=sensor[:, ix.body_angvel],
        root_pos=body_pos[:, :, 0], root_quat=core._xquat[sel][:, ix.body[:, 0]], root_vel=body_vel[:, :, 0],
        c=c, s=s, dof_pos=qpos[:, ix.dof_qpos], dof_vel=qvel[:, ix.dof_qvel],
        obj_pos=obj_pos, obj_quat=core._xquat[sel][:, ix.object_body],
        obj_vel=sensor[:, ix.object_linvel], obj_ang=sensor[:, ix.object_angvel],
        handle=handle, handle_half=core._h_half[sel], seen=seen, target=target, obj_mat=obj_mat[:, 0], grip=grip,
        bottom=terminations.bottom_height(obj_pos, obj_mat[:, 0], bbox_c, bbox_e),
        bbox_center=bbox_c, bbox_half=bbox_e,
        target_pos=core.target_pos[sel], target_quat=core.target_quat[sel],
        mass=core.mass[sel], steps=core.steps[sel], floor_contacts=sensor[:, ix.fall_contact],
    )


def observe(core: "CarryCore", k: Kinematics) -> np.ndarray:
    """The (B, A, D) float32 observation of SPEC §4, without observation noise."""
    B, A = k.body_pos.shape[:2]
    state = obs_terms.humanoid_state(k.body_pos, k.body_mat, k.body_vel, k.body_ang, k.c, k.s)
    rep = lambda x: np.broadcast_to(x[:, None], (B, A) + x.shape[1:])  # noqa: E731
    task = obs_terms.task_features(k.root_pos, k.c, k.s, k.seen, k.target, rep(k.obj_vel), rep(k.obj_ang))
    if not core.cfg.use_stand_point:
        task[..., -3:] = 0.0  # the stand point slice
    parts = [state, task]
    if core.cfg.observe_mass:
        parts.append(np.broadcast_to(k.mass[:, None, None], (B, A, 1)))
    return np.concatenate(parts, axis=-1).astype(np.float32)


def walk_target(core: "CarryCore", k: Kinematics) -> np.ndarray:
    """(B, A, 3) where r_walk leads each agent: its stand point, or the nearest face point."""
    return k.handle[3] if core.cfg.use_stand_point else nearest_face_point(k)


def hands(k: Kinematics) -> np.ndarray:
    """(B, A, 2, 3) each agent's hand positions, left then right (the grip points' order)."""
    return k.body_pos[:, :, [LEFT_HAND, RIGHT_HAND]]


def grip_distance(k: Kinematics) -> np.ndarray:
    """(B, A) each agent's farther hand's distance from its grip point (StepResult.grip_distance)."""
    return np.linalg.norm(hands(k) - k.grip, axis=-1).max(axis=-1)


def reward_terms(core: "CarryCore", k: Kinematics) -> tuple[np.ndarray, dict]:
    """r_G per agent (B, A) and every term (SPEC §5); r_lift and r_carry are the team's."""
    cfg = core.cfg
    B, A = k.body_pos.shape[:2]
    is_lifted = terminations.lifted(k.bottom, cfg.lift_threshold)
    is_near = terminations.near(k.obj_pos, k.target_pos, cfg.near_radius)
    is_placed = terminations.placed(k.obj_pos, k.target_pos, is_lifted, cfg.place_radius)
    heading = np.stack((k.c, k.s), axis=-1)
    r_walk = rewards.walk_reward(k.root_pos, k.root_vel, heading, walk_target(core, k), k.handle[1],
                                 is_lifted[:, None], cfg.target_speed)
    r_held = rewards.held_reward(hands(k), k.grip, is_placed[:, None], cfg.held_sharpness)
    r_lift = rewards.lift_reward(k.bottom, is_near, cfg.lift_height)
    r_carry = rewards.carry_reward(k.obj_pos, k.target_pos, k.obj_quat, k.target_quat, is_lifted, cfg.near_radius)
    r_face = rewards.face_reward(k.root_pos, k.root_vel, heading, k.target_pos[:, None], cfg.face_backward,
                                 is_near[:, None] if cfg.face_done_near else None)
    r_speed = rewards.carry_speed_reward(k.obj_pos, k.obj_vel, k.target_pos, is_lifted, is_near, cfg.target_speed)
    r_put = rewards.put_reward(k.obj_pos, k.target_pos, k.bottom, is_near, cfg.put_sharpness)
    r_stance = rewards.stance_reward(k.root_pos, heading, k.handle[1], k.handle[2][..., 0], k.handle_half[..., 0],
                                     is_lifted[:, None], cfg.stance_range, cfg.stance_sharpness,
                                     grip_distance(k), cfg.stance_height, cfg.stance_reach)
    r_g = rewards.task_reward(r_walk, r_held, r_lift[:, None], r_carry[:, None], r_face, cfg.face_weight,
                              cfg.task_weights, r_speed[:, None], cfg.carry_speed_weight, r_put[:, None], cfg.put_weight,
                              r_stance, cfg.stance_weight)
    if cfg.shared_reward:
        r_g = np.broadcast_to(r_g.mean(axis=1, keepdims=True), (B, A))
    both = (B, A)
    terms = {
        "reward_walk": r_walk, "reward_held": r_held, "reward_lift": np.broadcast_to(r_lift[:, None], both),
        "reward_carry": np.broadcast_to(r_carry[:, None], both), "reward_face": r_face,
        "reward_carry_speed": np.broadcast_to(r_speed[:, None], both),
        "reward_put": np.broadcast_to(r_put[:, None], both), "reward_stance": r_stance,
    }
    return r_g.astype(np.float32), terms


def nearest_face_point(k: Kinematics) -> np.ndarray:
    """(B, A, 3) the point of the object's footprint nearest each root, on the floor (no stand point)."""
    e, c = k.bbox_half[:, None], k.bbox_center[:, None]  # (B, 1, 3)
    local = np.einsum("bji,baj->bai", k.obj_mat, k.root_pos - k.obj_pos[:, None]) - c  # root in the object frame
    nearest = np.clip(local, -e, e) + c
    world = k.obj_pos[:, None] + np.einsum("bij,baj->bai", k.obj_mat, nearest)
    return world * np.array([1.0, 1.0, 0.0])


def termination_terms(core: "CarryCore", k: Kinematics) -> tuple[np.ndarray, np.ndarray]:
    """Per-world terminated flag and reason code (SPEC §6): one agent's fall ends the world."""

    cfg = core.cfg
    fall = terminations.fallen(k.floor_contacts, k.body_pos[:, :, HEAD_INDEX, 2], cfg.fall_head_height,
                               k.body_pos[:, :, 0, 2], cfg.fall_root_height).any(axis=1)
    kick = terminations.kicked(k.obj_pos, k.obj_vel, cfg.kick_height, cfg.kick_speed)
    live = k.steps >= cfg.termination_grace_steps
    fall &= live
    kick &= live & ~fall
    reason = np.zeros(fall.shape[0], dtype=np.int8)
    reason[fall] = REASONS.index("fall")
    reason[kick] = REASONS.index("kick")
    return fall | kick, reason


def compute_reference(core: "CarryCore", ids: Optional[np.ndarray] = None, rewards_on: bool = True) -> "StepResult":
    """``core.compute(ids, rewards_on)`` from the numpy term functions, noise-free."""

    k = kinematics(core, slice(None) if ids is None else np.asarray(ids, dtype=np.int64))
    B, A = k.body_pos.shape[:2]
    amp = obs_terms.amp_features(
        k.root_pos, k.root_quat, k.root_vel, k.body_ang[:, :, 0], k.dof_pos, k.dof_vel,
        k.body_pos[:, :, list(KEY_BODY_INDEX)], heading=(k.c, k.s),
    ).astype(np.float32)
    distance = terminations.distance_to_target(k.obj_pos, k.target_pos)
    if rewards_on:
        reward, terms = reward_terms(core, k)
        terminated, reason = termination_terms(core, k)
    else:
        reward = np.zeros((B, A), np.float32)
        terms = {name: np.zeros((B, A)) for name in TERM_NAMES}
        terminated, reason = np.zeros(B, bool), np.zeros(B, np.int8)
    stand_distance = np.linalg.norm((walk_target(core, k) - k.root_pos)[..., :2], axis=-1)
    return StepResult(
        obs=observe(core, k), reward=reward, terms=terms, terminated=terminated,
        truncated=k.steps >= core.cfg.max_episode_steps, reason=reason,
        success=distance < core.cfg.success_radius, distance=distance, amp_obs=amp,
        bottom=k.bottom, stand_distance=stand_distance, root_speed=np.linalg.norm(k.root_vel, axis=-1),
        grip_distance=grip_distance(k),
    )

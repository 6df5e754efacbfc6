"""The core's hot path: SPEC §4–6 observation, AMP, reward, termination and stage-metric terms
in one compiled pass over the selected worlds × agents, read straight from MuJoCo's bound arrays.

The numpy functions of ``observations``, ``rewards`` and ``terminations`` define the terms (they
also serve motion clips and the tests); this module transcribes their composition in
``reference_terms`` for the simulator's state layout. At the sizes the env runs (tens of worlds)
the numpy composition is bound by per-call overhead: ≈ 1 ms a call against ≈ 0.05 ms here
(docs/benchmarks.md). ``tests/test_fused_terms.py`` holds the two equal over random states and
every config branch.

``carry_terms`` takes a few named bundles (``SimState``, ``SimIndex``, ``Episode``,
``Settings``, ``Outputs``: namedtuples of arrays, built by field name) and unpacks them in field
order into the compiled kernel, whose parameter list is checked against the fields on import:
no argument can be passed in the wrong position.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np
from numba import njit

from ..humanoid import HAND_INDEX, HEAD_INDEX, KEY_BODY_INDEX
from ..kernel_args import check_kernel_parameters
from .observations import _ONE, _THREE, BOX_VERTEX_SIGNS
from .rewards import MIN_FACE_SPEED, STANCE_LEVER, WALK_DONE_RADIUS

SimState = namedtuple("SimState", "xpos xmat xquat sensor qpos qvel")
"""MuJoCo's bound per-world arrays (B, ...)."""
SimIndex = namedtuple("SimIndex", "body linvel angvel fall_contact dof_qpos dof_qvel obj_body obj_linvel obj_angvel")
"""Where each agent's bodies, sensors and joints sit in those arrays (``scene.SceneIndex``)."""
Episode = namedtuple("Episode", "h_center h_half h_mat o_center o_half grip bbox_center bbox_half "
                                "target_pos target_quat mass steps")
"""Per-world episode draws, object frame and scaled: handle boxes (B, A, 3 / 3,3), the observed
boxes, grip points (B, A, 2, 3) left/right, bounding box (B, 3), target pose, mass, step count."""
Settings = namedtuple("Settings", "flags params")
"""The config values the kernel reads: int64 flags and float64 parameters (slots F_*, P_*)."""
Outputs = namedtuple("Outputs", "obs amp terms reward terminated reason truncated success distance "
                                "bottom stand_distance root_speed grip_distance")
"""What the kernel fills, rows = the selected worlds (see ``carry_terms``)."""

F_USE_STAND, F_WHOLE_OBJECT, F_OBSERVE_MASS, F_SHARED, F_BACKWARD, F_GRACE, F_MAX_STEPS, F_FACE_NEAR = range(8)
(P_STAND_OFFSET, P_TARGET_SPEED, P_LIFT, P_LIFT_HEIGHT, P_NEAR, P_PLACE, P_SUCCESS, P_HEAD, P_KICK_H, P_KICK_V,
 P_W_WALK, P_W_HELD, P_W_LIFT, P_W_CARRY, P_W_FACE, P_ROOT, P_HELD_K, P_W_SPEED, P_W_PUT, P_PUT_K,
 P_W_STANCE, P_STANCE_K, P_STANCE_LO, P_STANCE_HI, P_STANCE_ZLO, P_STANCE_ZHI, P_STANCE_DLO, P_STANCE_DHI) = range(28)
LEFT_HAND, RIGHT_HAND = HAND_INDEX[1], HAND_INDEX[0]  # HAND_INDEX is (right, left); grips are left first
KEYS = np.array(KEY_BODY_INDEX, dtype=np.int64)
SIGNS = np.ascontiguousarray(BOX_VERTEX_SIGNS)
THREE = np.ascontiguousarray(_THREE.reshape(-1, 3), dtype=np.int64)
ONE = np.ascontiguousarray(_ONE, dtype=np.int64)


def pack_config(cfg) -> Settings:
    """The config values the kernel reads, as ``Settings`` (int64 flags, float64 parameters)."""
    flags = np.array([cfg.use_stand_point, cfg.whole_object_obs, cfg.observe_mass, cfg.shared_reward,
                      cfg.face_backward, cfg.termination_grace_steps, cfg.max_episode_steps, cfg.face_done_near],
                     dtype=np.int64)
    params = np.array([cfg.stand_offset, cfg.target_speed, cfg.lift_threshold, cfg.lift_height, cfg.near_radius,
                       cfg.place_radius, cfg.success_radius, cfg.fall_head_height, cfg.kick_height, cfg.kick_speed,
                       *cfg.task_weights, cfg.face_weight, cfg.fall_root_height, cfg.held_sharpness,
                       cfg.carry_speed_weight, cfg.put_weight, cfg.put_sharpness,
                       cfg.stance_weight, cfg.stance_sharpness, *cfg.stance_range, *cfg.stance_height, *cfg.stance_reach],
                      dtype=np.float64)
    return Settings(flags=flags, params=params)


@njit(cache=True, inline="always")
def _put_local(out, j, vx, vy, vz, c, s):
    """out[j:j+3] = the vector rotated by minus the heading yaw (observations.yaw_rotate_inv)."""
    out[j] = c * vx + s * vy
    out[j + 1] = c * vy - s * vx
    out[j + 2] = vz


@njit(cache=True)
def _handle_geometry(op, om, center, half, hmat, offset, verts, held, frame, stand):
    """observations.handle_world_geometry for one handle: fills verts (8,3), held, frame, stand."""
    for i in range(3):
        for j in range(3):
            frame[i, j] = om[3 * i] * hmat[0, j] + om[3 * i + 1] * hmat[1, j] + om[3 * i + 2] * hmat[2, j]
        held[i] = op[i] + om[3 * i] * center[0] + om[3 * i + 1] * center[1] + om[3 * i + 2] * center[2]
    for v in range(8):
        for i in range(3):
            acc = held[i]
            for j in range(3):
                acc += frame[i, j] * SIGNS[v, j] * half[j]
            verts[v, i] = acc
    for i in range(2):
        stand[i] = held[i] - (half[0] + offset) * frame[i, 0]
    stand[2] = 0.0


@njit(cache=True)
def _put_box(o, j, verts, held, frame, rp, c, s):
    """A handle box in the heading frame at o[j:j+33]: 8 vertices, held point, frame x and z axes."""
    for v in range(8):
        _put_local(o, j + 3 * v, verts[v, 0] - rp[0], verts[v, 1] - rp[1], verts[v, 2], c, s)
    _put_local(o, j + 24, held[0] - rp[0], held[1] - rp[1], held[2], c, s)
    _put_local(o, j + 27, frame[0, 0], frame[1, 0], frame[2, 0], c, s)
    _put_local(o, j + 30, frame[0, 2], frame[1, 2], frame[2, 2], c, s)
    return j + 33


@njit(cache=True)
def _quat_to_mat(q, m):
    """rotations.quat_to_mat of a unit wxyz quaternion into a row-major 9-vector."""
    w, x, y, z = q[0], q[1], q[2], q[3]
    m[0], m[1], m[2] = 1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)
    m[3], m[4], m[5] = 2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)
    m[6], m[7], m[8] = 2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)


@njit(cache=True)
def _unit_xy(x, y, min_norm):
    n = math.sqrt(x * x + y * y)
    if n > min_norm:
        return x / n, y / n, n
    return 0.0, 0.0, n


@njit(cache=True, inline="always")
def _speed_score(s, target_speed):
    """rewards.speed_score of one speed."""
    return math.exp(-2.0 * max(0.0, target_speed - s) ** 2) if s > 0.0 else 0.0


KERNEL_BUNDLES = (SimState, SimIndex, Episode, Settings, Outputs)


def carry_terms(worlds: np.ndarray, st: SimState, ix: SimIndex, ep: Episode, cfg: Settings, with_rewards: bool,
                out: Outputs) -> None:
    """Fill ``out`` (rows = ``worlds``) from the simulator state ``st`` (``SimState``) of those
    worlds, laid out as ``ix`` (``SimIndex``) says, and their episode draws ``ep`` (``Episode``).

    out.obs (n, A, D) float32, amp (n, A, 105) float32, terms (8, n, A) float64 in
    ``core.TERM_NAMES`` order, reward (n, A) float32; per world terminated / reason / truncated /
    success / distance and bottom (the object's lowest-corner height b); per agent the stage
    inputs stand_distance (root to the walk target, xy), root_speed and grip_distance (the
    farther hand from its grip point). ``with_rewards`` false leaves rewards and terminations zero.
    """
    # The bundles are unpacked here, in their field order, into the compiled kernel's plain
    # arguments: numba types a plain array argument in C but a namedtuple field by field in
    # Python (≈ 0.1 ms a call for these five), and the kernel rebuilds the bundles inside.
    _carry_terms(worlds, with_rewards, *st, *ix, *ep, *cfg, *out)


@njit(cache=True)
def _carry_terms(worlds, with_rewards,
                 xpos, xmat, xquat, sensor, qpos, qvel,
                 body, linvel, angvel, fall_contact, dof_qpos, dof_qvel, obj_body, obj_linvel, obj_angvel,
                 h_center, h_half, h_mat, o_center, o_half, grip, bbox_center, bbox_half, target_pos, target_quat,
                 mass, steps,
                 flags, params,
                 obs, amp, terms, reward, terminated, reason, truncated, success, distance, bottom, stand_distance,
                 root_speed, grip_distance):
    """``carry_terms``'s compiled body; its parameters are the bundles' fields in order (checked on import)."""
    ix = SimIndex(body, linvel, angvel, fall_contact, dof_qpos, dof_qvel, obj_body, obj_linvel, obj_angvel)
    ep = Episode(h_center, h_half, h_mat, o_center, o_half, grip, bbox_center, bbox_half, target_pos, target_quat,
                 mass, steps)
    out = Outputs(obs, amp, terms, reward, terminated, reason, truncated, success, distance, bottom, stand_distance,
                  root_speed, grip_distance)
    n, A = obs.shape[0], obs.shape[1]
    use_stand, whole, observe_mass = flags[F_USE_STAND], flags[F_WHOLE_OBJECT], flags[F_OBSERVE_MASS]
    offset = params[P_STAND_OFFSET]
    w_total = (params[P_W_WALK] + params[P_W_HELD] + params[P_W_LIFT] + params[P_W_CARRY] + params[P_W_FACE]
               + params[P_W_SPEED] + params[P_W_PUT] + params[P_W_STANCE])
    verts, held, frame, stand = np.empty((8, 3)), np.empty(3), np.empty((3, 3)), np.empty(3)
    t_verts, t_held, t_frame, t_stand, tm = np.empty((8, 3)), np.empty(3), np.empty((3, 3)), np.empty(3), np.empty(9)
    s_verts, s_held, s_frame, s_stand = np.empty((8, 3)), np.empty(3), np.empty((3, 3)), np.empty(3)
    rg, near_pt = np.empty(A), np.empty(3)
    for r in range(n):
        w = worlds[r]
        op = xpos[w, ix.obj_body]
        om = xmat[w, ix.obj_body]
        ov = sensor[w, ix.obj_linvel]
        oa = sensor[w, ix.obj_angvel]
        tp = ep.target_pos[w]
        bc, be = ep.bbox_center[w], ep.bbox_half[w]
        _quat_to_mat(ep.target_quat[w], tm)
        dx, dy, dz = op[0] - tp[0], op[1] - tp[1], op[2] - tp[2]
        dist_xy = math.sqrt(dx * dx + dy * dy)
        out.distance[r] = math.sqrt(dx * dx + dy * dy + dz * dz)
        out.success[r] = out.distance[r] < params[P_SUCCESS]
        out.truncated[r] = ep.steps[w] >= flags[F_MAX_STEPS]
        # b: the lowest bounding-box corner (terminations.bottom_height)
        b = op[2]
        for j in range(3):
            b += om[6 + j] * bc[j] - abs(om[6 + j]) * be[j]
        out.bottom[r] = b
        lifted = b >= params[P_LIFT]
        near = dist_xy <= params[P_NEAR]
        placed = dist_xy <= params[P_PLACE] and not lifted
        fallen = False
        for a in range(A):
            bodies = ix.body[a]
            rp = xpos[w, bodies[0]]
            rm = xmat[w, bodies[0]]
            hn = math.hypot(rm[0], rm[3])  # heading: the root x-axis's xy direction
            if not hn > 1e-9:
                hn = 1.0
            c, s = rm[0] / hn, rm[3] / hn
            o = obs[r, a]
            # humanoid state s: root height, local body positions, tan/norm axes, velocities
            o[0] = rp[2]
            j = 1
            for k in range(1, bodies.shape[0]):
                p = xpos[w, bodies[k]]
                _put_local(o, j, p[0] - rp[0], p[1] - rp[1], p[2], c, s)
                j += 3
            for k in range(bodies.shape[0]):
                m = xmat[w, bodies[k]]
                _put_local(o, j, m[0], m[3], m[6], c, s)
                _put_local(o, j + 3, m[2], m[5], m[8], c, s)
                j += 6
            for table in (ix.linvel, ix.angvel):
                for k in range(bodies.shape[0]):
                    si = table[a, k]
                    _put_local(o, j, sensor[w, si[0]], sensor[w, si[1]], sensor[w, si[2]], c, s)
                    j += 3
            # task features g: the handle box (or the whole object's box) now and at the target
            _handle_geometry(op, om, ep.h_center[w, a], ep.h_half[w, a], ep.h_mat[w, a], offset, verts, held, frame, stand)
            sv, sh, sf = verts, held, frame
            if whole:
                _handle_geometry(op, om, ep.o_center[w, a], ep.o_half[w, a], ep.h_mat[w, a], offset,
                                 s_verts, s_held, s_frame, s_stand)
                sv, sh, sf = s_verts, s_held, s_frame
            j = _put_box(o, j, sv, sh, sf, rp, c, s)
            _put_local(o, j, ov[0], ov[1], ov[2], c, s)
            _put_local(o, j + 3, oa[0], oa[1], oa[2], c, s)
            _handle_geometry(tp, tm, ep.o_center[w, a], ep.o_half[w, a], ep.h_mat[w, a], offset,
                             t_verts, t_held, t_frame, t_stand)
            j = _put_box(o, j + 6, t_verts, t_held, t_frame, rp, c, s)
            if use_stand:
                _put_local(o, j, stand[0] - rp[0], stand[1] - rp[1], 0.0, c, s)
            else:
                o[j] = o[j + 1] = o[j + 2] = 0.0
            if observe_mass:
                o[j + 3] = ep.mass[w]

            # AMP features: root height, heading-free root rotation, local velocities, joints,
            # joint velocities, local key-body positions
            f = amp[r, a]
            f[0] = rp[2]
            q = xquat[w, bodies[0]]
            qw, qx, qy, qz = q[0], q[1], q[2], q[3]
            _put_local(f, 1, 1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy + qw * qz), 2 * (qx * qz - qw * qy), c, s)
            _put_local(f, 4, 2 * (qx * qz + qw * qy), 2 * (qy * qz - qw * qx), 1 - 2 * (qx * qx + qy * qy), c, s)
            si = ix.linvel[a, 0]
            _put_local(f, 7, sensor[w, si[0]], sensor[w, si[1]], sensor[w, si[2]], c, s)
            si = ix.angvel[a, 0]
            _put_local(f, 10, sensor[w, si[0]], sensor[w, si[1]], sensor[w, si[2]], c, s)
            j = 13
            dq = ix.dof_qpos[a]
            for t in range(THREE.shape[0]):  # intrinsic XYZ Euler → tan/norm (euler_xyz_tan_norm)
                xa, xb, xc = qpos[w, dq[THREE[t, 0]]], qpos[w, dq[THREE[t, 1]]], qpos[w, dq[THREE[t, 2]]]
                ca, cb, cc = math.cos(xa), math.cos(xb), math.cos(xc)
                sa, sb, sc = math.sin(xa), math.sin(xb), math.sin(xc)
                f[j], f[j + 1], f[j + 2] = cb * cc, ca * sc + sa * sb * cc, sa * sc - ca * sb * cc
                f[j + 3], f[j + 4], f[j + 5] = sb, -sa * cb, ca * cb
                j += 6
            for t in range(ONE.shape[0]):
                f[j] = qpos[w, dq[ONE[t]]]
                j += 1
            for d in range(ix.dof_qvel.shape[1]):
                f[j] = qvel[w, ix.dof_qvel[a, d]]
                j += 1
            for kb in range(KEYS.shape[0]):
                p = xpos[w, bodies[KEYS[kb]]]
                _put_local(f, j, p[0] - rp[0], p[1] - rp[1], p[2] - rp[2], c, s)
                j += 3

            # walk target: the stand point, or the nearest point of the object's footprint
            # (reference_terms.nearest_face_point) in the no-stand-point ablation
            if use_stand:
                wx, wy = stand[0], stand[1]
            else:
                ddx, ddy, ddz = rp[0] - op[0], rp[1] - op[1], rp[2] - op[2]
                for i in range(3):
                    loc = om[i] * ddx + om[3 + i] * ddy + om[6 + i] * ddz - bc[i]
                    near_pt[i] = min(max(loc, -be[i]), be[i]) + bc[i]
                wx = op[0] + om[0] * near_pt[0] + om[1] * near_pt[1] + om[2] * near_pt[2]
                wy = op[1] + om[3] * near_pt[0] + om[4] * near_pt[1] + om[5] * near_pt[2]
            d = math.hypot(wx - rp[0], wy - rp[1])
            rv = sensor[w, ix.linvel[a, 0]]
            out.stand_distance[r, a] = d
            out.root_speed[r, a] = math.sqrt(rv[0] * rv[0] + rv[1] * rv[1] + rv[2] * rv[2])
            # each hand against its grip point (world: object pose applied to the object-frame point)
            e2_hands, far_hand = 0.0, 0.0
            for side in range(2):
                g = ep.grip[w, a, side]
                hand = xpos[w, bodies[LEFT_HAND if side == 0 else RIGHT_HAND]]
                e2 = 0.0
                for i in range(3):
                    gi = op[i] + om[3 * i] * g[0] + om[3 * i + 1] * g[1] + om[3 * i + 2] * g[2]
                    e2 += (hand[i] - gi) ** 2
                e2_hands += e2
                far_hand = max(far_hand, e2)
            out.grip_distance[r, a] = math.sqrt(far_hand)
            if not with_rewards:
                continue
            # reward terms (SPEC §5), per agent; the lift and carry terms are the team's
            if d <= WALK_DONE_RADIUS or lifted:
                r_walk = 1.0
            else:
                ux, uy, _ = _unit_xy(held[0] - rp[0], held[1] - rp[1], 1e-9)
                speed = ux * rv[0] + uy * rv[1]
                r_speed = _speed_score(speed, params[P_TARGET_SPEED])
                r_walk = (math.exp(-2.0 * d * d) + r_speed + max(0.0, ux * c + uy * s)) / 3.0
            r_held = 1.0 if placed else math.exp(-params[P_HELD_K] * 0.5 * e2_hands)
            gx, gy = tp[0] - rp[0], tp[1] - rp[1]
            sigma = 1.0
            if flags[F_BACKWARD] and c * gx + s * gy < 0.0:
                sigma = -1.0
            vx, vy, _ = _unit_xy(rv[0], rv[1], MIN_FACE_SPEED)
            r_face = 1.0 if near and flags[F_FACE_NEAR] else max(0.0, sigma * (c * vx + s * vy))
            # r_stance: the root against the pick-up clip's spot in the handle's face frame
            # (rewards.stance_reward)
            r_stance = 1.0
            if not lifted:
                fx, fy, _ = _unit_xy(frame[0, 0], frame[1, 0], 1e-9)
                qx, qy = rp[0] - held[0], rp[1] - held[1]
                behind = -(qx * fx + qy * fy) - ep.h_half[w, a, 0]
                e_a = max(0.0, params[P_STANCE_LO] - behind, behind - params[P_STANCE_HI])
                e_l = fx * qy - fy * qx
                e_h2 = STANCE_LEVER * STANCE_LEVER * ((c - fx) ** 2 + (s - fy) ** 2)
                share = (out.grip_distance[r, a] - params[P_STANCE_DLO]) / (params[P_STANCE_DHI] - params[P_STANCE_DLO])
                z_clip = params[P_STANCE_ZLO] + (params[P_STANCE_ZHI] - params[P_STANCE_ZLO]) * min(1.0, max(0.0, share))
                e_z = max(0.0, z_clip - rp[2])
                r_stance = math.exp(-params[P_STANCE_K] * (e_a * e_a + e_l * e_l + e_h2 + e_z * e_z))
            terms[0, r, a] = r_walk
            terms[1, r, a] = r_held
            terms[4, r, a] = r_face
            terms[7, r, a] = r_stance
            rg[a] = (params[P_W_WALK] * r_walk + params[P_W_HELD] * r_held + params[P_W_FACE] * r_face
                     + params[P_W_STANCE] * r_stance)
            hit = xpos[w, bodies[HEAD_INDEX], 2] < params[P_HEAD] or rp[2] < params[P_ROOT]
            for k in range(ix.fall_contact.shape[1]):
                hit = hit or sensor[w, ix.fall_contact[a, k]] > 0
            fallen = fallen or hit
        if not with_rewards:
            continue
        # the team's terms: lift (bottom height) and carry (gated on lifted / near)
        r_lift = 1.0 if near else min(1.0, max(0.0, b) / params[P_LIFT_HEIGHT])
        e2 = dx * dx + dy * dy + dz * dz
        c_far = 1.0 if near else (math.exp(-0.5 * dist_xy * dist_xy) if lifted else 0.0)
        c_near = math.exp(-10.0 * e2) if lifted or near else 0.0
        c_dir, c_put = 0.0, 0.0
        if near:
            ax, ay, _ = _unit_xy(om[0], om[3], 1e-9)
            bx, by, _ = _unit_xy(tm[0], tm[3], 1e-9)
            c_dir = max(0.0, ax * bx + ay * by)
            c_put = math.exp(-5.0 * dz * dz)
        r_carry = (0.1 * c_far + 0.2 * c_near + 0.1 * c_dir + 0.1 * c_put) / 0.5
        # r_carry_speed: the object's xy speed towards the target (rewards.carry_speed_reward)
        r_cspeed = 1.0 if near else 0.0
        if lifted and not near:
            ux, uy, _ = _unit_xy(-dx, -dy, 1e-9)
            r_cspeed = _speed_score(ux * ov[0] + uy * ov[1], params[P_TARGET_SPEED])
        # r_put: the object lowered onto its target while near it (rewards.put_reward)
        r_put = math.exp(-params[P_PUT_K] * dist_xy * dist_xy - 5.0 * b * b) if near else 0.0
        total = 0.0
        for a in range(A):
            terms[2, r, a] = r_lift
            terms[3, r, a] = r_carry
            terms[5, r, a] = r_cspeed
            terms[6, r, a] = r_put
            rg[a] = (rg[a] + params[P_W_LIFT] * r_lift + params[P_W_CARRY] * r_carry
                     + params[P_W_SPEED] * r_cspeed + params[P_W_PUT] * r_put) / w_total
            total += rg[a]
        for a in range(A):
            out.reward[r, a] = total / A if flags[F_SHARED] else rg[a]
        live = ep.steps[w] >= flags[F_GRACE]
        kick = op[2] < params[P_KICK_H] and math.sqrt(ov[0] * ov[0] + ov[1] * ov[1]) > params[P_KICK_V]
        if live and fallen:
            out.terminated[r], out.reason[r] = True, 1
        elif live and kick:
            out.terminated[r], out.reason[r] = True, 2


def _check_kernel_arguments() -> None:
    """The kernel's parameters must be the bundles' fields in order: a wrong order cannot pass."""
    check_kernel_parameters(_carry_terms, ("worlds", "with_rewards"), KERNEL_BUNDLES)


_check_kernel_arguments()

"""The core's hot path: SPEC §4–6 observation, AMP, reward and termination terms in one
compiled pass over the selected worlds × agents, read straight from MuJoCo's bound arrays.

The numpy functions of ``observations``, ``rewards`` and ``terminations`` define the terms (they
also serve motion clips and the tests); this module transcribes their composition in
``CarryCore.compute_reference`` for the simulator's state layout. At the sizes the env runs
(tens of worlds) the numpy composition is bound by per-call overhead: ≈ 1 ms a call against
≈ 0.05 ms here (docs/benchmarks.md). ``tests/test_fused_terms.py`` holds the two equal over
random states and every config branch.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .humanoid import HAND_INDEX, HEAD_INDEX, KEY_BODY_INDEX
from .observations import _ONE, _THREE, BOX_VERTEX_SIGNS
from .rewards import MIN_FACE_SPEED, TASK_WEIGHTS

# flag / parameter slots of the packed config (``pack_config``)
F_USE_STAND, F_WHOLE_OBJECT, F_OBSERVE_MASS, F_SHARED, F_BACKWARD, F_GRACE, F_MAX_STEPS = range(7)
(P_STAND_OFFSET, P_TARGET_SPEED, P_LIFT, P_PLACE, P_SUCCESS, P_HEAD, P_KICK_H, P_KICK_V) = range(8)
W_WALK, W_HELD, W_TARGET = TASK_WEIGHTS
HANDS = np.array(HAND_INDEX, dtype=np.int64)
KEYS = np.array(KEY_BODY_INDEX, dtype=np.int64)
SIGNS = np.ascontiguousarray(BOX_VERTEX_SIGNS)
THREE = np.ascontiguousarray(_THREE.reshape(-1, 3), dtype=np.int64)
ONE = np.ascontiguousarray(_ONE, dtype=np.int64)


def pack_config(cfg) -> tuple[np.ndarray, np.ndarray]:
    """The config values the kernel reads: (int64 flags, float64 parameters)."""
    flags = np.array([cfg.use_stand_point, cfg.whole_object_obs, cfg.observe_mass, cfg.shared_reward,
                      cfg.face_backward, cfg.termination_grace_steps, cfg.max_episode_steps], dtype=np.int64)
    params = np.array([cfg.stand_offset, cfg.target_speed, cfg.lift_threshold, cfg.place_radius,
                       cfg.success_radius, cfg.fall_head_height, cfg.kick_height, cfg.kick_speed])
    return flags, params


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


@njit(cache=True)
def carry_terms(worlds, xpos, xmat, xquat, sensor, qpos, qvel,
                body, linvel, angvel, fall_contact, dof_qpos, dof_qvel,
                obj_body, obj_linvel, obj_angvel,
                h_center, h_half, h_mat, o_center, o_half,
                target_pos, target_quat, rest_height, half_ext, bbox_center, variant, scale, mass, steps,
                flags, params, with_rewards,
                obs, amp, terms, reward, terminated, reason, truncated, success, distance):
    """Fill the outputs (rows = ``worlds``) from the state of those worlds and their episode
    draws (handle boxes in the object frame, target pose).

    obs (n, A, D) float32, amp (n, A, 105) float32, terms (5, n, A) float64 in
    ``core.TERM_NAMES`` order, reward (n, A) float32, and per world terminated / reason /
    truncated / success / distance. ``with_rewards`` false leaves rewards and terminations zero.
    """
    n, A = obs.shape[0], obs.shape[1]
    use_stand, whole, observe_mass = flags[F_USE_STAND], flags[F_WHOLE_OBJECT], flags[F_OBSERVE_MASS]
    offset = params[P_STAND_OFFSET]
    verts, held, frame, stand = np.empty((8, 3)), np.empty(3), np.empty((3, 3)), np.empty(3)
    t_verts, t_held, t_frame, t_stand, tm = np.empty((8, 3)), np.empty(3), np.empty((3, 3)), np.empty(3), np.empty(9)
    s_verts, s_held, s_frame, s_stand = np.empty((8, 3)), np.empty(3), np.empty((3, 3)), np.empty(3)
    face, rg, near = np.empty(A), np.empty(A), np.empty(3)
    for r in range(n):
        w = worlds[r]
        op = xpos[w, obj_body]
        om = xmat[w, obj_body]
        ov = sensor[w, obj_linvel]
        oa = sensor[w, obj_angvel]
        tp = target_pos[w]
        _quat_to_mat(target_quat[w], tm)
        dx, dy, dz = op[0] - tp[0], op[1] - tp[1], op[2] - tp[2]
        distance[r] = math.sqrt(dx * dx + dy * dy + dz * dz)
        success[r] = distance[r] < params[P_SUCCESS]
        truncated[r] = steps[w] >= flags[F_MAX_STEPS]
        fallen = False
        for a in range(A):
            bodies = body[a]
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
            for b in range(1, bodies.shape[0]):
                p = xpos[w, bodies[b]]
                _put_local(o, j, p[0] - rp[0], p[1] - rp[1], p[2], c, s)
                j += 3
            for b in range(bodies.shape[0]):
                m = xmat[w, bodies[b]]
                _put_local(o, j, m[0], m[3], m[6], c, s)
                _put_local(o, j + 3, m[2], m[5], m[8], c, s)
                j += 6
            for table in (linvel, angvel):
                for b in range(bodies.shape[0]):
                    ix = table[a, b]
                    _put_local(o, j, sensor[w, ix[0]], sensor[w, ix[1]], sensor[w, ix[2]], c, s)
                    j += 3
            # task features g: the handle box (or the whole object's box) now and at the target
            _handle_geometry(op, om, h_center[w, a], h_half[w, a], h_mat[w, a], offset, verts, held, frame, stand)
            sv, sh, sf = verts, held, frame
            if whole:
                _handle_geometry(op, om, o_center[w, a], o_half[w, a], h_mat[w, a], offset,
                                 s_verts, s_held, s_frame, s_stand)
                sv, sh, sf = s_verts, s_held, s_frame
            j = _put_box(o, j, sv, sh, sf, rp, c, s)
            _put_local(o, j, ov[0], ov[1], ov[2], c, s)
            _put_local(o, j + 3, oa[0], oa[1], oa[2], c, s)
            _handle_geometry(tp, tm, o_center[w, a], o_half[w, a], h_mat[w, a], offset, t_verts, t_held, t_frame, t_stand)
            j = _put_box(o, j + 6, t_verts, t_held, t_frame, rp, c, s)
            if use_stand:
                _put_local(o, j, stand[0] - rp[0], stand[1] - rp[1], 0.0, c, s)
            else:
                o[j] = o[j + 1] = o[j + 2] = 0.0
            if observe_mass:
                o[j + 3] = mass[w]

            # AMP features: root height, heading-free root rotation, local velocities, joints,
            # joint velocities, local key-body positions
            f = amp[r, a]
            f[0] = rp[2]
            q = xquat[w, bodies[0]]
            qw, qx, qy, qz = q[0], q[1], q[2], q[3]
            _put_local(f, 1, 1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy + qw * qz), 2 * (qx * qz - qw * qy), c, s)
            _put_local(f, 4, 2 * (qx * qz + qw * qy), 2 * (qy * qz - qw * qx), 1 - 2 * (qx * qx + qy * qy), c, s)
            ix = linvel[a, 0]
            _put_local(f, 7, sensor[w, ix[0]], sensor[w, ix[1]], sensor[w, ix[2]], c, s)
            ix = angvel[a, 0]
            _put_local(f, 10, sensor[w, ix[0]], sensor[w, ix[1]], sensor[w, ix[2]], c, s)
            j = 13
            dq = dof_qpos[a]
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
            for d in range(dof_qvel.shape[1]):
                f[j] = qvel[w, dof_qvel[a, d]]
                j += 1
            for kb in range(KEYS.shape[0]):
                p = xpos[w, bodies[KEYS[kb]]]
                _put_local(f, j, p[0] - rp[0], p[1] - rp[1], p[2] - rp[2], c, s)
                j += 3

            if not with_rewards:
                continue
            # reward terms (SPEC §5), per agent; the carry and target terms are the team's
            rv = sensor[w, linvel[a, 0]]
            if use_stand:
                wx, wy = stand[0], stand[1]
            else:  # the nearest point of the object's footprint (CarryCore._nearest_face_point)
                e = half_ext[variant[w]]
                bc = bbox_center[variant[w]]
                sc_ = scale[w]
                ddx, ddy, ddz = rp[0] - op[0], rp[1] - op[1], rp[2] - op[2]
                for i in range(3):
                    loc = om[i] * ddx + om[3 + i] * ddy + om[6 + i] * ddz - bc[i] * sc_
                    lim = e[i] * sc_
                    near[i] = min(max(loc, -lim), lim) + bc[i] * sc_
                wx = op[0] + om[0] * near[0] + om[1] * near[1] + om[2] * near[2]
                wy = op[1] + om[3] * near[0] + om[4] * near[1] + om[5] * near[2]
            rest = rest_height[variant[w]] * scale[w]
            lifted = op[2] >= rest + params[P_LIFT]
            ux, uy, d = _unit_xy(wx - rp[0], wy - rp[1], 1e-9)
            if d <= 0.2 or lifted:
                r_walk = 1.0
            else:
                speed = ux * rv[0] + uy * rv[1]
                r_walk = (0.4 * math.exp(-0.5 * d * d)
                          + 0.4 * math.exp(-2.0 * max(0.0, params[P_TARGET_SPEED] - speed) ** 2)
                          + 0.2 * max(0.0, ux * c + uy * s) ** 2)
            placed = math.sqrt(dx * dx + dy * dy) <= params[P_PLACE] and not lifted
            if placed:
                r_held = 1.0
            else:
                e2 = 0.0
                for i in range(3):
                    hand = 0.5 * (xpos[w, bodies[HANDS[0]], i] + xpos[w, bodies[HANDS[1]], i])
                    e2 += (hand - held[i]) ** 2
                r_held = math.exp(-5.0 * e2)
            gx, gy = tp[0] - rp[0], tp[1] - rp[1]
            sigma = 1.0
            if flags[F_BACKWARD] and c * gx + s * gy < 0.0:
                sigma = -1.0
            vx, vy, _ = _unit_xy(rv[0], rv[1], MIN_FACE_SPEED)
            face[a] = max(0.0, sigma * (c * vx + s * vy))
            terms[0, r, a] = r_walk
            terms[1, r, a] = r_held
            rg[a] = W_WALK * r_walk + W_HELD * r_held
            head = xpos[w, bodies[HEAD_INDEX], 2]
            hit = head < params[P_HEAD]
            for k in range(fall_contact.shape[1]):
                hit = hit or sensor[w, fall_contact[a, k]] > 0
            fallen = fallen or hit
        if not with_rewards:
            continue
        e2 = dx * dx + dy * dy + dz * dz
        tq, oq = target_quat[w], xquat[w, obj_body]
        r_dir = (tq[0] * oq[0] + tq[1] * oq[1] + tq[2] * oq[2] + tq[3] * oq[3]) ** 2
        if math.sqrt(e2) > 0.1:
            r_carry = 0.5 * math.exp(-10.0 * e2) + 0.25 * math.exp(-0.5 * (dx * dx + dy * dy)) + 0.25 * r_dir
        else:
            r_carry = 0.5 * math.exp(-10.0 * e2) + 0.25 * r_dir + 0.25
        mean_face = face.sum() / A
        r_target = 0.5 * r_carry + 0.5 * mean_face
        total = 0.0
        for a in range(A):
            terms[2, r, a] = r_carry
            terms[3, r, a] = face[a]
            terms[4, r, a] = r_target
            rg[a] += W_TARGET * r_target
            total += rg[a]
        for a in range(A):
            reward[r, a] = total / A if flags[F_SHARED] else rg[a]
        live = steps[w] >= flags[F_GRACE]
        kick = op[2] < params[P_KICK_H] and math.sqrt(ov[0] * ov[0] + ov[1] * ov[1]) > params[P_KICK_V]
        if live and fallen:
            terminated[r], reason[r] = True, 1
        elif live and kick:
            terminated[r], reason[r] = True, 2


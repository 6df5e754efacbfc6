"""Task reward terms (SPEC §5, revised): pure numpy, batched over leading dimensions, each in [0, 1].

Vectors are (..., 3), quaternions (..., 4) wxyz; every function returns an array of shape (...).
The object terms are gated on the object being lifted or near its target (the predicates of
``terminations``), the way the CooHOI authors' released code gates them: a box lying on the
floor earns no carry reward, and each stage of the task pays more than the one before it.
"""

from __future__ import annotations

from typing import Optional

import numpy as np

TASK_WEIGHTS = (0.3, 0.4, 0.2, 0.5)  # walk, held, lift, carry (r_face's and r_carry_speed's weights: own fields)
MIN_FACE_SPEED = 0.1  # m/s: below it the root is not "moving" for the face reward
WALK_DONE_RADIUS = 0.2  # m: r_walk is 1 within this distance of the stand point
# m: r_stance scores a heading error as the shift it gives a point this far ahead of the root,
# about where the hands meet the box's faces in the pick-up clip's reach-in
STANCE_LEVER = 0.4
PLACE_RADIUS = 0.2  # m: "placed" (xy) — SPEC §5 fixes it, config.place_radius may change it


def _unit_xy(v: np.ndarray, min_norm: float = 1e-9) -> tuple[np.ndarray, np.ndarray]:
    """Unit xy part of v and its norm; zero where the norm is below ``min_norm``."""
    xy = v[..., :2]
    n = np.linalg.norm(xy, axis=-1)
    safe = np.where(n > min_norm, n, 1.0)
    return np.where((n > min_norm)[..., None], xy / safe[..., None], 0.0), n


def speed_score(s: np.ndarray, target_speed: float = 1.0) -> np.ndarray:
    """A speed s along the wanted direction, scored exp(-2 max(0, v* - s)^2) if s > 0, else 0
    (r_walk's speed term, and r_carry_speed's)."""
    return np.where(s > 0.0, np.exp(-2.0 * np.maximum(0.0, target_speed - s) ** 2), 0.0)


def walk_reward(
    root_pos: np.ndarray,
    root_vel: np.ndarray,
    heading: np.ndarray,
    stand_point: np.ndarray,
    held_point: np.ndarray,
    lifted: np.ndarray,
    target_speed: float = 1.0,
) -> np.ndarray:
    """r_walk: mean of closeness to the stand point, speed towards the held point and facing it.

    All three are 1 within 0.2 m (xy) of the stand point or once the object is lifted.
    """
    f = heading[..., :2]
    d = np.linalg.norm((stand_point - root_pos)[..., :2], axis=-1)
    u, _ = _unit_xy(held_point - root_pos)
    s = np.sum(u * root_vel[..., :2], axis=-1)
    close = np.exp(-2.0 * d**2)
    speed = speed_score(s, target_speed)
    facing = np.maximum(0.0, np.sum(u * f, axis=-1))
    r = (close + speed + facing) / 3.0
    return np.where((d <= WALK_DONE_RADIUS) | np.asarray(lifted, dtype=bool), 1.0, r)


def held_reward(hand_pos: np.ndarray, grip_points: np.ndarray, placed: np.ndarray,
                sharpness: float = 5.0) -> np.ndarray:
    """r_held: each hand at its grip point (``hand_pos``, ``grip_points``: (..., 2, 3), left then
    right), exp(-sharpness · mean squared distance) (SPEC §5: sharpness 5); 1 once the object is
    placed."""
    e2 = np.sum((hand_pos - grip_points) ** 2, axis=-1)  # (..., 2)
    r = np.exp(-sharpness * 0.5 * (e2[..., 0] + e2[..., 1]))
    return np.where(np.asarray(placed, dtype=bool), 1.0, r)


def lift_reward(bottom_height: np.ndarray, near: np.ndarray, lift_height: float = 0.3) -> np.ndarray:
    """r_lift: the object's lowest corner's height over ``lift_height``, capped at 1; 1 when near
    the target (putting it down there loses nothing)."""
    r = np.minimum(1.0, np.maximum(0.0, bottom_height) / lift_height)
    return np.where(np.asarray(near, dtype=bool), 1.0, r)


def _xy_axis(quat: np.ndarray) -> np.ndarray:
    """The unit xy projection of a wxyz quaternion's x axis (zero if it points straight up)."""
    w, x, y, z = (quat[..., i] for i in range(4))
    ax = np.stack((1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y + w * z)), axis=-1)
    u, _ = _unit_xy(ax)
    return u


def carry_reward(
    object_pos: np.ndarray,
    target_pos: np.ndarray,
    object_quat: np.ndarray,
    target_quat: np.ndarray,
    lifted: np.ndarray,
    near_radius: float = 0.5,
) -> np.ndarray:
    """r_carry = (0.1 c_far + 0.2 c_near + 0.1 c_dir + 0.1 c_put) / 0.5, gated on lifted / near.

    ``target_pos[..., 2]`` is the object's resting centre height at the target (z*).
    """
    diff = target_pos - object_pos
    e2 = np.sum(diff**2, axis=-1)
    exy2 = np.sum(diff[..., :2] ** 2, axis=-1)
    is_lifted = np.asarray(lifted, dtype=bool)
    near = np.sqrt(exy2) <= near_radius
    c_far = np.where(near, 1.0, np.where(is_lifted, np.exp(-0.5 * exy2), 0.0))
    c_near = np.where(is_lifted | near, np.exp(-10.0 * e2), 0.0)
    c_dir = np.where(near, np.maximum(0.0, np.sum(_xy_axis(object_quat) * _xy_axis(target_quat), axis=-1)), 0.0)
    c_put = np.where(near, np.exp(-5.0 * diff[..., 2] ** 2), 0.0)
    return (0.1 * c_far + 0.2 * c_near + 0.1 * c_dir + 0.1 * c_put) / 0.5


def face_reward(
    root_pos: np.ndarray, root_vel: np.ndarray, heading: np.ndarray, target_pos: np.ndarray, backward: bool = True,
    near: Optional[np.ndarray] = None,
) -> np.ndarray:
    """r_face: move along the facing direction, forwards or (``backward``) backwards towards the target.

    Reported in ``info``; its weight in r_G is ``face_weight`` (0 by default). ``backward=False``
    is the paper's "no reverse walk" ablation: only forward walking counts. ``near`` (the object
    near its target; config ``face_done_near``) makes it 1 there, so that standing still to put
    the box down loses nothing against walking about with it (None: SPEC §5's r_face).
    """
    f = heading[..., :2]
    g = (target_pos - root_pos)[..., :2]
    sigma = np.where(np.sum(f * g, axis=-1) >= 0.0, 1.0, -1.0) if backward else 1.0
    v_hat, _ = _unit_xy(root_vel, MIN_FACE_SPEED)
    r = np.maximum(0.0, sigma * np.sum(f * v_hat, axis=-1))
    return r if near is None else np.where(np.asarray(near, dtype=bool), 1.0, r)


def carry_speed_reward(
    object_pos: np.ndarray,
    object_vel: np.ndarray,
    target_pos: np.ndarray,
    lifted: np.ndarray,
    near: np.ndarray,
    target_speed: float = 1.0,
) -> np.ndarray:
    """r_carry_speed: the object's xy speed towards its target, as r_walk scores the root's.

    exp(-2 max(0, v* - s)^2) if lifted and s > 0, s = (unit xy object -> target) · object
    velocity; 0 if not lifted; 1 when near (stopping at the target loses nothing). Not in SPEC §5,
    whose carry terms are all position terms: there, holding a lifted box in place 1-3 m from the
    target pays within 0.01-0.03 a step per metre of carrying it (benchmarks/carry_incentive.py).
    Reported in ``info``; its weight in r_G is ``carry_speed_weight`` (0 by default).
    """
    u, _ = _unit_xy(target_pos - object_pos)
    s = np.sum(u * object_vel[..., :2], axis=-1)
    r = np.where(np.asarray(lifted, dtype=bool), speed_score(s, target_speed), 0.0)
    return np.where(np.asarray(near, dtype=bool), 1.0, r)


def put_reward(object_pos: np.ndarray, target_pos: np.ndarray, bottom_height: np.ndarray, near: np.ndarray,
               sharpness: float = 10.0) -> np.ndarray:
    """r_put: exp(-k e_xy^2 - 5 b^2) (k = ``sharpness``, ``CarryConfig.put_sharpness``) while the object is near its target, else 0: the object's xy
    error to the target and its lowest corner's height b, so that lowering it there pays at every
    height (r_lift is 1 near the target at any height, and c_near / c_put pay the put-down only
    0.07 a step over holding the box up there: benchmarks/carry_incentive.py). Not in SPEC §5.
    Reported in ``info``; its weight in r_G is ``put_weight`` (0 by default).
    """
    exy2 = np.sum((target_pos - object_pos)[..., :2] ** 2, axis=-1)
    r = np.exp(-sharpness * exy2 - 5.0 * np.asarray(bottom_height) ** 2)
    return np.where(np.asarray(near, dtype=bool), r, 0.0)


def stance_reward(root_pos: np.ndarray, heading: np.ndarray, held_point: np.ndarray, handle_x: np.ndarray,
                  face_depth: np.ndarray, lifted: np.ndarray, spot: tuple[float, float] = (0.35, 0.5),
                  sharpness: float = 50.0, grip_distance: np.ndarray | float = 0.0,
                  height: tuple[float, float] = (0.0, 0.0), reach: tuple[float, float] = (0.13, 0.6)) -> np.ndarray:
    """r_stance: exp(-k (e_a^2 + e_l^2 + e_h^2 + e_z^2)) before the lift, 1 once lifted: the root's place
    in the handle's face frame against the pick-up clip's, whose reach-in begins 0.35 m behind the
    handle's outer face and grips at 0.5 m, on the line through the held point, facing it.

    e_a is the root's distance behind the face outside ``spot`` (lo, hi) m, e_l its distance beside
    the line through the held point, e_h = ``STANCE_LEVER`` |f - x_h| the shift a heading error
    gives a point 0.4 m ahead (f the root's unit xy heading, x_h the handle's unit xy x axis);
    k = ``sharpness``. ``handle_x`` (..., 3) is the handle frame's x axis (stand point towards the
    object), ``face_depth`` (...) the handle box's half-extent along it (held point to outer face).
    e_z is how far the root is below the clip's at the same hand distance: ``grip_distance`` (...) is
    the farther hand's distance d from its grip point, and the clip's root is at ``height`` lo (its
    crouch at the grip) for d <= ``reach`` lo, at hi (upright, the reach-in's start) for d >= ``reach``
    hi and linear between (the bundled pick-up clip replayed in the env by grip_phase starts: (0.45,
    0.84) m over (0.13, 0.6) m, at or below the clip's root all along), so the crouch is paid only
    as the hands come down to the faces; ``height`` (0, 0), the default, leaves it free. Why:
    session 34's walks end crouched (root 0.5 m) with the hands 0.25-0.3 m off, and stay there.
    Why: SPEC's r_walk is 1 anywhere within 0.2 m of the stand point, and session 33's policies,
    which grip from the clip's spot, end their walks 0.26 m behind the face, 5.6 cm aside and 15
    degrees off (benchmarks/walk_end_stance.py), where nothing pays the last centimetres. Not in
    SPEC §5; its weight in r_G is ``stance_weight`` (0 by default). Reported in ``info``.
    """
    fx, _ = _unit_xy(handle_x)
    rel = (np.asarray(root_pos) - np.asarray(held_point))[..., :2]
    behind = -np.sum(rel * fx, axis=-1) - np.asarray(face_depth)
    lo, hi = spot
    e_a = np.maximum(0.0, np.maximum(lo - behind, behind - hi))
    e_l = fx[..., 0] * rel[..., 1] - fx[..., 1] * rel[..., 0]
    e_h2 = STANCE_LEVER ** 2 * np.sum((np.asarray(heading)[..., :2] - fx) ** 2, axis=-1)
    (lo_z, hi_z), (lo_d, hi_d) = height, reach
    share = np.clip((np.asarray(grip_distance) - lo_d) / (hi_d - lo_d), 0.0, 1.0)
    e_z = np.maximum(0.0, lo_z + (hi_z - lo_z) * share - np.asarray(root_pos)[..., 2])
    r = np.exp(-sharpness * (e_a ** 2 + e_l ** 2 + e_h2 + e_z ** 2))
    return np.where(np.asarray(lifted, dtype=bool), 1.0, r)


def task_reward(
    r_walk: np.ndarray,
    r_held: np.ndarray,
    r_lift: np.ndarray,
    r_carry: np.ndarray,
    r_face: np.ndarray = 0.0,
    face_weight: float = 0.0,
    weights: tuple[float, float, float, float] = TASK_WEIGHTS,
    r_carry_speed: np.ndarray = 0.0,
    carry_speed_weight: float = 0.0,
    r_put: np.ndarray = 0.0,
    put_weight: float = 0.0,
    r_stance: np.ndarray = 0.0,
    stance_weight: float = 0.0,
) -> np.ndarray:
    """r_G = (0.3 r_walk + 0.4 r_held + 0.2 r_lift + 0.5 r_carry + w_face r_face + w_cs r_carry_speed
    + w_put r_put + w_st r_stance) / (1.4 + w_face + w_cs + w_put + w_st).

    ``weights`` are the walk, held, lift and carry weights (SPEC §5's by default); the sum of
    all weights normalises r_G into [0, 1]. With ``carry_speed_weight``, ``put_weight`` and
    ``stance_weight`` 0 (the defaults) this is SPEC §5's r_G.
    """
    w_walk, w_held, w_lift, w_carry = weights
    total = w_walk + w_held + w_lift + w_carry + face_weight + carry_speed_weight + put_weight + stance_weight
    return (w_walk * r_walk + w_held * r_held + w_lift * r_lift + w_carry * r_carry + face_weight * r_face
            + carry_speed_weight * r_carry_speed + put_weight * r_put + stance_weight * r_stance) / total

"""Canonical synthetic kinematic episodes scored with the env's own reward terms (SPEC §5).

Each episode type stops at one stage of the task and holds still there: stand still, walk to the
stand point, hands on the box (at the grip points), lift in place, carry to near the target,
placed. No physics: the humanoid root, its hands and the object are moved kinematically, and each
step is scored with ``rewards`` and the predicates of ``terminations``, composed as the env
composes them (``reference_terms.reward_terms``). The ranking these scores must hold is SPEC
§5's; ``tests/test_reward_ranking.py`` checks it and ``benchmarks/reward_ranking.py`` prints it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..terms import rewards
from ..terms import terminations
from ..config import CarryConfig
from ..objects import make_object
from ..terms.observations import handle_world_geometry
from ..rotations import quat_from_yaw, quat_to_mat

EPISODE_TYPES = ("stand still", "walk to the stand point", "hands on the box", "lift in place",
                 "carry to near the target", "placed")
ROOT_HEIGHT = 0.89  # m, the standing pelvis height
REST_HANDS = np.array([[0.0, 0.2, 0.85], [0.0, -0.2, 0.85]])  # left, right, heading frame (z: world height)
SPEED = 1.0  # m/s, walking and carrying
REACH_TIME, LIFT_TIME, PLACE_TIME = 0.5, 1.0, 1.0  # s
LIFT_BOTTOM = 0.3  # m, the box's lowest corner when lifted
NEAR_STOP = 0.4  # m (xy) from the target where "carry to near the target" stops


@dataclass(frozen=True)
class EasyDraws:
    """The easy config's episode draws: box scale, object and target poses, agent start."""

    scale: np.ndarray  # (N,)
    object_xy: np.ndarray  # (N, 2)
    object_yaw: np.ndarray  # (N,)
    agent_xy: np.ndarray  # (N, 2), facing the object
    target_xy: np.ndarray  # (N, 2)
    target_yaw: np.ndarray  # (N,)


def easy_draws(n: int, seed: int = 0, scale=(0.9, 1.1), distance=(1.0, 3.0)) -> EasyDraws:
    """``n`` draws of the easy config: 0.5 m box × scale, agent and target 1–3 m away, yaws uniform
    (the agent faces the box; its handle is the one whose face looks at the agent)."""
    rng = np.random.default_rng(seed)
    a_dir, t_dir = rng.uniform(-np.pi, np.pi, (2, n))
    a_d, t_d = rng.uniform(*distance, (2, n))
    unit = lambda ang: np.stack((np.cos(ang), np.sin(ang)), axis=-1)  # noqa: E731
    return EasyDraws(scale=rng.uniform(*scale, n), object_xy=np.zeros((n, 2)), object_yaw=rng.uniform(-np.pi, np.pi, n),
                     agent_xy=a_d[:, None] * unit(a_dir), target_xy=t_d[:, None] * unit(t_dir),
                     target_yaw=rng.uniform(-np.pi, np.pi, n))


def _ramp(t: np.ndarray, start: np.ndarray, duration: np.ndarray, on: bool) -> np.ndarray:
    """(N, T) progress 0 → 1 of a phase from ``start`` (N,) over ``duration`` (N,); 0 if not ``on``."""
    if not on:
        return np.zeros((start.shape[0], t.shape[0]))
    return np.clip((t[None] - start[:, None]) / np.maximum(duration[:, None], 1e-9), 0.0, 1.0)


def episode_terms(kind: str, draws: EasyDraws, cfg: CarryConfig = CarryConfig(), steps: int = 300) -> dict:
    """Every reward term, (N, steps), of the episode type ``kind`` over ``draws``, and ``reward`` r_G."""
    stage = EPISODE_TYPES.index(kind)
    asset = make_object("box")
    dt = cfg.physics.timestep * cfg.physics.frame_skip
    t = np.arange(steps) * dt
    sc = draws.scale
    rest = asset.rest_height * sc
    R0 = quat_to_mat(quat_from_yaw(draws.object_yaw))
    obj0 = np.concatenate((draws.object_xy, rest[:, None]), axis=-1)
    # the facing handle: the one whose stand point is nearest the agent's start
    centers, halves = np.stack([h.center for h in asset.handles]), np.stack([h.half_extents for h in asset.handles])
    hmats = quat_to_mat(np.stack([h.quat for h in asset.handles]))
    grips = np.stack([h.grip_points for h in asset.handles])
    stands = handle_world_geometry(obj0[:, None], R0[:, None], centers * sc[:, None, None], halves * sc[:, None, None],
                                   hmats[None], cfg.stand_offset)[3]
    k = np.argmin(np.linalg.norm(stands[..., :2] - draws.agent_xy[:, None], axis=-1), axis=1)
    rows = np.arange(sc.shape[0])
    h_c, h_e, h_m, grip = centers[k] * sc[:, None], halves[k] * sc[:, None], hmats[k], grips[k] * sc[:, None, None]
    stand0 = stands[rows, k, :2]

    # phase schedule, each phase from the end of the one before
    walk_len = np.linalg.norm(stand0 - draws.agent_xy, axis=-1)
    to_target = draws.target_xy - draws.object_xy
    carry_len = np.maximum(np.linalg.norm(to_target, axis=-1) - NEAR_STOP, 0.0)
    n = sc.shape[0]
    t_walk = np.zeros(n)
    t_reach = t_walk + walk_len / SPEED
    t_lift = t_reach + REACH_TIME
    t_carry = t_lift + LIFT_TIME
    t_place = t_carry + carry_len / SPEED
    p_walk = _ramp(t, t_walk, walk_len / SPEED, stage >= 1)
    p_reach = _ramp(t, t_reach, np.full(n, REACH_TIME), stage >= 2)
    p_lift = _ramp(t, t_lift, np.full(n, LIFT_TIME), stage >= 3)
    p_carry = _ramp(t, t_carry, carry_len / SPEED, stage >= 4)
    p_place = _ramp(t, t_place, np.full(n, PLACE_TIME), stage >= 5)
    assert steps * dt > (t_place + PLACE_TIME).max(), "episodes too short for the slowest draw"

    # the object: carried to NEAR_STOP short of the target, then set down at the target pose
    unit_to = to_target / np.maximum(np.linalg.norm(to_target, axis=-1, keepdims=True), 1e-9)
    near_xy = draws.object_xy + carry_len[:, None] * unit_to
    obj_xy = (draws.object_xy[:, None] + p_carry[..., None] * (near_xy - draws.object_xy)[:, None]
              + p_place[..., None] * (draws.target_xy - near_xy)[:, None])
    obj_z = rest[:, None] + LIFT_BOTTOM * (p_lift - p_place)
    obj_pos = np.concatenate((obj_xy, obj_z[..., None]), axis=-1)
    dyaw = np.angle(np.exp(1j * (draws.target_yaw - draws.object_yaw)))
    obj_quat = quat_from_yaw(draws.object_yaw[:, None] + p_place * dyaw[:, None])
    R = quat_to_mat(obj_quat)
    _, held, frame, stand = handle_world_geometry(obj_pos, R, h_c[:, None], h_e[:, None], h_m[:, None], cfg.stand_offset)

    # the humanoid: walks to the stand point, then stays at it as the object moves
    walk_dir = (stand0 - draws.agent_xy) / np.maximum(walk_len[:, None], 1e-9)
    root_xy = draws.agent_xy[:, None] + p_walk[..., None] * (stand0 - draws.agent_xy)[:, None] + (stand[..., :2] - stand0[:, None])
    root = np.concatenate((root_xy, np.full(root_xy.shape[:-1] + (1,), ROOT_HEIGHT)), axis=-1)
    root_vel = np.gradient(root, dt, axis=1)
    arrived = (p_walk >= 1.0)[..., None]
    face_xy = frame[..., :2, 0] / np.linalg.norm(frame[..., :2, 0], axis=-1, keepdims=True)
    heading = np.where(arrived, face_xy, walk_dir[:, None])
    c, s = heading[..., 0], heading[..., 1]
    rest_hands = np.stack((c[..., None] * REST_HANDS[:, 0] - s[..., None] * REST_HANDS[:, 1],
                           s[..., None] * REST_HANDS[:, 0] + c[..., None] * REST_HANDS[:, 1]), axis=-1)
    rest_hands = np.concatenate((root_xy[..., None, :] + rest_hands,
                                 np.broadcast_to(REST_HANDS[:, 2], rest_hands.shape[:-1])[..., None]), axis=-1)
    grip_world = obj_pos[..., None, :] + np.einsum("ntij,nkj->ntki", R, grip)
    hands = rest_hands + p_reach[..., None, None] * (grip_world - rest_hands)

    # score with the env's terms (the composition of reference_terms.reward_terms)
    target = np.concatenate((draws.target_xy, rest[:, None]), axis=-1)[:, None].repeat(steps, axis=1)
    target_quat = quat_from_yaw(draws.target_yaw)[:, None].repeat(steps, axis=1)
    bbox_c = np.broadcast_to(asset.bbox_center * sc[:, None], (steps, n, 3)).swapaxes(0, 1)
    bbox_e = np.broadcast_to(asset.half_extents * sc[:, None], (steps, n, 3)).swapaxes(0, 1)
    bottom = terminations.bottom_height(obj_pos, R, bbox_c, bbox_e)
    lifted = terminations.lifted(bottom, cfg.lift_threshold)
    near = terminations.near(obj_pos, target, cfg.near_radius)
    placed = terminations.placed(obj_pos, target, lifted, cfg.place_radius)
    terms = {
        "reward_walk": rewards.walk_reward(root, root_vel, heading, stand, held, lifted, cfg.target_speed),
        "reward_held": rewards.held_reward(hands, grip_world, placed, cfg.held_sharpness),
        "reward_lift": rewards.lift_reward(bottom, near, cfg.lift_height),
        "reward_carry": rewards.carry_reward(obj_pos, target, obj_quat, target_quat, lifted, cfg.near_radius),
        "reward_face": rewards.face_reward(root, root_vel, heading, target, cfg.face_backward,
                                           near if cfg.face_done_near else None),
        "reward_carry_speed": rewards.carry_speed_reward(obj_pos, np.gradient(obj_pos, dt, axis=1), target, lifted,
                                                         near, cfg.target_speed),
        "reward_put": rewards.put_reward(obj_pos, target, bottom, near),
        "reward_stance": rewards.stance_reward(root, heading, held, frame[..., :, 0], h_e[:, None, 0], lifted,
                                               cfg.stance_range, cfg.stance_sharpness,
                                               np.linalg.norm(hands - grip_world, axis=-1).max(axis=-1),
                                               cfg.stance_height, cfg.stance_reach),
    }
    terms["reward"] = rewards.task_reward(terms["reward_walk"], terms["reward_held"], terms["reward_lift"],
                                          terms["reward_carry"], terms["reward_face"], cfg.face_weight, cfg.task_weights,
                                          terms["reward_carry_speed"], cfg.carry_speed_weight,
                                          terms["reward_put"], cfg.put_weight, terms["reward_stance"], cfg.stance_weight)
    return terms


def ranking_table(num_draws: int = 500, seed: int = 0, gamma: float = 0.99, cfg: CarryConfig = CarryConfig(),
                  steps: int = 300) -> list[dict]:
    """Per episode type: mean per-step r_G, mean discounted return, and each term's per-step mean."""
    draws = easy_draws(num_draws, seed)
    disc = gamma ** np.arange(steps)
    table = []
    for kind in EPISODE_TYPES:
        terms = episode_terms(kind, draws, cfg, steps)
        row = {"episode": kind, "mean_r_G": float(terms["reward"].mean()),
               "return": float((terms["reward"] * disc).sum(axis=1).mean())}
        row.update({name: float(v.mean()) for name, v in terms.items() if name != "reward"})
        table.append(row)
    return table

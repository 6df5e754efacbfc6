"""Reward terms against hand-computed values of SPEC §5, every branch."""

import math

import numpy as np
import pytest

from coohoi_envs.terms import rewards

Z = np.zeros(3)


def test_walk_reward_far_branch_hand_computed():
    root = np.array([0.0, 0.0, 0.9])
    stand = np.array([3.0, 4.0, 0.0])  # d = 5
    held = np.array([6.0, 8.0, 0.5])  # u = (0.6, 0.8)
    vel = np.array([0.6, 0.8, 0.0]) * 0.5  # s = u·v = 0.5
    heading = np.array([1.0, 0.0])  # u·f = 0.6
    expected = (math.exp(-2 * 25) + math.exp(-2 * 0.5**2) + 0.6) / 3
    got = rewards.walk_reward(root, vel, heading, stand, held, lifted=False, target_speed=1.0)
    assert got == pytest.approx(expected, rel=1e-12)


def test_walk_reward_speed_above_target_away_and_facing_away():
    root = np.array([0.0, 0.0, 0.9])
    stand, held = np.array([2.0, 0.0, 0.0]), np.array([2.5, 0.0, 0.25])
    heading = np.array([-1.0, 0.0, 0.0])  # facing away (3-D heading, z ignored): clipped at 0
    fast = rewards.walk_reward(root, np.array([1.5, 0.0, 0.0]), heading, stand, held, False)
    assert fast == pytest.approx((math.exp(-2 * 4) + 1.0) / 3)  # faster than v*: the speed term is 1
    # moving away from the held point (s < 0) pays no speed term, not exp(-2 (v* - s)^2)
    away = rewards.walk_reward(root, np.array([-0.5, 0.0, 0.0]), heading, stand, held, False)
    assert away == pytest.approx(math.exp(-2 * 4) / 3)


def test_walk_reward_is_one_near_stand_point_or_when_lifted():
    root = np.array([[0.0, 0.0, 0.9], [0.0, 0.0, 0.9]])
    stand = np.array([[0.15, 0.1, 0.0], [9.0, 0.0, 0.0]])  # d = 0.18; d = 9
    held = stand + [0.5, 0.0, 0.25]
    heading = np.array([[0.0, 1.0], [0.0, 1.0]])
    r = rewards.walk_reward(root, np.zeros((2, 3)), heading, stand, held, lifted=np.array([False, True]))
    np.testing.assert_allclose(r, [1.0, 1.0])
    far = rewards.walk_reward(root[1], Z, heading[1], stand[1], held[1], lifted=False)
    assert far < 0.1


def test_held_reward_per_hand_grip_points_and_placed_branch():
    grips = np.array([[[0.0, 0.25, 0.5], [0.0, -0.25, 0.5]]] * 3)  # left, right
    hands = grips.copy()
    hands[0, 0] += [0.1, 0.0, 0.0]  # left hand 0.1 m off, right hand on its point
    hands[1] = grips[1, ::-1]  # hands swapped: each 0.5 m off its own point
    r = rewards.held_reward(hands, grips, placed=np.array([False, False, True]))
    assert r[0] == pytest.approx(math.exp(-5 * 0.5 * 0.01))
    assert r[1] == pytest.approx(math.exp(-5 * 0.5 * (0.25 + 0.25)))
    assert r[2] == 1.0
    # both hands at the mid point h (the released code's mean-hand optimum) is not a grip
    mid = np.broadcast_to(grips[0].mean(axis=0), (2, 3))
    assert rewards.held_reward(mid, grips[0], False) == pytest.approx(math.exp(-5 * 0.5 * 2 * 0.0625))
    # a sharper r_held: both hands 0.1 m off pay 0.95 at SPEC's 5 and 0.82 at 20; placed stays 1
    off = grips[:2] + [0.1, 0.0, 0.0]
    assert rewards.held_reward(off, grips[:2], False)[0] == pytest.approx(math.exp(-0.05))
    sharp = rewards.held_reward(off, grips[:2], np.array([False, True]), sharpness=20.0)
    assert sharp[0] == pytest.approx(math.exp(-0.2)) and sharp[1] == 1.0


def test_lift_reward_bottom_height_and_near():
    b = np.array([-0.01, 0.0, 0.15, 0.3, 0.6, 0.0])
    near = np.array([False, False, False, False, False, True])
    np.testing.assert_allclose(rewards.lift_reward(b, near), [0.0, 0.0, 0.5, 1.0, 1.0, 1.0])
    assert rewards.lift_reward(np.array(0.1), False, lift_height=0.2) == pytest.approx(0.5)


def test_carry_reward_gates_far_lifted_and_near():
    q = np.array([1.0, 0.0, 0.0, 0.0])
    yaw60 = np.array([math.cos(math.pi / 6), 0.0, 0.0, math.sin(math.pi / 6)])
    obj, tgt = np.array([0.0, 0.0, 0.25]), np.array([3.0, 4.0, 0.25])  # e_xy = 5
    # on the floor, far: nothing (the released code's gate)
    assert rewards.carry_reward(obj, tgt, q, q, lifted=False) == 0.0
    # lifted, far: c_far and c_near only
    up = np.array([0.0, 0.0, 0.55])
    e2 = 25 + 0.09
    lifted = (0.1 * math.exp(-0.5 * 25) + 0.2 * math.exp(-10 * e2)) / 0.5
    assert rewards.carry_reward(up, tgt, q, q, lifted=True) == pytest.approx(lifted)
    # near (xy 0.3 <= 0.5), resting: c_far 1, c_near, c_dir = cos 60°, c_put
    near_obj = np.array([3.0, 4.3, 0.35])
    e2 = 0.09 + 0.01
    near = (0.1 + 0.2 * math.exp(-10 * e2) + 0.1 * 0.5 + 0.1 * math.exp(-5 * 0.01)) / 0.5
    assert rewards.carry_reward(near_obj, tgt, yaw60, q, lifted=False) == pytest.approx(near)
    # quaternion sign does not matter; at the target it is 1; a narrower near radius turns it off
    assert rewards.carry_reward(tgt, tgt, -q, q, lifted=False) == pytest.approx(1.0)
    assert rewards.carry_reward(near_obj, tgt, q, q, lifted=False, near_radius=0.2) == 0.0


def test_face_reward_forward_backward_and_slow():
    root = np.zeros((4, 3))
    target = np.tile([5.0, 0.0, 0.0], (4, 1))
    heading = np.array([[1.0, 0.0], [-1.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    vel = np.array([[0.5, 0.0, 0.0],  # facing and walking to the target: 1
                    [0.5, 0.0, 0.0],  # facing away, walking backwards to it: σ=-1, f·v̂=-1 → 1
                    [0.05, 0.0, 0.0],  # below 0.1 m/s: no velocity, 0
                    [0.3, 0.4, 0.0]])  # facing sideways (f·g = 0 → σ = +1), f·v̂ = 0.8
    np.testing.assert_allclose(rewards.face_reward(root, vel, heading, target), [1.0, 1.0, 0.0, 0.8])
    # walking away from the target while facing it is clipped at 0, not negative
    assert rewards.face_reward(root[0], -vel[0], heading[0], target[0]) == 0.0
    # face_done_near: 1 where the object is near its target (standing still there: 0 → 1), else as above
    near = np.array([False, False, True, True])
    np.testing.assert_allclose(rewards.face_reward(root, vel, heading, target, near=near), [1.0, 1.0, 1.0, 1.0])
    np.testing.assert_allclose(rewards.face_reward(root, vel, heading, target, near=np.zeros(4, bool)),
                               [1.0, 1.0, 0.0, 0.8])


def test_carry_speed_reward_pays_the_lifted_objects_speed_towards_the_target():
    obj = np.zeros((5, 3))
    target = np.tile([3.0, 0.0, 0.2], (5, 1))
    vel = np.array([[0.6, 0.0, 0.0],  # straight at the target: exp(-2 (1 - 0.6)^2)
                    [1.5, 0.0, 0.0],  # faster than v*: 1
                    [0.0, 0.8, 0.0],  # across: s = 0 → 0
                    [-0.6, 0.0, 0.0],  # away: 0, never negative
                    [0.6, 0.0, 0.0]])
    lifted = np.array([True, True, True, True, False])  # resting on the floor: 0 however it slides
    r = rewards.carry_speed_reward(obj, vel, target, lifted, np.zeros(5, bool))
    np.testing.assert_allclose(r, [math.exp(-2 * 0.4**2), 1.0, 0.0, 0.0, 0.0])
    # near the target it is 1 whatever the object does (stopping there loses nothing)
    assert (rewards.carry_speed_reward(obj, -vel, target, lifted, np.ones(5, bool)) == 1.0).all()
    # a slower v*: 0.6 m/s is already its full pay
    assert rewards.carry_speed_reward(obj[0], vel[0], target[0], True, False, target_speed=0.6) == 1.0


def test_put_reward_pays_lowering_the_object_onto_its_target_while_near():
    obj = np.array([[0.0, 0.0, 0.7], [0.0, 0.0, 0.5], [0.0, 0.0, 0.25], [0.3, 0.0, 0.25], [0.0, 0.0, 0.7]])
    target = np.tile([0.0, 0.0, 0.25], (5, 1))
    bottom = np.array([0.45, 0.25, 0.0, 0.0, 0.45])
    near = np.array([True, True, True, True, False])
    r = rewards.put_reward(obj, target, bottom, near)
    np.testing.assert_allclose(r, [math.exp(-5 * 0.45**2), math.exp(-5 * 0.25**2), 1.0, math.exp(-10 * 0.09), 0.0])
    assert r[0] < r[1] < r[2]  # every centimetre lower pays, from carry height down
    assert r[3] < r[2]  # set down off the target's centre: less
    sharp = rewards.put_reward(obj, target, bottom, near, sharpness=50.0)
    np.testing.assert_allclose(sharp[[0, 1, 2, 4]], r[[0, 1, 2, 4]])  # the height term is unchanged
    assert sharp[3] == pytest.approx(math.exp(-50 * 0.09))  # 0.3 m off the centre now pays 1 %


def test_task_reward_weights_and_range():
    r = rewards.task_reward(np.array(1.0), np.array(0.5), np.array(0.2), np.array(0.6))
    assert r == pytest.approx((0.3 * 1 + 0.4 * 0.5 + 0.2 * 0.2 + 0.5 * 0.6) / 1.4)
    face = rewards.task_reward(1.0, 0.5, 0.2, 0.6, r_face=1.0, face_weight=0.6)
    assert face == pytest.approx((0.3 + 0.2 + 0.04 + 0.3 + 0.6) / 2.0)
    rng = np.random.default_rng(0)
    terms = rng.uniform(0, 1, (5, 1000))
    out = rewards.task_reward(*terms, face_weight=0.3)
    assert out.shape == (1000,) and out.min() >= 0 and out.max() <= 1
    assert rewards.task_reward(*np.ones(5), face_weight=0.3) == pytest.approx(1.0)
    assert rewards.task_reward(1.0, 0.0, 0.0, 0.0, weights=(1.0, 1.0, 0.0, 0.0)) == pytest.approx(0.5)
    speed = rewards.task_reward(1.0, 0.5, 0.2, 0.6, 1.0, 0.6, r_carry_speed=0.5, carry_speed_weight=0.4)
    assert speed == pytest.approx((0.3 + 0.2 + 0.04 + 0.3 + 0.6 + 0.2) / 2.4)
    assert rewards.task_reward(*np.ones(4), 1.0, 0.3, r_carry_speed=1.0, carry_speed_weight=0.4) == pytest.approx(1.0)
    put = rewards.task_reward(1.0, 0.5, 0.2, 0.6, 1.0, 0.6, r_carry_speed=0.5, carry_speed_weight=0.4, r_put=0.25,
                              put_weight=1.0)
    assert put == pytest.approx((0.3 + 0.2 + 0.04 + 0.3 + 0.6 + 0.2 + 0.25) / 3.4)


def test_rewards_batch_over_leading_dims():
    rng = np.random.default_rng(1)
    shape = (3, 2)
    args = ([rng.normal(size=shape + (3,)) for _ in range(2)] + [rng.normal(size=shape + (2,))]
            + [rng.normal(size=shape + (3,)) for _ in range(2)])
    out = rewards.walk_reward(*args, lifted=np.zeros(shape, bool))
    assert out.shape == shape
    single = rewards.walk_reward(*(a[1, 0] for a in args), lifted=False)
    assert out[1, 0] == pytest.approx(single)
    hands, grips = rng.normal(size=shape + (2, 3)), rng.normal(size=shape + (2, 3))
    held = rewards.held_reward(hands, grips, np.zeros(shape, bool))
    assert held.shape == shape and held[2, 1] == pytest.approx(rewards.held_reward(hands[2, 1], grips[2, 1], False))


def test_face_reward_forward_only_ablation():
    root, target = np.zeros(3), np.array([5.0, 0.0, 0.0])
    away, back = np.array([-1.0, 0.0]), np.array([0.5, 0.0, 0.0])  # facing away, walking backwards to it
    assert rewards.face_reward(root, back, away, target) == 1.0
    assert rewards.face_reward(root, back, away, target, backward=False) == 0.0
    assert rewards.face_reward(root, back, np.array([1.0, 0.0]), target, backward=False) == 1.0


def test_stance_reward_pays_the_clip_spot_on_the_line_facing_the_handle():
    # handle frame x along world +x, held point at the origin, outer face 0.25 m before it (x = -0.25)
    held, fx, depth = np.zeros(3), np.array([1.0, 0.0, 0.0]), 0.25
    root = np.array([[-0.65, 0.0, 0.9],    # 0.40 m behind the face: inside (0.35, 0.5)
                     [-0.60, 0.0, 0.9],    # 0.35: the spot's near edge
                     [-0.55, 0.0, 0.9],    # 0.30: 5 cm too close
                     [-0.65, 0.1, 0.9],    # 10 cm beside the line
                     [-0.65, 0.0, 0.9],    # facing 15 degrees off
                     [-0.85, 0.0, 0.9],    # 0.60: 10 cm too far
                     [-0.25, 0.3, 0.9]])   # against the face, aside and facing off, but lifted
    yaw = np.radians([0, 0, 0, 0, 15, 0, 60])
    heading = np.stack((np.cos(yaw), np.sin(yaw)), axis=-1)
    lifted = np.array([False] * 6 + [True])
    r = rewards.stance_reward(root, heading, held, fx, depth, lifted)
    off15 = rewards.STANCE_LEVER ** 2 * 4 * math.sin(math.radians(7.5)) ** 2
    np.testing.assert_allclose(r, [1.0, 1.0, math.exp(-50 * 0.05**2), math.exp(-50 * 0.01), math.exp(-50 * off15),
                                   math.exp(-50 * 0.01), 1.0])
    # the handle frame's orientation is the reference, not the world's: rotate everything by 90 degrees
    rot = lambda v: np.stack((-v[..., 1], v[..., 0]) + ((v[..., 2],) if v.shape[-1] == 3 else ()), axis=-1)  # noqa: E731
    np.testing.assert_allclose(rewards.stance_reward(rot(root), rot(heading), held, rot(fx), depth, lifted), r)
    wide = rewards.stance_reward(root, heading, held, fx, depth, lifted, spot=(0.2, 0.7), sharpness=10.0)
    assert wide[2] == 1.0 and wide[5] == 1.0 and wide[3] == pytest.approx(math.exp(-10 * 0.01))
    assert rewards.task_reward(1.0, 0.5, 0.2, 0.6, r_stance=0.5, stance_weight=0.6) == pytest.approx(
        (0.3 + 0.2 + 0.04 + 0.3 + 0.3) / 2.0)


def test_stance_reward_height_pays_the_clips_crouch_only_as_the_hands_come_down():
    # at the clip's spot, on its line, facing the handle: only the height term is left
    held, fx, depth, heading = np.zeros(3), np.array([1.0, 0.0, 0.0]), 0.25, np.array([1.0, 0.0])
    z = np.array([0.84, 0.50, 0.50, 0.45, 0.40, 0.50])
    d = np.array([0.6, 0.6, 0.30, 0.1, 0.0, 1.2])  # the farther hand's distance from its grip point
    root = np.stack((np.full(6, -0.65), np.zeros(6), z), axis=-1)
    r = rewards.stance_reward(root, heading, held, fx, depth, np.zeros(6, bool), grip_distance=d,
                              height=(0.45, 0.84), reach=(0.13, 0.6))
    z_clip = 0.45 + 0.39 * np.clip((d - 0.13) / 0.47, 0.0, 1.0)
    np.testing.assert_allclose(r, np.exp(-50 * np.maximum(0.0, z_clip - z) ** 2))
    assert r[0] == 1.0 and r[3] == 1.0 and r[5] == r[1] < r[2] < 1.0 and r[4] < 1.0
    # (0, 0), the default, leaves the height free: the same roots all pay 1
    np.testing.assert_allclose(rewards.stance_reward(root, heading, held, fx, depth, np.zeros(6, bool),
                                                     grip_distance=d), 1.0)


def test_stance_reward_in_the_env_is_one_at_the_clips_grip_and_below_one_moved_off_it():
    """Grip starts stand where the pick-up clip grips (0.5 m behind the face, on the line, facing):
    r_stance there is the clip's own ~1; the same starts with grip_jitter's offsets score less."""
    from coohoi_envs.config import PRESETS, CarryConfig
    from coohoi_envs.core import CarryCore

    kw = dict(start_mix={"grip": 1.0}, grip_phase=(0.0, 0.0), stance_weight=0.3, **PRESETS["easy_aligned"])
    at = CarryCore(CarryConfig(**kw), num_worlds=16, seed=3)
    at.reset()
    r_at = at.compute().terms["reward_stance"]
    moved = CarryCore(CarryConfig(grip_jitter=(0.1, 20.0), **kw), num_worlds=16, seed=3)
    moved.reset()
    r_moved = moved.compute().terms["reward_stance"]
    assert r_at.min() > 0.97  # the reach-in's first frame: 0.35 m behind the face
    # the height term: the clip's own reach-in, replayed from its first frame to the grip, is never
    # below the clip's root at its own hand distances (stance_reach's defaults were read off it)
    for phase in np.linspace(0.0, 1.0, 11):
        clip = CarryCore(CarryConfig(**{**kw, "grip_phase": (phase, phase)}, stance_height=(0.45, 0.84)),
                         num_worlds=4, seed=3)
        clip.reset()
        assert clip.compute().terms["reward_stance"].min() > 0.97, phase
    assert r_moved.mean() < r_at.mean() - 0.1 and r_moved.min() < 0.8

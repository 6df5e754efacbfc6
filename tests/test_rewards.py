"""Reward terms against hand-computed values of SPEC §5, every branch."""

import math

import numpy as np
import pytest

from coohoi_envs import rewards

Z = np.zeros(3)


def test_walk_reward_far_branch_hand_computed():
    root = np.array([0.0, 0.0, 0.9])
    stand = np.array([3.0, 4.0, 0.0])  # d = 5, u = (0.6, 0.8)
    vel = np.array([0.6, 0.8, 0.0]) * 0.5  # u·v = 0.5
    heading = np.array([1.0, 0.0])  # u·f = 0.6
    expected = 0.4 * math.exp(-0.5 * 25) + 0.4 * math.exp(-2 * 0.5**2) + 0.2 * 0.6**2
    got = rewards.walk_reward(root, vel, heading, stand, lifted=False, target_speed=1.0)
    assert got == pytest.approx(expected, rel=1e-12)


def test_walk_reward_speed_above_target_and_facing_away():
    root = np.array([0.0, 0.0, 0.9])
    stand = np.array([2.0, 0.0, 0.0])
    vel = np.array([1.5, 0.0, 0.0])  # faster than v*: the speed term saturates at 0.4
    heading = np.array([-1.0, 0.0, 0.0])  # facing away (3-D heading, z ignored): clipped at 0
    expected = 0.4 * math.exp(-0.5 * 4) + 0.4
    assert rewards.walk_reward(root, vel, heading, stand, False) == pytest.approx(expected)


def test_walk_reward_is_one_near_stand_point_or_when_lifted():
    root = np.array([[0.0, 0.0, 0.9], [0.0, 0.0, 0.9]])
    stand = np.array([[0.15, 0.1, 0.0], [9.0, 0.0, 0.0]])  # d = 0.18; d = 9
    heading = np.array([[0.0, 1.0], [0.0, 1.0]])
    r = rewards.walk_reward(root, np.zeros((2, 3)), heading, stand, lifted=np.array([False, True]))
    np.testing.assert_allclose(r, [1.0, 1.0])
    far = rewards.walk_reward(root[1], Z, heading[1], stand[1], lifted=False)
    assert far < 0.1


def test_held_reward_value_and_placed_branch():
    hand = np.array([[0.1, 0.2, 0.3], [5.0, 5.0, 5.0]])
    held = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    r = rewards.held_reward(hand, held, placed=np.array([False, True]))
    assert r[0] == pytest.approx(math.exp(-5 * (0.01 + 0.04 + 0.09)))
    assert r[1] == 1.0


def test_carry_reward_far_and_near_branches():
    q = np.array([1.0, 0.0, 0.0, 0.0])
    yaw90 = np.array([math.cos(math.pi / 4), 0.0, 0.0, math.sin(math.pi / 4)])
    # far: e = (3, 4, 0.5) → e² = 25.25, e_xy² = 25, r_dir = cos²(45°) = 0.5
    obj, tgt = np.array([0.0, 0.0, 0.25]), np.array([3.0, 4.0, 0.75])
    far = 0.5 * math.exp(-10 * 25.25) + 0.25 * math.exp(-0.5 * 25) + 0.25 * 0.5
    assert rewards.carry_reward(obj, tgt, q, yaw90) == pytest.approx(far)
    # near (e = 0.05 ≤ 0.1): 0.5 exp(-10 e²) + 0.25 r_dir + 0.25, quaternion sign does not matter
    near_obj = np.array([3.0, 4.05, 0.75])
    near = 0.5 * math.exp(-10 * 0.0025) + 0.25 * 1.0 + 0.25
    assert rewards.carry_reward(near_obj, tgt, -q, q) == pytest.approx(near)
    assert rewards.carry_reward(tgt, tgt, q, q) == pytest.approx(1.0)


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


def test_task_reward_weights_and_range():
    r = rewards.task_reward(np.array(1.0), np.array(0.5), np.array(0.2), np.array(0.6))
    assert r == pytest.approx(0.2 * 1 + 0.4 * 0.5 + 0.4 * (0.5 * 0.2 + 0.5 * 0.6))
    rng = np.random.default_rng(0)
    terms = rng.uniform(0, 1, (4, 1000))
    out = rewards.task_reward(*terms)
    assert out.shape == (1000,) and out.min() >= 0 and out.max() <= 1
    assert rewards.task_reward(*np.ones(4)) == pytest.approx(1.0)


def test_rewards_batch_over_leading_dims():
    rng = np.random.default_rng(1)
    shape = (3, 2)
    args = [rng.normal(size=shape + (3,)) for _ in range(2)] + [rng.normal(size=shape + (2,)), rng.normal(size=shape + (3,))]
    out = rewards.walk_reward(*args, lifted=np.zeros(shape, bool))
    assert out.shape == shape
    single = rewards.walk_reward(*(a[1, 0] for a in args), lifted=False)
    assert out[1, 0] == pytest.approx(single)


def test_face_reward_forward_only_ablation():
    root, target = np.zeros(3), np.array([5.0, 0.0, 0.0])
    away, back = np.array([-1.0, 0.0]), np.array([0.5, 0.0, 0.0])  # facing away, walking backwards to it
    assert rewards.face_reward(root, back, away, target) == 1.0
    assert rewards.face_reward(root, back, away, target, backward=False) == 0.0
    assert rewards.face_reward(root, back, np.array([1.0, 0.0]), target, backward=False) == 1.0

"""Grip points (SPEC §5): part of each handle's definition, carried per variant and scaled; and
the bottom-height predicates the lift and carry terms are gated on."""

import math

import numpy as np
import pytest

from coohoi_envs.terms import terminations
from coohoi_envs.config import COOP_DEFAULTS, CarryConfig
from coohoi_envs.core import CarryCore
from coohoi_envs.objects import BoxParams, ObjectPool, make_object
from coohoi_envs.rotations import quat_to_mat


def _frame(handle):
    return quat_to_mat(handle.quat)  # columns: handle x (into the object), y, z


@pytest.mark.parametrize("category", ["box", "long_box", "table", "armchair"])
def test_face_and_end_grips_are_the_side_face_centres_left_first(category):
    asset = make_object(category)
    handles = asset.handles if category != "long_box" else asset.handles[:2]
    for h in handles:
        R = _frame(h)
        left, right = h.grip_points
        np.testing.assert_allclose(0.5 * (left + right), h.center, atol=1e-12)
        np.testing.assert_allclose(left - h.center, h.half_extents[1] * R[:, 1], atol=1e-12)
        # left is the agent's left as it faces the object along x: z × x
        assert np.dot(left - h.center, np.cross(R[:, 2], R[:, 0])) > 0


def test_long_box_side_grips_lie_on_the_outer_face():
    asset = make_object("long_box")
    for h in asset.handles[2:]:
        R = _frame(h)
        outer = h.center - h.half_extents[0] * R[:, 0]
        left, right = h.grip_points
        np.testing.assert_allclose(0.5 * (left + right), outer, atol=1e-12)
        np.testing.assert_allclose(left - right, h.half_extents[1] * R[:, 1], atol=1e-12)
        assert abs(abs(outer[1]) - asset.half_extents[1]) < 1e-12  # on the object's long side
        assert left[2] == pytest.approx(h.center[2])


def test_pool_and_core_carry_scaled_grip_points_per_variant():
    pool = ObjectPool.sample(BoxParams, 3, seed=2)
    for v, a in enumerate(pool.assets):
        np.testing.assert_allclose(pool.grip_points[v], [h.grip_points for h in a.handles])
    core = CarryCore(CarryConfig(dimension_variants=3), num_worlds=6, seed=0)
    core.reset()
    for w in range(6):
        want = core.pool.grip_points[core.variant[w], core.handle[w]] * core.scale[w]
        np.testing.assert_allclose(core._grip[w], want)
    coop = CarryCore(CarryConfig(**COOP_DEFAULTS), num_worlds=2, seed=0)
    coop.reset()
    assert coop._grip.shape == (2, 2, 2, 3)
    assert not np.allclose(coop._grip[:, 0], coop._grip[:, 1])  # each agent its own handle's points


def test_bottom_height_rest_tipped_lifted():
    e, c = np.array([0.25, 0.25, 0.25]), np.zeros(3)
    eye = np.eye(3)
    assert terminations.bottom_height(np.array([0, 0, 0.25]), eye, c, e) == pytest.approx(0.0)
    tip = np.array([[1, 0, 0], [0, math.cos(math.pi / 4), -math.sin(math.pi / 4)],
                    [0, math.sin(math.pi / 4), math.cos(math.pi / 4)]])
    # tipped onto an edge: the centre is 0.354 m up, the lowest corner still on the floor
    assert terminations.bottom_height(np.array([0, 0, 0.25 * math.sqrt(2)]), tip, c, e) == pytest.approx(0.0)
    assert not terminations.lifted(np.array(0.0))
    b = terminations.bottom_height(np.array([0, 0, 0.55]), eye, c, e)
    assert b == pytest.approx(0.3) and terminations.lifted(b)
    # an off-centre bounding box (furniture whose body origin is not the box centre)
    assert terminations.bottom_height(np.array([0, 0, 0.3]), eye, np.array([0, 0, -0.05]), e) == pytest.approx(0.0)
    assert terminations.lifted(np.array(0.05)) and not terminations.lifted(np.array(0.049))


def test_near_and_placed():
    tgt = np.array([1.0, 0.0, 0.25])
    obj = np.array([[1.4, 0.0, 0.25], [1.1, 0.1, 0.25], [1.1, 0.1, 0.6], [1.6, 0.0, 0.25]])
    np.testing.assert_array_equal(terminations.near(obj, tgt), [True, True, True, False])
    lifted = np.array([False, False, True, False])
    np.testing.assert_array_equal(terminations.placed(obj, tgt, lifted), [False, True, False, False])


@pytest.mark.parametrize("start", ["holding", "grip"])
def test_clip_starts_begin_with_the_hands_at_the_grip_points(start):
    # the bundled clips hold a box on the upper half of its side faces; the box's handle boxes
    # span that half, so a start from a clip begins "gripped" (within 0.1 m), r_held near 1
    from coohoi_envs.config import PRESETS

    core = CarryCore(CarryConfig(**PRESETS["easy_aligned"], start_mix={start: 1.0}), num_worlds=16, seed=3)
    core.reset()
    res = core.compute()
    assert res.grip_distance.max() < 0.05
    assert res.terms["reward_held"].min() > 0.98

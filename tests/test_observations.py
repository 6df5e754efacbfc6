"""Observation terms (SPEC §4) without a simulator."""

import mujoco
import numpy as np
import pytest

from coohoi_envs.terms import observations as O
from coohoi_envs.objects import BoxParams, LongBoxParams
from coohoi_envs.rotations import quat_from_euler_xyz, quat_from_yaw, quat_mul, quat_normalize, quat_to_mat, quat_to_tan_norm

SPEC_NAMES = ["root_height", "body_pos", "body_rot", "body_vel", "body_ang_vel", "handle_bbox", "handle_pos",
              "handle_rot", "object_vel", "object_ang_vel", "target_bbox", "target_pos", "target_rot", "stand_point"]


def test_layout_matches_spec():
    lay = O.observation_layout()
    assert list(lay) == SPEC_NAMES
    sizes = [s.stop - s.start for s in lay.values()]
    assert sizes == [1, 42, 90, 45, 45, 24, 3, 6, 3, 3, 24, 3, 6, 3]
    assert lay["stand_point"].stop == 298 and O.HUMANOID_STATE_DIM == 223 and O.TASK_DIM == 75
    lay_m = O.observation_layout(observe_mass=True)
    assert lay_m["object_mass"] == slice(298, 299)


def _random_quats(rng, shape):
    return quat_normalize(rng.normal(size=shape + (4,)))


def test_rotation_helpers_match_mujoco():
    rng = np.random.default_rng(0)
    q = _random_quats(rng, (20,))
    for i in range(20):
        m = np.zeros(9)
        mujoco.mju_quat2Mat(m, q[i])
        np.testing.assert_allclose(quat_to_mat(q[i]).ravel(), m, atol=1e-12)
        np.testing.assert_allclose(quat_to_tan_norm(q[i]), m.reshape(3, 3)[:, [0, 2]].T.ravel(), atol=1e-12)
    ang = rng.uniform(-2, 2, (20, 3))
    np.testing.assert_allclose(O.euler_xyz_tan_norm(ang), quat_to_tan_norm(quat_from_euler_xyz(ang)), atol=1e-12)


def _scene(rng, yaw=0.0, shift=np.zeros(3)):
    """Random world-frame humanoid + handle arrays, then rotated about z by yaw and shifted."""
    rot = quat_from_yaw(np.array(yaw))
    R = quat_to_mat(rot)
    body_pos = rng.normal(size=(15, 3)) + np.array([0, 0, 1.0])
    body_quat = _random_quats(rng, (15,))
    vel, ang = rng.normal(size=(15, 3)), rng.normal(size=(15, 3))
    obj_pos, obj_quat = rng.normal(size=3), _random_quats(rng, ())
    tgt_pos, tgt_quat = rng.normal(size=3), _random_quats(rng, ())
    ov, oa = rng.normal(size=3), rng.normal(size=3)
    body_pos, obj_pos, tgt_pos = body_pos @ R.T + shift, obj_pos @ R.T + shift, tgt_pos @ R.T + shift
    body_quat, obj_quat, tgt_quat = quat_mul(rot, body_quat), quat_mul(rot, obj_quat), quat_mul(rot, tgt_quat)
    vel, ang, ov, oa = vel @ R.T, ang @ R.T, ov @ R.T, oa @ R.T
    h = BoxParams().build().handles[1]
    hm = quat_to_mat(h.quat)
    c, s = O.heading_cos_sin(body_quat[0])
    state = O.humanoid_state(body_pos, quat_to_mat(body_quat), vel, ang, c, s)
    handle = O.handle_world_geometry(obj_pos, quat_to_mat(obj_quat), h.center, h.half_extents, hm)
    target = O.handle_world_geometry(tgt_pos, quat_to_mat(tgt_quat), h.center, h.half_extents, hm)
    task = O.task_features(body_pos[0], c, s, handle, target, ov, oa)
    return state, task


def test_observation_invariant_to_world_yaw_and_xy_shift():
    a = _scene(np.random.default_rng(3))
    b = _scene(np.random.default_rng(3), yaw=1.1, shift=np.array([4.0, -7.0, 0.0]))
    np.testing.assert_allclose(a[0], b[0], atol=1e-10)
    np.testing.assert_allclose(a[1], b[1], atol=1e-10)
    # but a height change is seen (root height is absolute)
    c = _scene(np.random.default_rng(3), shift=np.array([0.0, 0.0, 0.5]))
    assert abs(c[0][0] - a[0][0]) == pytest.approx(0.5)


def test_state_of_upright_root_at_origin():
    body_pos = np.zeros((15, 3))
    body_pos[0] = [0, 0, 0.9]
    body_pos[1:] = np.arange(14 * 3).reshape(14, 3) * 0.01
    mats = np.tile(np.eye(3), (15, 1, 1))
    c, s = np.array(1.0), np.array(0.0)
    st = O.humanoid_state(body_pos, mats, np.zeros((15, 3)), np.zeros((15, 3)), c, s)
    lay = O.observation_layout()
    assert st[0] == 0.9
    np.testing.assert_allclose(st[lay["body_pos"]], body_pos[1:].ravel())
    np.testing.assert_allclose(st[lay["body_rot"]][:6], [1, 0, 0, 0, 0, 1])


def test_handle_geometry_of_cube_face_and_long_box_end():
    box = BoxParams(size=(0.5, 0.5, 0.5)).build()
    h = box.handles[2]  # the -x face: handle x axis points +x, into the box
    verts, held, frame, stand = O.handle_world_geometry(
        np.array([0, 0, 0.25]), np.eye(3), h.center, h.half_extents, quat_to_mat(h.quat))
    # a box's handle box is the upper half of the face's slab (objects/box.py BOX_GRIP_BAND)
    np.testing.assert_allclose(held, [0, 0, 0.375])
    np.testing.assert_allclose(stand, [-0.45, 0, 0], atol=1e-12)
    np.testing.assert_allclose(verts[0], [-0.25, -0.25, 0.25], atol=1e-12)  # signs (-,-,-)
    np.testing.assert_allclose(verts[7], [0.25, 0.25, 0.5], atol=1e-12)
    # the +x face: same vertex order in its own frame, so vertex 0 is at (+x, +y, bottom)
    h0 = box.handles[0]
    v0, _, _, s0 = O.handle_world_geometry(np.array([0, 0, 0.25]), np.eye(3), h0.center, h0.half_extents, quat_to_mat(h0.quat))
    np.testing.assert_allclose(v0[0], [0.25, 0.25, 0.25], atol=1e-12)
    np.testing.assert_allclose(s0, [0.45, 0, 0], atol=1e-12)
    lb = LongBoxParams().build()
    e = lb.handles[0]
    np.testing.assert_allclose(e.center, [0.75, 0, 0.125])
    np.testing.assert_allclose(e.half_extents, [0.25, 0.25, 0.125])
    _, held, _, stand = O.handle_world_geometry(np.zeros(3), np.eye(3), e.center, e.half_extents, quat_to_mat(e.quat))
    np.testing.assert_allclose(stand, [1.2, 0, 0], atol=1e-12)


def test_amp_features_layout_and_rest_pose():
    root_pos = np.array([1.0, 2.0, 0.9])
    q = quat_from_yaw(np.array(0.7))  # pure heading: removed from the root rotation
    keys = root_pos + np.array([[0.1, -0.2, 0.0], [0.1, 0.2, 0.0], [0.0, -0.1, -0.8], [0.0, 0.1, -0.8]]) @ quat_to_mat(q).T
    f = O.amp_features(root_pos, q, np.zeros(3), np.zeros(3), np.zeros(28), np.arange(28.0), keys)
    assert f.shape == (105,)
    assert f[0] == 0.9
    np.testing.assert_allclose(f[1:7], [1, 0, 0, 0, 0, 1], atol=1e-12)
    np.testing.assert_allclose(f[13:61], np.tile([1, 0, 0, 0, 0, 1], 8), atol=1e-12)
    np.testing.assert_allclose(f[61:65], 0.0)
    np.testing.assert_allclose(f[65:93], np.arange(28.0))
    np.testing.assert_allclose(f[93:96], [0.1, -0.2, 0.0], atol=1e-12)

"""Task layouts, handle choice and curriculum starts (issue 13 part 4; docs/env.md)."""

import math
import pickle

import gymnasium as gym
import numpy as np
import pytest

import coohoi_envs  # noqa: F401
from coohoi_envs.terms import reference_terms
from coohoi_envs.config import PRESETS, START_TYPES, TRAINING_ONLY_FIELDS, CarryConfig, evaluation_kwargs
from coohoi_envs.core import CarryCore
from coohoi_envs.humanoid import HAND_INDEX
from coohoi_envs.motions import DEFAULT_MOTION_SET, MotionLibrary
from coohoi_envs.rotations import yaw_of
from coohoi_envs.scripted.start_stability import start_stability
from coohoi_envs.starts.builders import (bottom_height, clip_frame_at_box, grip_frame, lift_frames, pre_grasp_frame, reach_frames,
                                          reach_in_frames)

CODE = {name: i for i, name in enumerate(START_TYPES)}


def _unit(a):
    return np.stack((np.cos(a), np.sin(a)), axis=-1)


def _geometry(core):
    """Root xy, root yaw, object xy, object yaw, stand points (B, 2) of the episode's handle."""
    k = reference_terms.kinematics(core, slice(None))
    return (core._qpos[:, :2], yaw_of(core._qpos[:, 3:7]), core._xpos[:, core.idx.object_body, :2],
            yaw_of(core._xquat[:, core.idx.object_body]), k.handle[3][:, 0, :2])


def _all_stand_points(core):
    """(B, H, 2) stand points of every handle of each world's object."""
    out = []
    for h in range(len(core.asset.handles)):
        core.handle[:] = h
        core._cache_handles(np.arange(core.B))
        out.append(reference_terms.kinematics(core, slice(None)).handle[3][:, 0, :2])
    return np.stack(out, axis=1)


def test_presets_are_configs():
    for name, kw in PRESETS.items():
        CarryConfig(**kw)
    easy = CarryConfig(**PRESETS["easy_aligned"])  # issue 14's evaluation config
    assert (easy.layout, easy.handle, easy.object) == ("aligned", "facing", "box")
    assert easy.size_scale == (0.9, 1.1) and easy.mass == (2.0, 5.0)
    assert easy.agent_distance == (1.0, 3.0) and easy.target_distance == (1.0, 3.0)
    assert easy.agent_yaw == easy.object_yaw == easy.target_yaw == easy.target_direction == (0.0, 0.0)
    assert CarryConfig().agent_yaw == (-math.pi, math.pi)  # the random layout's absolute ranges
    kw = PRESETS["easy_aligned"]  # a fresh dict: editing it leaves the preset alone; it pickles
    kw["mass"] = (9.0, 9.0)
    assert PRESETS["easy_aligned"]["mass"] == (2.0, 5.0)
    assert pickle.loads(pickle.dumps(CarryConfig(start_mix={"holding": 1.0}, **kw))).start_mix == {"holding": 1.0}


def test_aligned_layout_box_ahead_handle_facing_target_ahead():
    core = CarryCore(CarryConfig(**PRESETS["aligned"]), num_worlds=64, seed=3)
    core.reset()
    root, yaw, obj, obj_yaw, stand = _geometry(core)
    ahead = obj - root
    ahead /= np.linalg.norm(ahead, axis=1, keepdims=True)
    np.testing.assert_allclose(np.einsum("bi,bi->b", _unit(yaw), ahead), 1.0, atol=1e-9)  # faces the box
    # the handle's stand point lies on the line agent → box, on the agent's side
    to_stand = stand - root
    assert np.all(np.abs(ahead[:, 0] * to_stand[:, 1] - ahead[:, 1] * to_stand[:, 0]) < 1e-6)
    assert np.all(np.linalg.norm(stand - obj, axis=1) < np.linalg.norm(root - obj, axis=1))
    to_target = core.target_pos[:, :2] - obj
    to_target /= np.linalg.norm(to_target, axis=1, keepdims=True)
    np.testing.assert_allclose(np.einsum("bi,bi->b", to_target, ahead), 1.0, atol=1e-9)  # target straight ahead
    np.testing.assert_allclose(np.cos(yaw_of(core.target_quat) - obj_yaw), 1.0, atol=1e-9)  # turned like the box


def test_aligned_layout_ranges_are_offsets():
    core = CarryCore(CarryConfig(layout="aligned", agent_yaw=(0.3, 0.3), target_direction=(-0.5, -0.5)),
                     num_worlds=16, seed=0)
    core.reset()
    root, yaw, obj, _, _ = _geometry(core)
    ahead = np.arctan2(*(obj - root)[:, ::-1].T)
    np.testing.assert_allclose(np.cos(yaw - ahead - 0.3), 1.0, atol=1e-9)
    to_target = core.target_pos[:, :2] - obj
    np.testing.assert_allclose(np.cos(np.arctan2(to_target[:, 1], to_target[:, 0]) - ahead + 0.5), 1.0, atol=1e-9)


@pytest.mark.parametrize("handle", ["facing", "random"])
def test_facing_handle_is_the_nearest_face(handle):
    core = CarryCore(CarryConfig(handle=handle), num_worlds=64, seed=1)  # random layout
    core.reset()
    root = core._qpos[:, :2].copy()
    chosen = core.handle[:, 0].copy()
    nearest = np.argmin(np.linalg.norm(_all_stand_points(core) - root[:, None], axis=-1), axis=1)
    if handle == "facing":
        np.testing.assert_array_equal(chosen, nearest)
    else:
        assert np.mean(chosen == nearest) < 0.6  # random: about a quarter


@pytest.mark.parametrize("kwargs, match", [
    (dict(start_mix={"holding": 0.5}), "sum to 1"),
    (dict(start_mix={"carry": 1.0}), "unknown start type"),
    (dict(start_mix={"default": 1.5, "holding": -0.5}), "probability >= 0"),
    (dict(start_mix={}), "non-empty"),
    (dict(init="mixed", start_mix={"default": 1.0}), "either init"),
    (dict(layout="straight"), "layout='straight' is unknown"),
    (dict(handle="near"), "handle='near' is unknown"),
    (dict(layout="aligned", num_agents=2, object="long_box"), "single-agent"),
    (dict(reference_velocity_scale=-1.0), "reference_velocity_scale"),
    (dict(target_direction=(1.0, 0.0)), "target_direction"),
])
def test_bad_start_and_layout_fields_are_clear_errors(kwargs, match):
    with pytest.raises(ValueError, match=match):
        gym.make("CooHOI-Carry-v0", **kwargs)


def test_start_mix_draws_each_type_and_set_start_mix_changes_later_resets():
    mix = {"default": 0.25, "reference": 0.25, "stand_point": 0.25, "holding": 0.25}
    core = CarryCore(CarryConfig(start_mix=mix, **PRESETS["easy_aligned"]), num_worlds=128, seed=0)
    core.reset()
    counts = np.bincount(core.start_type, minlength=4)
    assert np.all(counts[1:] >= 16), counts  # each ≈ 32; rejected starts are redrawn, rarely default
    assert core.start_mix == mix
    core.set_start_mix({"holding": 1.0})
    core.reset(np.arange(64))
    assert np.all(core.start_type[:64] == CODE["holding"])
    assert np.all(bottom_height(core)[:64] >= 0.05)  # and those boxes are lifted
    with pytest.raises(ValueError, match="sum to 1"):
        core.set_start_mix({"holding": 0.3})
    assert core.start_mix == {"holding": 1.0}  # a bad mix leaves the old one
    # init / reference_prob keep their meaning
    assert CarryCore(CarryConfig(init="mixed", reference_prob=0.3), num_worlds=1).start_mix == \
        {"default": 0.7, "reference": 0.3}
    assert CarryCore(CarryConfig(), num_worlds=1).start_mix == {"default": 1.0}


def test_set_start_mix_reaches_vector_and_torchrl_envs():
    env = gym.make_vec("CooHOI-Carry-v0", num_envs=4, **PRESETS["easy_aligned"])
    env.reset(seed=0)
    assert np.all(env.core.start_type == CODE["default"])
    env.set_start_mix({"stand_point": 1.0})
    env.reset(seed=1)
    assert np.all(env.core.start_type == CODE["stand_point"])
    from coohoi_envs.faces.torchrl_env import CoopCarryTorchEnv

    t = CoopCarryTorchEnv(num_worlds=2, num_agents=1, object="box", seed=0)
    t.set_start_mix({"holding": 1.0})
    t.reset()
    assert np.all(t.core.start_type == CODE["holding"])


def test_stand_point_start_at_the_handle_hands_open_box_resting():
    # the default config: box scale 0.5–1.5, random handle
    core = CarryCore(CarryConfig(start_mix={"stand_point": 1.0}), num_worlds=48, seed=2)
    core.reset()
    assert np.all(core.start_type == CODE["stand_point"])
    root, yaw, obj, _, stand = _geometry(core)
    face_dir = _unit(yaw)  # facing the handle: the handle frame's x axis
    hx = np.einsum("bij,bj->bi", core._xmat[:, core.idx.object_body].reshape(-1, 3, 3),
                   core._h_mat[:, 0, :, 0])[:, :2]
    np.testing.assert_allclose(np.einsum("bi,bi->b", face_dir, hx), 1.0, atol=1e-6)
    # the crouched pre-grasp keeps the pick-up clip's distance from the face (knees clear of it)
    assert np.all(np.linalg.norm(root - stand, axis=1) < 0.31)
    assert np.all(core._hand_clearance(np.arange(core.B)) > 0.005)  # hands outside the box
    assert np.all(core._sensor[:, core.idx.object_contact.reshape(-1)].min(axis=1) > -0.001)  # no body in it
    np.testing.assert_allclose(core._xpos[:, core.idx.object_body, 2], core.asset.rest_height * core.scale)
    assert np.all(core.scale <= 1.0 + 1e-9)  # larger boxes shrunk to the clip's
    assert np.abs(core._qvel).max() == 0.0
    lib = core.motions
    g = pre_grasp_frame(lib)
    np.testing.assert_allclose(core._qpos[:, core.idx.dof_qpos[0]], np.broadcast_to(lib.qpos[g, 7:], (core.B, 28)))
    np.testing.assert_allclose(core._ctrl[:, core.idx.ctrl[0]], core._qpos[:, core.idx.dof_qpos[0]])
    # pre-grasp: hands below the shoulders, reached down towards the grip height
    hands = core._xpos[:, core.idx.body[0][list(HAND_INDEX)], 2]
    assert np.all(hands < 0.6)


def test_grip_start_squeezes_the_resting_box_at_the_clip_size_and_stands():
    """The lift's own start: the pick-up clip's last frame before the lift, hands pressed into the
    faces (the clip's squeeze), box resting at the clip's size; PD holding the pose keeps it up."""
    core = CarryCore(CarryConfig(start_mix={"grip": 1.0}, **PRESETS["easy_aligned"]), num_worlds=16, seed=3)
    core.reset()
    assert np.all(core.start_type == CODE["grip"])
    lib = core.motions
    g = grip_frame(lib)
    assert g > pre_grasp_frame(lib)  # after the reach, before the lift
    np.testing.assert_allclose(core._qpos[:, core.idx.dof_qpos[0]], np.broadcast_to(lib.qpos[g, 7:], (core.B, 28)))
    np.testing.assert_allclose(core.scale, 1.0)  # the clip's 0.5 m box
    np.testing.assert_allclose(bottom_height(core), 0.0, atol=1e-6)  # resting
    clearance = core._hand_clearance(np.arange(core.B))
    assert np.all(clearance < -0.009) and np.all(clearance > -0.03)  # squeezed in, as the clip is
    root, yaw, _, _, stand = _geometry(core)
    assert np.all(np.linalg.norm(root - stand, axis=1) < 0.31)
    # the root stands where the clip's does, clip_frame_at_box's distance behind the face: the stand
    # point is stand_offset behind it, so root → stand point along the heading is their difference
    behind = clip_frame_at_box(lib, [g])[3][0]
    np.testing.assert_allclose(np.einsum("bi,bi->b", stand - root, _unit(yaw)), behind - core.cfg.stand_offset, atol=1e-6)
    st = start_stability("grip", worlds=32, seconds=1.0, seed=0)
    assert st["up"] >= 0.9 and st["lifted_at_start"] == 0.0, st
    with pytest.raises(ValueError, match="grip starts need a single agent"):
        CarryCore(CarryConfig(num_agents=2, object="long_box", start_mix={"grip": 1.0}), num_worlds=1)


def test_holding_start_box_squeezed_and_lifted_at_rest():
    core = CarryCore(CarryConfig(start_mix={"holding": 1.0}, mass=(2.0, 5.0)), num_worlds=32, seed=4)
    core.reset()
    assert np.all(core.start_type == CODE["holding"])
    assert np.all(bottom_height(core) > 0.3)
    hands = core._xpos[:, core.idx.body[0][list(HAND_INDEX)]]
    obj = core._xpos[:, core.idx.object_body]
    assert np.all(np.linalg.norm(hands.mean(axis=1)[:, :2] - obj[:, :2], axis=1) < 0.03)  # box between the hands
    assert np.all(core._hand_clearance(np.arange(core.B)) < 0.0)  # squeezed into its faces
    assert np.abs(core._qvel).max() == 0.0
    names = [core.motions.clip_names[i] for i in range(core.motions.num_clips)]
    assert any("carry" in n for n in names)


def test_lift_start_squeezes_the_box_between_floor_and_carry_height_at_rest():
    """The lift's reverse curriculum: pick-up clip frames from the grip to the top of the lift,
    box between the hands at heights from the floor up to the holding starts', humanoid at rest."""
    core = CarryCore(CarryConfig(start_mix={"lift": 1.0}, **PRESETS["easy_aligned"]), num_worlds=64, seed=5)
    core.reset()
    assert np.all(core.start_type == CODE["lift"])
    first, last = lift_frames(core.motions)
    assert first == grip_frame(core.motions) and last - first >= 20  # a lift of >= 0.67 s at 30 fps
    lib = core.motions
    assert lib.object_pos[last, 2] - lib.object_pos[first, 2] > 0.6  # the clip raises the box > 0.6 m
    b = bottom_height(core)
    assert b.min() < 0.1 and b.max() > 0.5 and np.all(b >= -1e-6)  # spread over the whole lift
    np.testing.assert_allclose(core.scale, 1.0)  # the clip's box
    hands = core._xpos[:, core.idx.body[0][list(HAND_INDEX)]]
    obj = core._xpos[:, core.idx.object_body]
    assert np.all(np.linalg.norm(hands.mean(axis=1)[:, :2] - obj[:, :2], axis=1) < 0.05)  # box between the hands
    assert np.all(core._hand_clearance(np.arange(core.B)) < 0.0)  # squeezed into its faces
    assert np.abs(core._qvel).max() == 0.0
    # PD holding the pose stays up; the target follows the box, and the carry curriculum's knob moves it
    st = start_stability("lift", worlds=32, seconds=1.0, seed=0)
    assert st["up"] >= 0.9 and st["lifted_at_start"] > 0.5, st
    near = CarryCore(CarryConfig(start_mix={"lift": 1.0}, holding_target_scale=0.5, **PRESETS["easy_aligned"]),
                     num_worlds=64, seed=5)
    near.reset()
    full = core.target_pos[:, :2] - obj[:, :2]
    np.testing.assert_allclose(near.target_pos[:, :2] - near._xpos[:, near.idx.object_body, :2], 0.5 * full, atol=1e-9)
    with pytest.raises(ValueError, match="lift starts need a single agent"):
        CarryCore(CarryConfig(num_agents=2, object="long_box", start_mix={"lift": 1.0}), num_worlds=1)


def test_lift_phase_draws_lift_starts_from_a_share_of_the_lift():
    """lift_phase (lo, hi): lift starts from that share of the lift's time, the same draws otherwise;
    put-down starts and evaluation keep the whole lift (a training aid)."""
    def make(kind="lift", **kw):
        core = CarryCore(CarryConfig(start_mix={kind: 1.0}, **kw, **PRESETS["easy_aligned"]), num_worlds=64, seed=5)
        core.reset()
        return core

    full, low, high = make(), make(lift_phase=(0.0, 0.3)), make(lift_phase=(0.7, 1.0))
    b_full, b_low, b_high = bottom_height(full), bottom_height(low), bottom_height(high)
    assert b_low.max() < 0.25 and b_high.min() > 0.3 and b_full.min() < 0.1 < 0.5 < b_full.max(), (b_low.max(), b_high.min())
    np.testing.assert_array_equal(low.variant, full.variant)  # only the clip time moved
    np.testing.assert_array_equal(low.handle, full.handle)
    put, put_low = make("put_down"), make("put_down", lift_phase=(0.0, 0.3))
    np.testing.assert_array_equal(put._qpos, put_low._qpos)
    assert "lift_phase" in TRAINING_ONLY_FIELDS and "lift_phase" not in evaluation_kwargs({"lift_phase": (0.0, 0.3)})
    assert CarryConfig(lift_phase=[0, 0.5]).lift_phase == (0.0, 0.5)
    for bad in [(0.5, 0.5), (-0.1, 0.5), (0.2, 1.2), (0.1,), "low", (0.0, float("nan"))]:
        with pytest.raises(ValueError, match="lift_phase"):
            CarryConfig(lift_phase=bad)


def test_put_down_start_is_a_lift_pose_with_the_target_near_the_held_box():
    """The put-down's reverse curriculum: the lift start's episodes (same poses, same boxes), each
    target moved along its drawn offset to a uniform distance within near_radius of the box."""
    def make(kind, **kw):
        core = CarryCore(CarryConfig(start_mix={kind: 1.0}, **kw, **PRESETS["easy_aligned"]), num_worlds=128, seed=5)
        core.reset()
        return core, core._xpos[:, core.idx.object_body].copy()

    (lift, box_l), (put, box_p) = make("lift"), make("put_down")
    assert np.all(put.start_type == CODE["put_down"])
    np.testing.assert_array_equal(box_p, box_l)
    np.testing.assert_array_equal(put._qpos, lift._qpos)
    full, near = lift.target_pos[:, :2] - box_l[:, :2], put.target_pos[:, :2] - box_p[:, :2]
    frac = np.linalg.norm(near, axis=1) / np.linalg.norm(full, axis=1)
    np.testing.assert_allclose(near, frac[:, None] * full, atol=1e-9)  # on the drawn line
    dist = np.linalg.norm(near, axis=1)
    assert dist.max() <= 0.5 + 1e-9 and dist.min() >= 0.0 and 0.2 < dist.mean() < 0.3  # uniform in [0, 0.5)
    tight, box_r = make("put_down", near_radius=0.3)
    assert np.linalg.norm(tight.target_pos[:, :2] - box_r[:, :2], axis=1).max() <= 0.3 + 1e-9
    with pytest.raises(ValueError, match="put_down starts need a single agent"):
        CarryCore(CarryConfig(num_agents=2, object="long_box", start_mix={"put_down": 1.0}), num_worlds=1)


def test_near_target_share_puts_that_share_of_holding_targets_a_random_way_along():
    """Put-down practice: with near_target_share, that share of holding starts has its target at a
    uniform fraction of its xy offset from the held box, on the same line; the rest are untouched."""
    def offsets(share):
        core = CarryCore(CarryConfig(start_mix={"holding": 1.0}, near_target_share=share, **PRESETS["easy_aligned"]),
                         num_worlds=256, seed=3)
        core.reset()
        return core.target_pos[:, :2] - core._xpos[:, core.idx.object_body, :2], core._xpos[:, core.idx.object_body].copy()

    (full, box0), (all_near, box1), (half, box2) = offsets(0.0), offsets(1.0), offsets(0.5)
    np.testing.assert_array_equal(box1, box0)  # the fractions have their own stream: the same episodes
    np.testing.assert_array_equal(box2, box0)
    frac = np.linalg.norm(all_near, axis=1) / np.linalg.norm(full, axis=1)
    np.testing.assert_allclose(all_near, frac[:, None] * full, atol=1e-9)  # along the drawn offset
    assert frac.max() < 1.0 and frac.min() >= 0.0 and 0.4 < frac.mean() < 0.6  # uniform in [0, 1)
    moved = ~np.isclose(np.linalg.norm(half - full, axis=1), 0.0, atol=1e-9)
    assert 0.4 < moved.mean() < 0.6, moved.mean()
    with pytest.raises(ValueError, match="near_target_share must be a number in"):
        CarryConfig(near_target_share=1.5)
    from coohoi_envs.config import evaluation_kwargs
    assert "near_target_share" not in evaluation_kwargs({"near_target_share": 0.3, "mass": 5.0})  # scored on SPEC's task


def test_holding_target_scale_brings_the_target_nearer_the_held_box():
    """The carry curriculum's knob: same draws, target at the given fraction of its xy offset."""
    def offsets(scale):
        core = CarryCore(CarryConfig(start_mix={"holding": 1.0}, **PRESETS["easy_aligned"]), num_worlds=16, seed=7)
        if scale != 1.0:
            core.set_holding_target_scale(scale)
        core.reset()
        assert core.holding_target_scale == scale
        return core.target_pos[:, :2] - core._xpos[:, core.idx.object_body, :2], core.target_pos[:, 2]

    full, z_full = offsets(1.0)
    near, z_near = offsets(0.25)
    assert np.all(np.linalg.norm(full, axis=1) > 0.9)  # the easy config's 1–3 m
    np.testing.assert_allclose(near, 0.25 * full, atol=1e-9)
    np.testing.assert_allclose(z_near, z_full)  # on the floor either way
    with pytest.raises(ValueError, match="holding_target_scale must be a number in"):
        CarryCore(CarryConfig(), num_worlds=1).set_holding_target_scale(0.0)
    with pytest.raises(ValueError, match="holding_target_scale"):
        CarryConfig(holding_target_scale=1.5)
    env = gym.make_vec("CooHOI-Carry-v0", num_envs=2)
    env.set_holding_target_scale(0.5)
    assert env.core.holding_target_scale == 0.5


def test_approach_scale_brings_default_starts_nearer_the_stand_point():
    """The approach curriculum's knob: same draws, the agent on its line to the box at the given
    fraction of its distance beyond the spawn clearance; other start types keep their placement."""
    from coohoi_envs.starts.resets import spawn_clearance

    def placement(scale, mix):
        core = CarryCore(CarryConfig(start_mix=mix, **PRESETS["easy_aligned"]), num_worlds=16, seed=7)
        if scale != 1.0:
            core.set_approach_scale(scale)
        core.reset()
        r = core.idx.root_qpos[0]
        rel = core._qpos[:, r : r + 2] - core._xpos[:, core.idx.object_body, :2]
        return rel, spawn_clearance(core.asset, core.scale), core.start_type.copy()

    full, lo, _ = placement(1.0, {"default": 1.0})
    near, lo_near, _ = placement(0.25, {"default": 1.0})
    np.testing.assert_allclose(lo_near, lo)
    d_full, d_near = np.linalg.norm(full, axis=1), np.linalg.norm(near, axis=1)
    assert np.all(d_full > lo + 0.05)  # the easy config's 1–3 m is beyond the clearance
    np.testing.assert_allclose(d_near - lo, 0.25 * (d_full - lo), atol=1e-6)
    np.testing.assert_allclose(near / d_near[:, None], full / d_full[:, None], atol=1e-6)  # same direction
    held, _, types = placement(0.25, {"holding": 1.0})
    held_full, _, _ = placement(1.0, {"holding": 1.0})
    kept = types == CODE["holding"]
    assert kept.any()
    np.testing.assert_allclose(held[kept], held_full[kept], atol=1e-9)  # holding starts do not move
    with pytest.raises(ValueError, match="approach_scale must be a number in"):
        CarryCore(CarryConfig(), num_worlds=1).set_approach_scale(0.0)
    with pytest.raises(ValueError, match="approach_scale=0.5 is single-agent"):
        CarryConfig(num_agents=2, object="long_box", approach_scale=0.5)
    env = gym.make_vec("CooHOI-Carry-v0", num_envs=2)
    env.set_approach_scale(0.5)
    assert env.core.approach_scale == 0.5


def test_near_approach_share_puts_that_share_of_default_starts_a_step_from_the_box():
    """near_approach_share: per episode, a default start at near_approach_scale of its distance
    beyond the clearance, the others at approach_scale; the draws are the same whatever the share,
    and evaluation drops the aid (a training-only field)."""
    from coohoi_envs.config import evaluation_kwargs
    from coohoi_envs.starts.resets import spawn_clearance

    def beyond(**kw):
        core = CarryCore(CarryConfig(start_mix={"default": 1.0}, **PRESETS["easy_aligned"], **kw), num_worlds=64, seed=3)
        core.reset()
        r = core.idx.root_qpos[0]
        rel = core._qpos[:, r : r + 2] - core._xpos[:, core.idx.object_body, :2]
        return np.linalg.norm(rel, axis=1) - spawn_clearance(core.asset, core.scale)

    full, half, every = beyond(), beyond(near_approach_share=0.5, near_approach_scale=0.1), beyond(near_approach_share=1.0)
    np.testing.assert_allclose(every, 0.05 * full, atol=1e-6)  # the default near scale
    near = np.isclose(half, 0.1 * full, atol=1e-6)
    assert np.all(near | np.isclose(half, full, atol=1e-6))
    assert 16 <= near.sum() <= 48  # about half of 64
    np.testing.assert_array_equal(beyond(near_approach_share=0.0), full)
    assert "near_approach_share" not in evaluation_kwargs({"near_approach_share": 0.5, "near_approach_scale": 0.1})
    for bad, said in ((dict(near_approach_share=1.5), "near_approach_share must be a number in [0, 1]"),
                      (dict(near_approach_scale=0.0), "near_approach_scale must be a number in"),
                      (dict(num_agents=2, object="long_box", near_approach_share=0.5), "near_approach_share=0.5 is single-agent")):
        with pytest.raises(ValueError, match=said.replace("[", r"\[").replace("]", r"\]")):
            CarryConfig(**bad)


def test_reference_and_holding_starts_stand_by_themselves():
    """SPEC §8 / issue 13: hold-the-pose PD keeps ≥ 90 % up for 1 s; holding keeps ≥ 90 % of boxes up."""
    ref = start_stability("reference", worlds=64, seconds=1.0, seed=0)
    hold = start_stability("holding", worlds=64, seconds=1.0, seed=0)
    assert ref["up"] >= 0.9, ref
    assert hold["up"] >= 0.9, hold
    assert hold["lifted_at_start"] == 1.0 and hold["box_kept"] >= 0.9, hold


def test_stand_point_start_needs_a_pick_up_clip():
    walk = MotionLibrary.from_file(DEFAULT_MOTION_SET)
    walk = MotionLibrary([c for c in walk.clips if "walk" in (c.tags or ())])
    with pytest.raises(ValueError, match="pick-up clip"):
        CarryCore(CarryConfig(start_mix={"stand_point": 1.0}), num_worlds=1, motion_library=walk)
    with pytest.raises(ValueError, match="carry clips"):
        CarryCore(CarryConfig(start_mix={"holding": 1.0}), num_worlds=1, motion_library=walk).reset()
    with pytest.raises(ValueError, match="holding starts need a single agent"):
        CarryCore(CarryConfig(num_agents=2, object="long_box", start_mix={"holding": 1.0}), num_worlds=1)


def test_reference_velocity_scale_scales_the_clip_velocities():
    qvel = []
    for scale in (1.0, 0.5):
        core = CarryCore(CarryConfig(init="reference", reference_velocity_scale=scale), num_worlds=8, seed=5)
        core.reset()
        qvel.append(core._qvel.copy())
    assert np.abs(qvel[0]).max() > 0.3
    np.testing.assert_allclose(qvel[1], 0.5 * qvel[0], atol=1e-12)


def test_walking_start_strides_towards_the_box_from_the_default_position():
    """Walking starts: a forward-walk clip frame at the default start's position and heading, at the
    clip's velocity, so the root already moves towards the stand point; the box rests."""
    cfg = dict(PRESETS["easy_aligned"], agent_distance=(2.0, 2.0))
    walk = CarryCore(CarryConfig(start_mix={"walking": 1.0}, **cfg), num_worlds=32, seed=3)
    default = CarryCore(CarryConfig(start_mix={"default": 1.0}, **cfg), num_worlds=32, seed=3)
    walk.reset()
    default.reset()
    assert np.all(walk.start_type == CODE["walking"])
    r, v = walk.idx.root_qpos[0], walk.idx.root_qvel[0]
    np.testing.assert_allclose(walk._qpos[:, r:r + 2], default._qpos[:, r:r + 2], atol=0.02)
    res = walk.compute()
    root_xy, _, _, _, stand = _geometry(walk)
    to_stand = (stand - root_xy) / np.linalg.norm(stand - root_xy, axis=1, keepdims=True)
    along = np.sum(walk._qvel[:, v:v + 2] * to_stand, axis=1)
    assert np.all(along > 0.3), along  # walking clips move forward at 0.6-0.8 m/s
    assert np.all(bottom_height(walk) < 0.01) and np.all(res.root_speed[:, 0] > 0.3)


def test_walking_clips_must_be_object_free_clips_of_the_motion_set():
    with pytest.raises(ValueError, match="'moonwalk'.* not in the motion set"):
        CarryCore(CarryConfig(start_mix={"walking": 1.0}, walking_clips=("moonwalk",)), num_worlds=1)
    with pytest.raises(ValueError, match="without an object"):
        CarryCore(CarryConfig(start_mix={"walking": 1.0}, walking_clips=("carry_forward",)), num_worlds=1)
    with pytest.raises(ValueError, match="walking_clips"):
        CarryCore(CarryConfig(walking_clips=()), num_worlds=1)


def test_grip_phase_draws_grip_starts_from_the_reach_in():
    """grip_phase (lo, hi): grip starts from that share of the pick-up clip's reach-in (0 its first
    frame, standing at the box; 1 the grip frame), box at the clip's size and resting, humanoid at
    rest and up under PD; (1, 1), the default and the evaluation's, is the grip frame itself."""
    def make(**kw):
        core = CarryCore(CarryConfig(start_mix={"grip": 1.0}, **kw, **PRESETS["easy_aligned"]), num_worlds=64, seed=3)
        core.reset()
        return core

    grip, point, reach, crouch = make(), make(grip_phase=(1.0, 1.0)), make(grip_phase=(0.0, 1.0)), make(grip_phase=(0.0, 0.0))
    np.testing.assert_array_equal(point._qpos, grip._qpos)  # the default draws nothing more
    lib = grip.motions
    first, last = reach_frames(lib)
    assert first == lib.frame_offset[int(np.flatnonzero(np.asarray(lib.clip_names) == "pick_up")[0])]
    assert last == grip_frame(lib) and first < pre_grasp_frame(lib) < last
    dof = crouch.idx.dof_qpos[0]
    np.testing.assert_allclose(crouch._qpos[:, dof], np.broadcast_to(lib.qpos[first, 7:], (64, 28)))
    # upright at the box at phase 0, crouched at the grip frame; the reach-in spreads over both
    z = reach._qpos[:, 2]
    assert crouch._qpos[:, 2].min() > grip._qpos[:, 2].max() + 0.3
    assert np.ptp(z) > 0.3 and grip._qpos[:, 2].min() - 0.01 < z.min() and z.max() < crouch._qpos[:, 2].max() + 0.01
    for core in (reach, crouch):
        assert np.all(core.start_type == CODE["grip"]) and np.abs(core._qvel).max() == 0.0
        np.testing.assert_allclose(core.scale, 1.0)  # the clip's box, as in the clip
        np.testing.assert_allclose(bottom_height(core), 0.0, atol=1e-6)
    np.testing.assert_array_equal(reach.variant, grip.variant)
    draws = reach_in_frames(lib, np.random.default_rng(0), 4000, (0.5, 0.75))
    lo, hi = round(first + 0.5 * (last - first)), round(first + 0.75 * (last - first))
    assert draws.min() == lo and draws.max() == hi
    st = start_stability("grip", worlds=32, seconds=1.0, seed=0, grip_phase=(0.0, 1.0))
    assert st["up"] >= 0.9 and st["start_type_share"] == 1.0, st
    assert "grip_phase" in TRAINING_ONLY_FIELDS and "grip_phase" not in evaluation_kwargs({"grip_phase": (0.0, 1.0)})
    assert CarryConfig(grip_phase=[0, 1]).grip_phase == (0.0, 1.0)
    for bad in [(0.6, 0.5), (-0.1, 0.5), (0.2, 1.2), (0.1,), "low", (0.0, float("nan")), (True, 1.0)]:
        with pytest.raises(ValueError, match="grip_phase"):
            CarryConfig(grip_phase=bad)


def test_grip_jitter_moves_reach_in_starts_by_their_distance_from_the_grip_frame():
    """grip_jitter (metres, degrees): a grip start's root moves by uniform offsets of up to that along
    and beside its heading and in heading, times 1 - its reach-in phase: the full offset upright at
    the box (phase 0), none at the grip frame; the default and the grip frame draw nothing more."""
    from coohoi_envs.rotations import yaw_of
    from coohoi_envs.starts.walk_end import world_faces

    def make(**kw):
        core = CarryCore(CarryConfig(start_mix={"grip": 1.0}, **kw, **PRESETS["easy_aligned"]), num_worlds=64, seed=3)
        core.reset()
        return core

    def face_frame(core):  # root xy behind and beside the handle's face, heading off the handle's (degrees)
        face, heading = world_faces(core, np.arange(64))
        d = core._qpos[:, :2] - face
        c, s = np.cos(heading), np.sin(heading)
        off = np.degrees(np.angle(np.exp(1j * (yaw_of(core._qpos[:, 3:7]) - heading))))
        return c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1], off

    up, moved = make(grip_phase=(0.0, 0.0)), make(grip_phase=(0.0, 0.0), grip_jitter=(0.1, 20.0))
    a0, s0, h0 = face_frame(up)
    a1, s1, h1 = face_frame(moved)
    assert np.abs(a1 - a0).max() <= 0.1 + 1e-9 and np.abs(s1 - s0).max() <= 0.1 + 1e-9 and np.abs(h1 - h0).max() <= 20 + 1e-6
    assert np.abs(a1 - a0).max() > 0.05 and np.abs(s1 - s0).max() > 0.05 and np.abs(h1 - h0).max() > 10
    np.testing.assert_array_equal(moved._qpos[:, up.idx.dof_qpos[0]], up._qpos[:, up.idx.dof_qpos[0]])  # the pose kept
    np.testing.assert_allclose(moved._qpos[:, 2], up._qpos[:, 2])
    # at the grip frame nothing moves, drawn (phase 1, 1) or by default
    np.testing.assert_allclose(make(grip_phase=(1.0, 1.0), grip_jitter=(0.1, 20.0))._qpos, make()._qpos)
    assert "grip_jitter" in TRAINING_ONLY_FIELDS
    for bad in [(-0.1, 5.0), (0.1,), (0.1, 200.0), "wide", (0.1, float("inf"))]:
        with pytest.raises(ValueError, match="grip_jitter"):
            CarryConfig(grip_jitter=bad)

"""The compiled per-world writes of an episode start equal their numpy definitions, bit for bit."""

from collections import namedtuple

import numpy as np
import pytest

from coohoi_envs.config import PRESETS, CarryConfig
from coohoi_envs.core import CarryCore
from coohoi_envs.objects import world_params
from coohoi_envs.objects.pool import GEOM_FIELDS
from coohoi_envs.rotations import quat_from_yaw
from coohoi_envs.starts import world_writes

CONFIGS = {
    "box variants, wide mass and scale": dict(object="box", dimension_variants=4, mass=(2.0, 40.0), size_scale=(0.5, 1.5)),
    "sofa variants": dict(object="sofa", dimension_variants=3),
    "long box, two agents": dict(object="long_box", num_agents=2),
    "easy box, whole-object observation": dict(PRESETS["easy_aligned"], whole_object_obs=True),
}


@pytest.mark.parametrize("name", sorted(CONFIGS))
def test_a_reset_writes_the_draws_pose_and_the_variants_geometry(name):
    core = CarryCore(CarryConfig(**CONFIGS[name]), num_worlds=8, seed=2)
    core.reset()
    ids = np.array([1, 4, 6])
    draw = core._take_draws(ids.size)
    core.reset(ids, draw=draw, reference=False)  # default starts from a known draw (reset sets its heights)
    ix, pool = core.idx, core.pool
    g = np.concatenate((ix.object_geoms, ix.target_geoms))
    v, s, m = core.variant[ids], core.scale[ids], core.mass[ids]
    np.testing.assert_array_equal(s, draw.scale)
    np.testing.assert_array_equal(m, draw.mass)
    # MuJoCo's rows: qpos0 with the roots, the object and the target marker where the draw put them
    want = np.tile(core.scene.qpos0, (ids.size, 1))
    for a in range(core.A):
        r = ix.root_qpos[a]
        want[:, r:r + 2] = draw.agent_pos[:, a]
        want[:, r + 2] = core._root_z
        want[:, r + 3:r + 7] = quat_from_yaw(draw.agent_yaw[:, a])
    o = ix.object_qpos
    want[:, o:o + 3], want[:, o + 3:o + 7] = draw.object_pos, draw.object_quat
    # the worlds have not stepped: their qpos is the written one (forward kinematics leaves it)
    np.testing.assert_array_equal(core._qpos[ids], want)
    assert not core._qvel[ids].any() and not core._ctrl[ids].any()
    np.testing.assert_array_equal(core._mocap_pos[ids, ix.target_mocap], draw.target_pos)
    np.testing.assert_array_equal(core._mocap_quat[ids, ix.target_mocap], draw.target_quat)
    # per-world model fields: the variant's geometry at the world's scale, the marker mirroring it
    for f in GEOM_FIELDS:
        base = pool.geom[f][v]
        if f not in world_params.UNSCALED_GEOM_FIELDS:
            base = base * s.reshape((-1,) + (1,) * (base.ndim - 1))
        np.testing.assert_array_equal(core.batch.expanded(f)[ids[:, None], g], np.concatenate((base, base), axis=1),
                                      err_msg=f)
    b = ix.object_body
    np.testing.assert_array_equal(core.batch.expanded("body_mass")[ids, b], m)
    np.testing.assert_array_equal(core.batch.expanded("body_inertia")[ids, b],
                                  pool.inertia_per_kg[v] * (m * s**2)[:, None])
    np.testing.assert_array_equal(core.batch.expanded("body_ipos")[ids, b], pool.ipos[v] * s[:, None])
    np.testing.assert_array_equal(core.batch.expanded("body_iquat")[ids, b], pool.iquat[v])
    # the handle caches: each agent's handle box, grip points and the bounding box, scaled
    h, sc = core.handle[ids], s[:, None, None]
    np.testing.assert_array_equal(core._h_center[ids], pool.handle_center[v[:, None], h] * sc)
    np.testing.assert_array_equal(core._h_half[ids], pool.handle_half[v[:, None], h] * sc)
    np.testing.assert_array_equal(core._h_mat[ids], pool.handle_mat[v[:, None], h])
    np.testing.assert_array_equal(core._grip[ids], pool.grip_points[v[:, None], h] * sc[..., None])
    np.testing.assert_array_equal(core._bbox_c[ids], core._bbox_center[v] * s[:, None])
    np.testing.assert_array_equal(core._bbox_e[ids], pool.half_extents[v] * s[:, None])
    if core.cfg.whole_object_obs:  # the observed box is the whole bounding box, in each handle's frame
        half = np.abs(np.swapaxes(core._h_mat[ids], -1, -2)) @ (pool.half_extents[v] * s[:, None])[:, None, :, None]
        np.testing.assert_array_equal(core._o_half[ids], half[..., 0])
        np.testing.assert_array_equal(core._o_center[ids], np.broadcast_to(core._bbox_c[ids][:, None], (ids.size, core.A, 3)))
    else:
        np.testing.assert_array_equal(core._o_center[ids], core._h_center[ids])
        np.testing.assert_array_equal(core._o_half[ids], core._h_half[ids])


def test_a_kernel_whose_bundle_fields_are_out_of_order_is_refused(monkeypatch):
    world_writes._check_arguments()  # as imported: in order
    swapped = namedtuple("StartPose", "agent_quat agent_pos object_pos object_quat target_pos target_quat")
    monkeypatch.setattr(world_writes, "StartPose", swapped)
    with pytest.raises(RuntimeError, match="_place_worlds parameters"):
        world_writes._check_arguments()
    monkeypatch.undo()
    world_params._check_writer_arguments()
    monkeypatch.setattr(world_params, "Layout", namedtuple("Layout", "body geoms dofs nodes geom_scaled"))
    with pytest.raises(RuntimeError, match="_write_worlds parameters"):
        world_params._check_writer_arguments()

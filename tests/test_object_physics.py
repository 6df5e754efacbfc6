"""Object physics (SPEC §1, §8, issue 3): drops settle upright; the scripted squeeze lifts every
category (pelvises welded); figures are recorded in docs/physics.md "Scripted squeeze"."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
import trimesh

from coohoi_envs.objects import OBJECT_CATEGORIES, load_mesh_object, make_object
from coohoi_envs.scripted.controller import SqueezeConfig, build_drop_world, build_squeeze_world, run_squeeze


def _drop(asset, seconds: float = 2.0):
    m = build_drop_world(asset, height=0.5)
    d = mujoco.MjData(m)
    for _ in range(int(seconds / m.opt.timestep)):
        mujoco.mj_step(m, d)
    return m, d


@pytest.mark.parametrize("name", sorted(OBJECT_CATEGORIES))
def test_dropped_from_half_a_metre_it_rests_upright(name):
    asset = make_object(name)
    m, d = _drop(asset)
    assert np.isfinite(d.qpos).all() and np.isfinite(d.qvel).all()
    assert all(w.number == 0 for w in d.warning), "MuJoCo warned"
    assert np.linalg.norm(d.qvel) < 0.05, "not at rest"
    assert d.xmat[1][8] > 0.995, "not upright"  # body z axis · world z
    assert d.qpos[2] == pytest.approx(asset.rest_height, abs=0.01)
    assert np.linalg.norm(d.qpos[:2]) < 0.05, "wandered off"


def test_dropped_user_mesh_rests_upright(tmp_path):
    path = tmp_path / "crate.stl"
    trimesh.creation.box(extents=(0.45, 0.35, 0.3)).export(path)
    asset = load_mesh_object(path, mass=5.0)
    m, d = _drop(asset)
    assert np.linalg.norm(d.qvel) < 0.05 and d.xmat[1][8] > 0.995
    assert d.qpos[2] == pytest.approx(asset.rest_height, abs=0.01)


def _lift(name, mass=None, agents=1, **cfg):
    config = SqueezeConfig(**cfg)
    world = build_squeeze_world(make_object(name), num_agents=agents, mass=mass, config=config)
    res = run_squeeze(world, config)
    assert res.ok
    return res


def test_one_humanoid_lifts_and_holds_the_10kg_box():
    res = _lift("box", mass=10.0)
    assert res.min_hold_lift >= 0.2, res  # SPEC §8: >= 0.2 m, held 2 s
    assert res.hold_slip < 0.05 and res.hold_com_drift < 0.05, res  # < 5 cm relative to the hands
    assert res.max_penetration < 0.01, res


def test_20kg_box_needs_a_firmer_squeeze():
    res = _lift("box", mass=20.0, squeeze=0.07)
    assert res.min_hold_lift >= 0.2, res
    assert res.hold_slip < 0.05 and res.hold_com_drift < 0.05, res


@pytest.mark.parametrize("name", ["table", "armchair", "high_stool"])
def test_single_carry_furniture_is_lifted_at_default_mass(name):
    res = _lift(name)
    assert res.min_hold_lift >= 0.2, res
    assert res.hold_slip < 0.05, res


@pytest.mark.parametrize("name, mass", [("long_box", 25.0), ("sofa", None)])
def test_two_humanoids_lift_long_objects_at_their_ends(name, mass):
    res = _lift(name, mass=mass, agents=2)
    assert res.min_hold_lift >= 0.2, res
    assert res.hold_slip < 0.05, res
    assert res.tilt_deg < 10.0, res

"""Object library geometry (SPEC §3): dimensions, bounding boxes, handles, user meshes, render."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest
import trimesh

from coohoi_envs.objects import (
    LONG_CATEGORIES, OBJECT_CATEGORIES, ArmchairParams, HighStoolParams, Primitive, SofaParams, TableParams,
    assign_handles, load_mesh_object, make_object, primitives_aabb,
)
from coohoi_envs.rotations import quat_rotate

CATEGORIES = sorted(OBJECT_CATEGORIES)


def _assets(name: str):
    cls = OBJECT_CATEGORIES[name]
    rng = np.random.default_rng(7)
    return [cls().build()] + [cls.sample(rng).build() for _ in range(4)]


@pytest.mark.parametrize("name", CATEGORIES)
def test_defaults_and_draws_lie_in_the_ranges(name):
    cls = OBJECT_CATEGORIES[name]
    ranges = getattr(cls, "RANGES", {})
    for params in [cls()] + [cls.sample(s) for s in range(5)]:
        for field, (lo, hi) in ranges.items():
            assert lo <= getattr(params, field) <= hi, (name, field)
    assert cls.sample(3) == cls.sample(3)  # a seed fixes the draw
    assert cls.sample(3, mass=4.0).mass == 4.0


@pytest.mark.parametrize("name", CATEGORIES)
def test_bbox_matches_primitives_and_visual_mesh(name):
    for asset in _assets(name):
        center, half = primitives_aabb(asset.primitives)
        np.testing.assert_allclose(center, asset.bbox_center, atol=1e-9)  # body frame = bbox centre
        np.testing.assert_allclose(half, asset.half_extents, atol=1e-9)
        lo, hi = asset.visual_mesh().bounds  # trimesh's own geometry, an independent check
        np.testing.assert_allclose(lo, center - half, atol=3e-3)
        np.testing.assert_allclose(hi, center + half, atol=3e-3)
        assert asset.rest_height == pytest.approx(half[2])
        assert asset.mass > 0 and asset.total_volume > 0


@pytest.mark.parametrize("name", CATEGORIES)
def test_handles_inside_bbox_facing_inward_with_stand_points_outside(name):
    for asset in _assets(name):
        expected = 6 if name in LONG_CATEGORIES else 4
        assert len(asset.handles) == expected
        lo, hi = asset.bbox_center - asset.half_extents, asset.bbox_center + asset.half_extents
        for h in asset.handles:
            signs = np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1])).reshape(3, -1).T
            corners = h.center + quat_rotate(np.broadcast_to(h.quat, (8, 4)), signs * h.half_extents)
            assert np.all(corners >= lo - 1e-9) and np.all(corners <= hi + 1e-9), "handle box leaves the bbox"
            fx = quat_rotate(h.quat, np.array([1.0, 0, 0]))
            assert abs(fx[2]) < 1e-9 and np.isclose(np.linalg.norm(fx), 1.0)  # z up
            stand = h.center - fx * (h.half_extents[0] + 0.2)
            outside = np.maximum(lo[:2] - stand[:2], stand[:2] - hi[:2])
            assert np.max(outside) == pytest.approx(0.2, abs=1e-9), "stand point 0.2 m outside the outer face"
            assert np.dot(asset.bbox_center[:2] - stand[:2], fx[:2]) > 0, "handle x points at the object"


def test_grip_bands_follow_the_parts():
    table = TableParams().build()
    top = TableParams().height - TableParams().top_thickness / 2 - table.rest_height
    assert all(h.center[2] == pytest.approx(top) for h in table.handles)  # the tabletop
    stool = HighStoolParams().build()
    assert all(h.half_extents[2] == pytest.approx(HighStoolParams().seat_thickness / 2) for h in stool.handles)
    chair = ArmchairParams().build()
    assert all(np.isclose(h.center[2] + h.half_extents[2] + chair.rest_height, ArmchairParams().arm_height)
               for h in chair.handles)


@pytest.mark.parametrize("name", ["long_box", "sofa"])
def test_long_objects_seat_two_at_the_ends_and_four_at_the_sides(name):
    asset = make_object(name)
    assert assign_handles(asset, 1) is None
    ends = assign_handles(asset, 2)
    xs = [asset.handles[i].center[0] for i in ends]
    assert xs[0] > 0 > xs[1] and abs(xs[0] + xs[1]) < 1e-9
    sides = assign_handles(asset, 4)
    assert len(set(sides)) == 4
    ys = np.array([asset.handles[i].center[1] for i in sides])
    assert (ys > 0).sum() == 2 and (ys < 0).sum() == 2  # two per long side
    pts = np.array([asset.handles[i].center[:2] for i in sides])
    assert min(np.linalg.norm(a - b) for i, a in enumerate(pts) for b in pts[i + 1:]) >= 0.2  # distinct
    assert assign_handles(make_object("box"), 4) == (0, 1, 2, 3)


@pytest.mark.parametrize("cls, field, value", [
    (TableParams, "leg_inset", 0.3), (TableParams, "height", -1.0), (HighStoolParams, "height", 0.3),
    (ArmchairParams, "arm_width", 0.3), (ArmchairParams, "back_height", 0.5), (SofaParams, "length", 1.0),
    (TableParams, "mass", float("nan")),
])
def test_bad_dimensions_name_the_field(cls, field, value):
    with pytest.raises(ValueError, match=field):
        cls(**{field: value})
    with pytest.raises(ValueError, match="unknown field"):
        cls.sample(0, legs=3)


def test_rotated_primitive_aabb_is_exact():
    q = np.zeros(4)
    mujoco.mju_euler2Quat(q, np.array([0.3, -0.7, 1.1]), "xyz")
    for prim in (Primitive("box", (0.1, 0.2, 0.3), (0.1, 0, 0), tuple(q)),
                 Primitive("capsule", (0.05, 0.2), (0, 0.2, 0), tuple(q)),
                 Primitive("cylinder", (0.1, 0.15), (0, 0, 0.3), tuple(q))):
        c, h = primitives_aabb([prim])
        fine = prim.trimesh()
        np.testing.assert_allclose(fine.bounds, [c - h, c + h], atol=2e-3)


# ---- user meshes ----------------------------------------------------------------------------

def _write(tmp_path, mesh: trimesh.Trimesh, suffix: str):
    path = tmp_path / f"m{suffix}"
    mesh.export(path)
    return path


@pytest.mark.parametrize("suffix", [".obj", ".stl", ".ply", ".glb"])
def test_mesh_formats_load_with_bbox_and_handles(tmp_path, suffix):
    box = trimesh.creation.box(extents=(0.4, 0.3, 0.5))
    if suffix == ".glb":  # glTF is y-up: the 0.5 m height goes along y in the file
        box.apply_transform(trimesh.transformations.rotation_matrix(-np.pi / 2, [1, 0, 0]))
    asset = load_mesh_object(_write(tmp_path, box, suffix), mass=6.0)
    np.testing.assert_allclose(2 * asset.half_extents, (0.4, 0.3, 0.5), atol=1e-6)
    assert len(asset.handles) == 4 and asset.mass == 6.0 and asset.primitives[0].type == "mesh"
    spec = mujoco.MjSpec()
    body = spec.worldbody.add_body(name="object", pos=[0, 0, asset.rest_height])
    body.add_freejoint()
    with pytest.raises(ValueError, match="spec"):
        asset.add_to_body(body)
    asset.add_to_body(body, spec=spec)
    m = spec.compile()
    assert m.body_mass[1] == pytest.approx(6.0)


def test_mesh_units_up_axis_and_long_objects(tmp_path):
    box = trimesh.creation.box(extents=(300.0, 1500.0, 400.0))  # millimetres, long along y
    asset = load_mesh_object(_write(tmp_path, box, ".stl"), mass=20.0, units="mm")
    np.testing.assert_allclose(2 * asset.half_extents, (1.5, 0.3, 0.4), atol=1e-6)  # turned along x
    assert len(asset.handles) == 6 and assign_handles(asset, 2) == (0, 1)
    tall = load_mesh_object(_write(tmp_path, trimesh.creation.box(extents=(0.2, 0.6, 0.3)), ".ply"), 3.0,
                            up_axis="y", long=False)
    np.testing.assert_allclose(2 * tall.half_extents, (0.2, 0.3, 0.6), atol=1e-6)


def test_bad_mesh_files_fail_fast(tmp_path):
    (tmp_path / "empty.obj").write_bytes(b"")
    (tmp_path / "junk.obj").write_text("this is not a mesh\n" * 20)
    (tmp_path / "junk.stl").write_bytes(b"\x00" * 80 + (10**8).to_bytes(4, "little") + b"\x00" * 100)
    (tmp_path / "notes.txt").write_text("v 0 0 0\n")
    big = _write(tmp_path, trimesh.creation.icosphere(subdivisions=3), ".obj")
    cases = [
        (tmp_path / "empty.obj", {}, "empty"), (tmp_path / "junk.obj", {}, "path="),
        (tmp_path / "junk.stl", {}, "faces exceeds"), (tmp_path / "notes.txt", {}, "suffix"),
        (tmp_path / "missing.glb", {}, "no such file"), (big, {"max_faces": 100}, "max_faces"),
        (big, {"max_bytes": 1000}, "max_bytes"), (big, {"scale": 1000.0}, "max_extent"),
        (big, {"up_axis": "w"}, "up_axis"), (big, {"units": "furlong-ish"}, "units"),
    ]
    for path, kw, match in cases:
        with pytest.raises(ValueError, match=match):
            load_mesh_object(path, mass=kw.pop("mass", 5.0), **kw)
    with pytest.raises(ValueError, match="mass"):
        load_mesh_object(big, mass=0.0)


def test_contact_sheet_and_cli(tmp_path):
    from coohoi_envs.cli import build_parser
    from coohoi_envs.objects.render import render_contact_sheet

    out = render_contact_sheet(tmp_path / "sheet.png", draws=1, size=(1.5, 1.5), dpi=60)
    assert out.stat().st_size > 5000
    args = build_parser().parse_args(["render", "objects", "--out", str(tmp_path / "x.png"), "--draws", "2"])
    assert args.draws == 2 and callable(args.func)


def test_frozen_params():
    with pytest.raises(dataclasses.FrozenInstanceError):
        TableParams().height = 1.0

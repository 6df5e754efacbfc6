"""Carried objects: geometry, bounding box and handles (SPEC §3).

An ``ObjectAsset`` is a rigid body made of collision primitives. Its bounding box comes from the
primitives (``primitives_aabb``) and its handles from the bounding box, never typed in. The
batched core scales an asset uniformly per world (``size_scale``) and sets its mass per world,
so one compiled model serves a whole batch.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping, Optional, Sequence

import mujoco
import numpy as np
import trimesh

from ..rotations import quat_from_yaw

OBJECT_FRICTION = (5.0, 0.03, 0.0001)  # SPEC §1: sliding friction ≥ 2 on hands and object, 5 for margin
PRIMITIVE_TYPES = ("box", "capsule", "cylinder", "sphere", "mesh")


@dataclass(frozen=True)
class Handle:
    """One place an agent carries from.

    ``center`` is the handle box centre (the held point) in the object frame; ``half_extents``
    are along the handle frame's axes; ``quat`` (wxyz) is the handle frame in the object frame:
    x from the stand point towards the object, z up.
    """

    center: np.ndarray
    half_extents: np.ndarray
    quat: np.ndarray
    grip_points: Optional[np.ndarray] = None  # (2, 3) left, right, object frame; None: face grip

    def __post_init__(self) -> None:
        if self.grip_points is None:
            object.__setattr__(self, "grip_points", face_grip_points(self.center, self.half_extents, self.quat))
        g = np.asarray(self.grip_points, dtype=np.float64)
        if g.shape != (2, 3) or not np.all(np.isfinite(g)):
            raise ValueError(f"Handle.grip_points must be a finite (2, 3) array (left, right), got {self.grip_points!r}")
        object.__setattr__(self, "grip_points", g)


def _handle_axes(quat: np.ndarray) -> np.ndarray:
    mat = np.zeros(9)
    mujoco.mju_quat2Mat(mat, np.asarray(quat, dtype=np.float64))
    return mat.reshape(3, 3)  # columns: the handle frame's x, y, z axes in the object frame


def face_grip_points(center: np.ndarray, half_extents: np.ndarray, quat: np.ndarray) -> np.ndarray:
    """Grip points of a face or end handle (SPEC §5): the centres of the handle box's two side
    faces, h ± e_y y_h, left (+y_h, the agent's left as it faces the object) first — a squeeze
    across the object."""
    y = _handle_axes(quat)[:, 1]
    h, e = np.asarray(center, dtype=np.float64), float(half_extents[1])
    return np.stack((h + e * y, h - e * y))


def side_grip_points(center: np.ndarray, half_extents: np.ndarray, quat: np.ndarray) -> np.ndarray:
    """Grip points of a long object's side handle (SPEC §5): two points on the handle box's outer
    face, ±½ e_y from its centre at h's height, left first (paired agents on opposite sides
    squeeze across the object between them)."""
    R = _handle_axes(quat)
    h, e = np.asarray(center, dtype=np.float64), np.asarray(half_extents, dtype=np.float64)
    outer = h - e[0] * R[:, 0]
    return np.stack((outer + 0.5 * e[1] * R[:, 1], outer - 0.5 * e[1] * R[:, 1]))


@dataclass(frozen=True, eq=False)
class Primitive:
    """A collision primitive of an object, in the object frame (MuJoCo geom semantics).

    ``type="mesh"`` carries ``vertices`` (V, 3) and ``faces`` (F, 3) in the primitive's frame;
    MuJoCo collides with their convex hull. ``part`` names the piece (leg, seat, ...) for humans.
    """

    type: str  # "box" | "capsule" | "cylinder" | "sphere" | "mesh"
    size: tuple[float, ...]
    pos: tuple[float, float, float] = (0.0, 0.0, 0.0)
    quat: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)
    vertices: Optional[np.ndarray] = None
    faces: Optional[np.ndarray] = None
    part: str = ""

    def __post_init__(self) -> None:
        if self.type not in PRIMITIVE_TYPES:
            raise ValueError(f"Primitive.type={self.type!r} is not one of {PRIMITIVE_TYPES}")
        if self.type == "mesh":
            if self.vertices is None or self.faces is None or len(self.vertices) < 4 or len(self.faces) < 4:
                raise ValueError("Primitive.type='mesh' needs vertices (>= 4) and faces (>= 4)")
        elif any(not (np.isfinite(s) and s > 0) for s in self.size):
            raise ValueError(f"Primitive.size={self.size!r} must be finite and > 0 ({self.part or self.type})")

    def rotation(self) -> np.ndarray:
        mat = np.zeros(9)
        mujoco.mju_quat2Mat(mat, np.asarray(self.quat, dtype=np.float64))
        return mat.reshape(3, 3)

    def trimesh(self) -> trimesh.Trimesh:
        """This primitive as a triangle mesh in the object frame (for visuals and checks)."""
        s = self.size
        if self.type == "box":
            m = trimesh.creation.box(extents=2.0 * np.asarray(s[:3]))
        elif self.type == "sphere":
            m = trimesh.creation.icosphere(subdivisions=2, radius=s[0])
        elif self.type == "capsule":
            m = trimesh.creation.capsule(height=2.0 * s[1], radius=s[0], count=[24, 24])
        elif self.type == "cylinder":
            m = trimesh.creation.cylinder(radius=s[0], height=2.0 * s[1], sections=32)
        else:
            m = trimesh.Trimesh(vertices=np.asarray(self.vertices), faces=np.asarray(self.faces), process=False)
        tf = np.eye(4)
        tf[:3, :3] = self.rotation()
        tf[:3, 3] = self.pos
        return m.apply_transform(tf)


def primitive_volume(p: Primitive) -> float:
    s = p.size
    if p.type == "box":
        return 8.0 * s[0] * s[1] * s[2]
    if p.type == "sphere":
        return 4.0 / 3.0 * np.pi * s[0] ** 3
    if p.type == "cylinder":
        return np.pi * s[0] ** 2 * 2.0 * s[1]
    if p.type == "capsule":
        return np.pi * s[0] ** 2 * 2.0 * s[1] + 4.0 / 3.0 * np.pi * s[0] ** 3
    # MuJoCo collides with (and, here, weighs) the hull of a mesh
    return float(trimesh.Trimesh(vertices=np.asarray(p.vertices), faces=np.asarray(p.faces)).convex_hull.volume)


_volume = primitive_volume  # old private name


def primitive_aabb(p: Primitive) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) corners of one primitive's axis-aligned box in the object frame (exact)."""
    R = p.rotation()
    c = np.asarray(p.pos, dtype=np.float64)
    s = p.size
    if p.type == "box":
        half = np.abs(R) @ np.asarray(s[:3], dtype=np.float64)
    elif p.type == "sphere":
        half = np.full(3, s[0])
    elif p.type == "capsule":  # segment along local z, swept sphere
        half = np.abs(R[:, 2]) * s[1] + s[0]
    elif p.type == "cylinder":  # segment along local z, swept disc ⟂ z
        axis = R[:, 2]
        half = np.abs(axis) * s[1] + s[0] * np.sqrt(np.clip(1.0 - axis**2, 0.0, 1.0))
    else:
        v = np.asarray(p.vertices, dtype=np.float64) @ R.T + c
        return v.min(axis=0), v.max(axis=0)
    return c - half, c + half


def primitives_aabb(prims: Sequence[Primitive]) -> tuple[np.ndarray, np.ndarray]:
    """(center, half_extents) of the axis-aligned box around all primitives."""
    if not prims:
        raise ValueError("primitives must not be empty")
    lo, hi = zip(*(primitive_aabb(p) for p in prims))
    lo, hi = np.min(lo, axis=0), np.max(hi, axis=0)
    return 0.5 * (lo + hi), 0.5 * (hi - lo)


def translate(prims: Sequence[Primitive], offset: np.ndarray) -> tuple[Primitive, ...]:
    """The primitives moved by ``offset`` (object frame)."""
    out = []
    for p in prims:
        pos = tuple(float(x) for x in np.asarray(p.pos) + offset)
        out.append(Primitive(p.type, p.size, pos, p.quat, p.vertices, p.faces, p.part))
    return tuple(out)


@dataclass(frozen=True, eq=False)
class ObjectAsset:
    """A carriable object: primitives, bounding box, mass and handles (all at scale 1).

    ``assignments`` maps an agent count to the handle index of each agent; a count that is not
    listed seats agents on handles 0..n-1 (see ``assign_handles``). ``visual`` is an optional
    display mesh (user meshes keep their original surface here; the collision is their hull).
    """

    name: str
    primitives: tuple[Primitive, ...]
    half_extents: np.ndarray  # axis-aligned bounding box half-extents in the body frame
    mass: float
    handles: tuple[Handle, ...]
    bbox_center: np.ndarray = field(default_factory=lambda: np.zeros(3))
    rgba: tuple[float, float, float, float] = (0.72, 0.52, 0.32, 1.0)
    assignments: Mapping[int, tuple[int, ...]] = field(default_factory=dict)
    visual: Any = None  # trimesh.Trimesh or None

    @property
    def rest_height(self) -> float:
        """Height of the body origin when the object rests upright on the floor."""
        return float(self.half_extents[2] - self.bbox_center[2])

    @property
    def total_volume(self) -> float:
        return float(sum(primitive_volume(p) for p in self.primitives))

    def visual_mesh(self) -> trimesh.Trimesh:
        """One triangle mesh of the object in its body frame (the primitives, or ``visual``)."""
        if self.visual is not None:
            return self.visual.copy()
        return trimesh.util.concatenate([p.trimesh() for p in self.primitives])

    def add_to_body(
        self, body: mujoco.MjsBody, prefix: str = "object", collide: bool = True, spec: mujoco.MjSpec | None = None
    ) -> None:
        """Add this object's primitives as geoms of ``body`` (visual only when not ``collide``).

        Mesh primitives need ``spec`` (the MjSpec that owns ``body``) to register their mesh.
        Each collision geom gets the mass share of its volume, so inertia comes from the parts.
        """
        if spec is None and any(p.type == "mesh" for p in self.primitives):
            raise ValueError(f"object {self.name!r} has mesh primitives: add_to_body needs spec=<its MjSpec>")
        total = self.total_volume
        for i, prim in enumerate(self.primitives):
            g = body.add_geom()
            g.name = f"{prefix}_{i}"
            g.type = getattr(mujoco.mjtGeom, f"mjGEOM_{prim.type.upper()}")
            if prim.type == "mesh":
                mesh = spec.add_mesh(name=f"{prefix}_{i}_mesh")
                mesh.uservert = np.asarray(prim.vertices, dtype=np.float32).ravel().tolist()
                mesh.userface = np.asarray(prim.faces, dtype=np.int32).ravel().tolist()
                g.meshname = mesh.name
            else:
                size = np.zeros(3)
                size[: len(prim.size)] = prim.size
                g.size = size
            g.pos = prim.pos
            g.quat = prim.quat
            g.rgba = self.rgba
            if collide:
                g.friction = OBJECT_FRICTION
                g.condim = 4
                g.mass = self.mass * primitive_volume(prim) / total
            else:
                g.contype = 0
                g.conaffinity = 0
                g.group = 2
                g.mass = 0.0
                g.density = 0.0


def face_handles(
    half_extents: np.ndarray, center: np.ndarray | None = None, z_band: tuple[float, float] | None = None
) -> tuple[Handle, ...]:
    """Four handles, one per vertical face (+x, +y, -x, -y outward normals).

    Each handle box is the slab at that face whose depth is the face's width (capped at the
    object's depth): the whole object for a cube, the end slice for a long object. ``z_band``
    (object frame, low/high) restricts the handle boxes to the height one grips at (a tabletop,
    a seat); by default they span the full height.
    """
    center = np.zeros(3) if center is None else np.asarray(center, dtype=np.float64)
    e = np.asarray(half_extents, dtype=np.float64)
    zc, zh = _band(center, e, z_band)
    handles = []
    for k, yaw in enumerate((np.pi, -0.5 * np.pi, 0.0, 0.5 * np.pi)):
        # outward normal of face k is +x, +y, -x, -y; the handle x axis points inward
        axis = k % 2  # 0: x faces, 1: y faces
        sign = 1.0 if k < 2 else -1.0
        depth_half = e[axis]
        width_half = e[1 - axis]
        slab_half = min(depth_half, width_half)
        c = center.copy()
        c[axis] += sign * (depth_half - slab_half)
        c[2] = zc
        handles.append(
            Handle(center=c, half_extents=np.array([slab_half, width_half, zh]), quat=quat_from_yaw(np.array(yaw)))
        )
    return tuple(handles)


def end_handles(
    half_extents: np.ndarray, center: np.ndarray | None = None, z_band: tuple[float, float] | None = None
) -> tuple[Handle, ...]:
    """The two end handles of an object long along x: the +x end and the -x end."""
    hs = face_handles(half_extents, center, z_band)
    return (hs[0], hs[2])


def side_handles(
    half_extents: np.ndarray,
    center: np.ndarray | None = None,
    z_band: tuple[float, float] | None = None,
    per_side: int = 2,
) -> tuple[Handle, ...]:
    """``per_side`` handles on each long side (+y then -y) of an object long along x.

    The side is cut into ``per_side`` equal slices along x; each handle box is one slice times
    the near half of the width, so agents facing each other across the object hold distinct
    points. Order: +y side from +x to -x, then -y side from +x to -x.
    """
    center = np.zeros(3) if center is None else np.asarray(center, dtype=np.float64)
    e = np.asarray(half_extents, dtype=np.float64)
    zc, zh = _band(center, e, z_band)
    slice_half = e[0] / per_side
    xs = center[0] + e[0] - slice_half * (2 * np.arange(per_side) + 1)
    handles = []
    for sign, yaw in ((1.0, -0.5 * np.pi), (-1.0, 0.5 * np.pi)):
        for x in xs:
            c = np.array([x, center[1] + sign * 0.5 * e[1], zc])
            half, quat = np.array([0.5 * e[1], slice_half, zh]), quat_from_yaw(np.array(yaw))
            handles.append(Handle(center=c, half_extents=half, quat=quat, grip_points=side_grip_points(c, half, quat)))
    return tuple(handles)


def long_handles(
    half_extents: np.ndarray, center: np.ndarray | None = None, z_band: tuple[float, float] | None = None
) -> tuple[tuple[Handle, ...], dict[int, tuple[int, ...]]]:
    """Handles of a long object (x longest) and their agent assignment.

    Handles 0, 1 are the +x and -x ends (2 agents); 2..5 are two per long side (4 agents).
    """
    handles = end_handles(half_extents, center, z_band) + side_handles(half_extents, center, z_band, per_side=2)
    return handles, {2: (0, 1), 4: (2, 3, 4, 5)}


def _band(center: np.ndarray, e: np.ndarray, z_band: tuple[float, float] | None) -> tuple[float, float]:
    if z_band is None:
        return float(center[2]), float(e[2])
    lo, hi = max(z_band[0], center[2] - e[2]), min(z_band[1], center[2] + e[2])
    if not hi > lo:
        raise ValueError(f"z_band={z_band} does not overlap the bounding box z range")
    return 0.5 * (lo + hi), 0.5 * (hi - lo)


def make_asset(
    name: str,
    prims: Sequence[Primitive],
    mass: float,
    *,
    long: bool = False,
    grip_parts: Sequence[str] = (),
    grip_band: tuple[float, float] | None = None,
    rgba: tuple[float, float, float, float] = (0.72, 0.52, 0.32, 1.0),
    visual: Any = None,
) -> ObjectAsset:
    """An asset whose body frame is its bounding-box centre, handles derived from the parts.

    ``grip_parts`` names the parts whose height band the handle boxes span (the places a
    squeeze holds: a tabletop, a seat, the arms); empty means the full height. ``grip_band``
    (low, high) instead gives that band as fractions of the bounding box's height (0 its bottom,
    1 its top). ``long`` gives end + side handles (``long_handles``), otherwise four face handles.
    """
    if not (np.isfinite(mass) and mass > 0):
        raise ValueError(f"{name}: mass={mass!r} must be finite and > 0")
    center, half = primitives_aabb(prims)
    prims = translate(prims, -center)
    z_band = None
    if grip_parts and grip_band is not None:
        raise ValueError(f"{name}: give grip_parts or grip_band, not both")
    if grip_band is not None:
        lo, hi = grip_band
        if not 0 <= lo < hi <= 1:
            raise ValueError(f"{name}: grip_band={grip_band!r} must be fractions of the height with 0 <= low < high <= 1")
        z_band = (-half[2] + 2 * half[2] * lo, -half[2] + 2 * half[2] * hi)
    if grip_parts:
        grip = [p for p in prims if p.part in grip_parts]
        if not grip:
            raise ValueError(f"{name}: no primitive has a part in grip_parts={tuple(grip_parts)}")
        gc, gh = primitives_aabb(grip)
        z_band = (gc[2] - gh[2], gc[2] + gh[2])
    if visual is not None:
        visual = visual.copy().apply_translation(-center)
    if long:
        handles, assignments = long_handles(half, None, z_band)
    else:
        handles, assignments = face_handles(half, None, z_band), {}
    return ObjectAsset(name=name, primitives=tuple(prims), half_extents=half, mass=float(mass), handles=handles,
                       rgba=rgba, assignments=assignments, visual=visual)


def assign_handles(asset: ObjectAsset, num_agents: int) -> tuple[int, ...] | None:
    """Handle indices for ``num_agents`` agents, or None if any handle may serve (single agent)."""
    n = len(asset.handles)
    if num_agents == 1:
        return None
    if num_agents in asset.assignments:
        return tuple(asset.assignments[num_agents])
    if num_agents > n:
        raise ValueError(f"object {asset.name!r} has {n} handles, cannot seat num_agents={num_agents}")
    return tuple(range(num_agents))


def box_part(lo: Sequence[float], hi: Sequence[float], part: str) -> Primitive:
    """An axis-aligned box primitive spanning corners ``lo``..``hi``."""
    lo, hi = np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64)
    return Primitive("box", tuple(0.5 * (hi - lo)), tuple(0.5 * (hi + lo)), part=part)


def capsule_between(p0: Sequence[float], p1: Sequence[float], radius: float, part: str) -> Primitive:
    """A capsule whose segment runs from ``p0`` to ``p1`` (the MJCF ``fromto`` of a capsule)."""
    p0, p1 = np.asarray(p0, dtype=np.float64), np.asarray(p1, dtype=np.float64)
    axis = p1 - p0
    length = float(np.linalg.norm(axis))
    quat = np.zeros(4)
    mujoco.mju_quatZ2Vec(quat, axis / length)
    return Primitive("capsule", (radius, 0.5 * length), tuple(0.5 * (p0 + p1)), tuple(quat), part=part)

"""Per-world object parameters in one ``mujoco.batch.Batch``: each world's variant, scale and mass,
and the model constants MuJoCo derives from them.

Writing an object's mass and geometry changes constants that ``mj_setConst`` derives (inverse
weights for constraint regularisation, the mass matrix diagonal at ``qpos0``, the body's bounding
volumes for the collision midphase). Calling it per reset cost ≈ half of the per-reset MuJoCo work
(docs/benchmarks.md, issue 15). The object is a free body of its own kinematic tree, so those
constants follow from mass ``m`` and uniform scale ``s`` by fixed laws: MuJoCo computes them once
per variant at ``m = s = 1`` (``Batch.set_const`` itself), and each reset writes

    translational terms:  inverse weights / m,      mass-matrix diagonal · m
    rotational terms:     inverse weights / (m s²), mass-matrix diagonal · m s²,  dof length · s
    bounding volumes · s,  subtree mass = m (the world's: the rest of the scene + m)

``tests/test_object_world_params.py`` holds every derived field to ``set_const``'s own values. A
scene the laws do not cover (the object body with children, armature on its joint, a light that
follows a centre of mass the object moves) falls back to ``set_const`` per reset.
"""

from __future__ import annotations

from collections import namedtuple
from typing import Optional

import mujoco
import mujoco.batch
import numpy as np
from numba import njit

from ..kernel_args import check_kernel_parameters
from .pool import GEOM_FIELDS, ObjectPool

UNSCALED_GEOM_FIELDS = ("geom_quat",)  # per-world geometry fields that a uniform scale leaves alone
# mj_setConst outputs the object's mass and scale change (the others stay the compiled model's)
DERIVED_FIELDS = ("body_subtreemass", "body_invweight0", "dof_invweight0", "dof_M0", "dof_length", "bvh_aabb")
# camera/light modes whose constants read a subtree's centre of mass: of their own body, of their target
_COM_MODES = (int(mujoco.mjtCamLight.mjCAMLIGHT_TRACKCOM), int(mujoco.mjtCamLight.mjCAMLIGHT_TARGETBODYCOM))
BODY_FIELDS = ("body_mass", "body_inertia", "body_ipos", "body_iquat")  # the object body's, per world

# The compiled writer's inputs, in three named bundles unpacked in field order (checked on import,
# as fused_terms' kernel): a reset of one or two worlds was ≈ 20 numpy fancy-index writes here,
# ≈ 0.16 ms of each random-action env step on 64 worlds (docs/benchmarks.md, issue 15).
Layout = namedtuple("Layout", "geoms body dofs nodes geom_scaled")
"""Where the object sits in the model: its geoms then the target marker's (2G,), body, free-joint
dofs (6,), bounding-volume nodes, and which GEOM_FIELDS scale with the object."""
PoolRows = namedtuple("PoolRows", "geom inertia_per_kg ipos iquat subtree_rest invweight dof_invweight M0 length "
                                  "bvh")
"""Per variant (K, ...): GEOM_FIELDS as (K, G, C) arrays, inertia per kg, centre of mass and axes,
and the derived constants' bases at m = s = 1 (``_measure_bases``; M0 and length: the free joint's
dof_M0 and dof_length)."""
WorldFields = namedtuple("WorldFields", "geom_fields " + " ".join(BODY_FIELDS) + " " + " ".join(DERIVED_FIELDS))
"""The batch's per-world model fields (B, ...) the writer fills: GEOM_FIELDS as (B, ngeom, C)."""


def scaling_laws_apply(model: mujoco.MjModel, body: int) -> Optional[str]:
    """``None`` when ``body``'s derived constants follow the scaling laws, else why not."""
    if model.body_jntnum[body] != 1 or model.jnt_type[model.body_jntadr[body]] != mujoco.mjtJoint.mjJNT_FREE:
        return "the object body is not a single free joint's"
    if np.any(model.body_parentid[np.arange(1, model.nbody)] == body):
        return "the object body has child bodies"
    dof = model.jnt_dofadr[model.body_jntadr[body]]
    if np.any(model.dof_armature[dof:dof + 6] != 0):
        return "the object's joint has armature"
    # a camera or light that follows the centre of mass of a subtree holding the object (the world's
    # or the object's) has constants (cam_poscom0, light_poscom0) the object moves
    moved = (0, body)
    for kind, mode, own, target in (("camera", model.cam_mode, model.cam_bodyid, model.cam_targetbodyid),
                                    ("light", model.light_mode, model.light_bodyid, model.light_targetbodyid)):
        for mo, ow, ta in zip(mode, own, target):
            if (mo == _COM_MODES[0] and ow in moved) or (mo == _COM_MODES[1] and ta in moved):
                return f"a {kind} follows the centre of mass of a subtree holding the object"
    return None


class ObjectWorldParams:
    """Writes each world's object variant, scale and mass (and the target marker's geometry, which
    mirrors the object's) as per-world model fields, with the constants derived from them."""

    def __init__(self, batch: mujoco.batch.Batch, model: mujoco.MjModel, pool: ObjectPool, body: int,
                 geoms: np.ndarray) -> None:
        self.batch, self.pool, self.body, self.geoms = batch, pool, int(body), np.asarray(geoms)
        self._geom = {f: batch.expand(f) for f in GEOM_FIELDS}
        self._body = {f: batch.expand(f) for f in BODY_FIELDS}
        self.fallback = scaling_laws_apply(model, self.body)  # why set_const runs per reset, or None
        dof = int(model.jnt_dofadr[model.body_jntadr[self.body]])
        self._dofs = np.arange(dof, dof + 6)
        adr, num = int(model.body_bvhadr[self.body]), int(model.body_bvhnum[self.body])
        self._nodes = np.arange(adr, adr + max(num, 0)) if adr >= 0 else np.zeros(0, dtype=np.int64)
        self._layout = Layout(geoms=self.geoms.astype(np.int64), body=self.body, dofs=self._dofs.astype(np.int64),
                              nodes=self._nodes.astype(np.int64),
                              geom_scaled=np.array([f not in UNSCALED_GEOM_FIELDS for f in GEOM_FIELDS]))
        # the kernel takes every geometry field as (worlds or variants, geoms, components)
        geom_src = tuple(_three_d(pool.geom[f]) for f in GEOM_FIELDS)
        geom_dst = tuple(_three_d(self._geom[f]) for f in GEOM_FIELDS)
        # before the bases are measured (and with the set_const fallback) the derived fields are
        # neither read nor written: zero-sized stand-ins keep the kernel's types
        self._src = PoolRows(geom=geom_src, inertia_per_kg=pool.inertia_per_kg, ipos=pool.ipos, iquat=pool.iquat,
                             subtree_rest=np.zeros(0), invweight=np.zeros((0, 2)), dof_invweight=np.zeros((0, 6)),
                             M0=np.zeros((0, 6)), length=np.zeros((0, 6)), bvh=np.zeros((0, 0, 6)))
        self._dst = WorldFields(geom_fields=geom_dst, **self._body, body_subtreemass=np.zeros((0, 0)),
                                body_invweight0=np.zeros((0, 0, 2)), dof_invweight0=np.zeros((0, 0)),
                                dof_M0=np.zeros((0, 0)), dof_length=np.zeros((0, 0)), bvh_aabb=np.zeros((0, 0, 6)))
        if self.fallback is None:
            self._derived = {f: batch.expand(f) for f in DERIVED_FIELDS}
            self._base = self._measure_bases()
            self._src = self._src._replace(**self._base)
            self._dst = self._dst._replace(**{f: self._derived[f] for f in DERIVED_FIELDS})

    def _write_primary(self, ids: np.ndarray, variant: np.ndarray, scale: np.ndarray, mass: np.ndarray) -> None:
        """The variant's geometry and inertia at ``scale`` and ``mass``, without the derived constants."""
        _write_worlds(ids, variant, scale, mass, False, *self._layout, *self._src, *self._dst)

    def _measure_bases(self) -> dict[str, np.ndarray]:
        """Each variant's derived constants at m = s = 1, computed by MuJoCo in world 0 (which the
        first reset then overwrites), keyed by their ``PoolRows`` fields."""
        w = np.zeros(1, dtype=np.int64)
        one = np.ones(1)
        rows: dict[str, list] = {k: [] for k in ("subtree_rest", "invweight", "dof_invweight", "M0", "length", "bvh")}
        for v in range(self.pool.size):
            self._write_primary(w, np.full(1, v), one, one)
            self.batch.set_const(w)
            d = {f: self._derived[f][0] for f in DERIVED_FIELDS}
            rows["subtree_rest"].append(d["body_subtreemass"][0] - d["body_subtreemass"][self.body])
            rows["invweight"].append(d["body_invweight0"][self.body].copy())
            rows["dof_invweight"].append(d["dof_invweight0"][self._dofs].copy())
            rows["M0"].append(d["dof_M0"][self._dofs].copy())
            rows["length"].append(d["dof_length"][self._dofs].copy())
            rows["bvh"].append(d["bvh_aabb"][self._nodes].copy())
        return {k: np.array(v) for k, v in rows.items()}

    def restore_needs_set_const(self, stored_fields) -> bool:
        """Whether a snapshot of per-world model fields (``stored_fields``: their names) must be
        followed by ``set_const``: not when it holds the derived constants themselves, which
        restore bit for bit (``set_const`` recomputes them to the last bit otherwise, and a resumed
        run would drift from the one it continues)."""
        return self.fallback is not None or not set(DERIVED_FIELDS) <= set(stored_fields)

    def write(self, ids: np.ndarray, variant: np.ndarray, scale: np.ndarray, mass: np.ndarray) -> None:
        """Worlds ``ids`` get object ``variant`` (n,) at ``scale`` (n,) and ``mass`` (n,) kg."""
        derived = self.fallback is None
        _write_worlds(ids, variant, scale, mass, derived, *self._layout, *self._src, *self._dst)
        if not derived:
            self.batch.set_const(ids)


def _three_d(a: np.ndarray) -> np.ndarray:
    """A (n, G) or (n, G, C) array as an (n, G, C) view (writes go through)."""
    return a.reshape(a.shape[0], a.shape[1], -1)


@njit(cache=True)
def _write_worlds(ids, variant, scale, mass, derived,
                  geoms, body, dofs, nodes, geom_scaled,
                  geom, inertia_per_kg, ipos, iquat, subtree_rest, invweight, dof_invweight, M0, length, bvh,
                  geom_fields, body_mass, body_inertia, body_ipos, body_iquat,
                  body_subtreemass, body_invweight0, dof_invweight0, dof_M0, dof_length, bvh_aabb):
    """``ObjectWorldParams.write`` compiled: each world's object and target-marker geometry, inertia
    and (``derived``) the constants by the scaling laws of the module docstring, each product and
    quotient in the order the numpy version took (bit for bit the same)."""
    for i in range(ids.size):
        w, v, s, m = ids[i], variant[i], scale[i], mass[i]
        ms2 = m * (s * s)
        for f in range(len(geom)):
            src, dst = geom[f], geom_fields[f]
            G = src.shape[1]
            for g in range(G):
                for c in range(src.shape[2]):
                    x = src[v, g, c] * s if geom_scaled[f] else src[v, g, c]
                    dst[w, geoms[g], c] = x  # the object
                    dst[w, geoms[G + g], c] = x  # the target marker, its mirror
        body_mass[w, body] = m
        for c in range(3):
            body_inertia[w, body, c] = inertia_per_kg[v, c] * ms2
            body_ipos[w, body, c] = ipos[v, c] * s
        for c in range(4):
            body_iquat[w, body, c] = iquat[v, c]
        if not derived:
            continue
        body_subtreemass[w, body] = m
        body_subtreemass[w, 0] = subtree_rest[v] + m
        body_invweight0[w, body, 0] = invweight[v, 0] / m
        body_invweight0[w, body, 1] = invweight[v, 1] / ms2
        for k in range(6):  # free joint: 3 translational dofs, then 3 rotational
            mk = m if k < 3 else ms2
            dof_invweight0[w, dofs[k]] = dof_invweight[v, k] / mk
            dof_M0[w, dofs[k]] = M0[v, k] * mk
            dof_length[w, dofs[k]] = length[v, k] if k < 3 else length[v, k] * s
        for n in range(nodes.size):
            for c in range(6):
                bvh_aabb[w, nodes[n], c] = bvh[v, n, c] * s


def _check_writer_arguments() -> None:
    """The writer's parameters must be the bundles' fields in order: a wrong order cannot pass."""
    check_kernel_parameters(_write_worlds, ("ids", "variant", "scale", "mass", "derived"), (Layout, PoolRows, WorldFields))


_check_writer_arguments()


__all__ = ["DERIVED_FIELDS", "ObjectWorldParams", "UNSCALED_GEOM_FIELDS", "scaling_laws_apply"]

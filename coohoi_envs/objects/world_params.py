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

from typing import Optional

import mujoco
import mujoco.batch
import numpy as np

from .pool import GEOM_FIELDS, ObjectPool

UNSCALED_GEOM_FIELDS = ("geom_quat",)  # per-world geometry fields that a uniform scale leaves alone
# mj_setConst outputs the object's mass and scale change (the others stay the compiled model's)
DERIVED_FIELDS = ("body_subtreemass", "body_invweight0", "dof_invweight0", "dof_M0", "dof_length", "bvh_aabb")
# camera/light modes whose constants read a subtree's centre of mass: of their own body, of their target
_COM_MODES = (int(mujoco.mjtCamLight.mjCAMLIGHT_TRACKCOM), int(mujoco.mjtCamLight.mjCAMLIGHT_TARGETBODYCOM))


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
        self._body = {f: batch.expand(f) for f in ("body_mass", "body_inertia", "body_ipos", "body_iquat")}
        self.fallback = scaling_laws_apply(model, self.body)  # why set_const runs per reset, or None
        dof = int(model.jnt_dofadr[model.body_jntadr[self.body]])
        self._dofs = np.arange(dof, dof + 6)
        adr, num = int(model.body_bvhadr[self.body]), int(model.body_bvhnum[self.body])
        self._nodes = np.arange(adr, adr + max(num, 0)) if adr >= 0 else np.zeros(0, dtype=np.int64)
        if self.fallback is None:
            self._derived = {f: batch.expand(f) for f in DERIVED_FIELDS}
            self._base = self._measure_bases()

    def _write_primary(self, ids: np.ndarray, variant: np.ndarray, scale: np.ndarray, mass: np.ndarray) -> None:
        pool, g, b = self.pool, self.geoms, self.body
        for f in GEOM_FIELDS:
            base = pool.geom[f][variant]  # (n, G, ...)
            if f not in UNSCALED_GEOM_FIELDS:
                base = base * scale.reshape((-1,) + (1,) * (base.ndim - 1))
            self._geom[f][ids[:, None], g] = np.concatenate((base, base), axis=1)  # object, target marker
        self._body["body_mass"][ids, b] = mass
        self._body["body_inertia"][ids, b] = pool.inertia_per_kg[variant] * (mass * scale**2)[:, None]
        self._body["body_ipos"][ids, b] = pool.ipos[variant] * scale[:, None]
        self._body["body_iquat"][ids, b] = pool.iquat[variant]

    def _measure_bases(self) -> dict[str, np.ndarray]:
        """Each variant's derived constants at m = s = 1, computed by MuJoCo in world 0 (which the
        first reset then overwrites)."""
        w = np.zeros(1, dtype=np.int64)
        one = np.ones(1)
        rows: dict[str, list] = {k: [] for k in ("subtree_rest", "invweight", "dof_invweight", "dof_M0", "dof_length",
                                                  "bvh")}
        for v in range(self.pool.size):
            self._write_primary(w, np.full(1, v), one, one)
            self.batch.set_const(w)
            d = {f: self._derived[f][0] for f in DERIVED_FIELDS}
            rows["subtree_rest"].append(d["body_subtreemass"][0] - d["body_subtreemass"][self.body])
            rows["invweight"].append(d["body_invweight0"][self.body].copy())
            rows["dof_invweight"].append(d["dof_invweight0"][self._dofs].copy())
            rows["dof_M0"].append(d["dof_M0"][self._dofs].copy())
            rows["dof_length"].append(d["dof_length"][self._dofs].copy())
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
        self._write_primary(ids, variant, scale, mass)
        if self.fallback is not None:
            self.batch.set_const(ids)
            return
        base, d, b = self._base, self._derived, self.body
        m, s2 = mass[:, None], (scale**2)[:, None]
        d["body_subtreemass"][ids, b] = mass
        d["body_subtreemass"][ids, 0] = base["subtree_rest"][variant] + mass
        d["body_invweight0"][ids, b] = base["invweight"][variant] / np.concatenate((m, m * s2), axis=1)
        # free joint: 3 translational dofs, then 3 rotational
        t, r = slice(0, 3), slice(3, 6)
        # fancy indexing copies, so the scaling below leaves the bases alone
        inv, m0, length = base["dof_invweight"][variant], base["dof_M0"][variant], base["dof_length"][variant]
        inv[:, t] /= m
        inv[:, r] /= m * s2
        m0[:, t] *= m
        m0[:, r] *= m * s2
        length[:, r] *= scale[:, None]
        d["dof_invweight0"][ids[:, None], self._dofs] = inv
        d["dof_M0"][ids[:, None], self._dofs] = m0
        d["dof_length"][ids[:, None], self._dofs] = length
        if self._nodes.size:
            d["bvh_aabb"][ids[:, None], self._nodes] = base["bvh"][variant] * scale[:, None, None]


__all__ = ["DERIVED_FIELDS", "ObjectWorldParams", "UNSCALED_GEOM_FIELDS", "scaling_laws_apply"]

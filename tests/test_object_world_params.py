"""Per-world object parameters: the constants written by scaling laws equal MuJoCo's set_const."""

import copy

import mujoco
import mujoco.batch
import numpy as np
import pytest

from coohoi_envs.config import CarryConfig, PRESETS
from coohoi_envs.core import CarryCore
from coohoi_envs.objects.world_params import DERIVED_FIELDS, ObjectWorldParams, scaling_laws_apply

CONFIGS = {
    "easy box": dict(PRESETS["easy_aligned"]),
    "box variants, wide mass and scale": dict(object="box", dimension_variants=4, mass=(2.0, 40.0), size_scale=(0.5, 1.5)),
    "sofa variants (compound, several bounding volumes)": dict(object="sofa", dimension_variants=3),
    "long box, two agents": dict(object="long_box", num_agents=2),
}


def _outputs(core: CarryCore) -> dict[str, np.ndarray]:
    """Every mj_setConst output as (B, ...) values: per-world where expanded, else the model's."""
    out = {}
    for f in mujoco.MjModel._setconst_outputs:
        if not hasattr(core.model, f):
            continue
        v = core.batch.expanded(f)
        out[f] = np.array(v) if v is not None else np.broadcast_to(getattr(core.model, f), (core.B,) + np.shape(getattr(core.model, f))).copy()
    return out


@pytest.mark.parametrize("name", sorted(CONFIGS))
def test_written_constants_equal_set_const(name):
    core = CarryCore(CarryConfig(**CONFIGS[name]), num_worlds=12, seed=3)
    assert core._object_params.fallback is None, core._object_params.fallback
    for _ in range(3):  # resets of every world and of a subset: each world's own draw
        core.reset()
        core.reset(np.array([1, 5, 6]))
        ours = _outputs(core)
        core.batch.set_const()
        theirs = _outputs(core)
        assert ours.keys() == theirs.keys()
        for f in ours:
            if f == "light_poscom0":  # no light of these scenes reads it (scaling_laws_apply checks)
                continue
            np.testing.assert_allclose(ours[f], theirs[f], rtol=1e-12, atol=1e-14, err_msg=f)
    changed = [f for f in DERIVED_FIELDS if np.ptp(theirs[f], axis=0).max() > 0]
    assert "dof_invweight0" in changed and "body_invweight0" in changed  # the draws did vary the constants


def test_the_laws_are_refused_where_they_do_not_hold():
    core = CarryCore(CarryConfig(**PRESETS["easy_aligned"]), num_worlds=2, seed=0)
    m, ob = core.model, int(core.idx.object_body)
    assert scaling_laws_apply(m, ob) is None
    dof = m.jnt_dofadr[m.body_jntadr[ob]]
    m2 = copy.copy(m)
    m2.dof_armature[dof] = 0.01
    assert "armature" in scaling_laws_apply(m2, ob)
    m3 = copy.copy(m)
    m3.light_mode[0] = mujoco.mjtCamLight.mjCAMLIGHT_TRACKCOM
    m3.light_bodyid[0] = 0
    assert "centre of mass" in scaling_laws_apply(m3, ob)
    # such a scene still gets exact constants: set_const per reset
    batch = mujoco.batch.Batch(m2, 2, nthread=1)
    params = ObjectWorldParams(batch, m2, core.pool, ob, np.concatenate((core.idx.object_geoms, core.idx.target_geoms)))
    assert params.fallback is not None
    params.write(np.arange(2), np.zeros(2, dtype=np.int64), np.array([0.9, 1.1]), np.array([2.0, 5.0]))
    assert batch.expanded("dof_invweight0") is not None


def test_a_snapshot_restores_the_constants_bit_for_bit():
    core = CarryCore(CarryConfig(**CONFIGS["box variants, wide mass and scale"]), num_worlds=6, seed=1)
    core.reset()
    state = core.get_state()
    want = {f: np.array(core.batch.expanded(f)) for f in DERIVED_FIELDS}
    core.reset()  # other draws
    core.set_state(state)
    for f in DERIVED_FIELDS:  # set_const would recompute them, equal only to ~1e-16
        np.testing.assert_array_equal(core.batch.expanded(f), want[f], err_msg=f)
    assert core._object_params.restore_needs_set_const({"geom_size"})  # a snapshot from before the laws

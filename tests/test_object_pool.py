"""Per-world object dimensions inside one batch (issue 3 part 3)."""

import gymnasium as gym
import numpy as np
import pytest

import coohoi_envs  # noqa: F401
from coohoi_envs.config import CarryConfig
from coohoi_envs.core import CarryCore
from coohoi_envs.objects import ObjectPool, TableParams
from coohoi_envs.humanoid import standing_action


def test_pool_variants_differ_beyond_a_uniform_scale():
    pool = ObjectPool.sample(TableParams, 6, seed=3)
    assert pool.size == 6 and pool.geom["geom_size"].shape[0] == 6
    ratios = pool.geom["geom_size"][1:] / np.where(pool.geom["geom_size"][0] > 0, pool.geom["geom_size"][0], 1.0)
    nonuniform = [np.ptp(r[pool.geom["geom_size"][0] > 0]) > 0.01 for r in ratios]
    assert all(nonuniform)
    assert len(set(np.round(pool.rest_height, 6))) == 6


@pytest.mark.parametrize("category", ["table", "armchair", "sofa"])
def test_worlds_carry_their_own_variant_and_rest_on_it(category):
    cfg = CarryConfig(object=category, dimension_variants=5, size_scale=(0.9, 1.1), mass=(5.0, 10.0),
                      num_agents=2 if category == "sofa" else 1)
    core = CarryCore(cfg, num_worlds=10, seed=0)
    core.reset()
    assert len(set(core.variant.tolist())) > 1
    g = core.idx.object_geoms
    for w in range(core.B):
        m = core.batch.get_model(w)
        v, s = core.variant[w], core.scale[w]
        np.testing.assert_allclose(m.geom_size[g], core.pool.geom["geom_size"][v] * s, rtol=1e-12)
        np.testing.assert_allclose(m.body_mass[core.idx.object_body], core.mass[w])
    rest = core.pool.rest_height[core.variant] * core.scale
    np.testing.assert_allclose(core._xpos[:, core.idx.object_body, 2], rest, atol=1e-9)
    hold = np.broadcast_to(standing_action(), (core.B, core.A, 28)).copy()
    for _ in range(20):
        res = core.step(hold)
    z = core._xpos[:, core.idx.object_body, 2]
    np.testing.assert_allclose(z, rest, atol=0.01)  # each variant stands on the floor at its own height
    assert not np.any(res.reason == 3)
    # the observation's stand point follows the world's own handle geometry
    lay = core.obs_layout
    sp = res.obs[:, 0, lay["stand_point"]]
    assert np.all(np.isfinite(sp)) and np.all(np.abs(sp[:, 2]) < 1e-6)


def test_dimension_variant_env_passes_check_env():
    from gymnasium.utils.env_checker import check_env
    import warnings

    env = gym.make("CooHOI-Carry-Table-v0", dimension_variants=4)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        check_env(env.unwrapped)


def test_dimension_variants_need_a_category():
    with pytest.raises(ValueError, match="dimension_variants"):
        CarryCore(CarryConfig(object=TableParams(), dimension_variants=3))
    with pytest.raises(ValueError, match="dimension_variants"):
        CarryConfig(dimension_variants=0)

"""The compiled pass (``CarryCore.compute``) equals the numpy term functions' composition
(``compute_reference``) over random states and every config branch of SPEC §4–6."""

import numpy as np
import pytest

from coohoi_envs.config import COOP_DEFAULTS, CarryConfig
from coohoi_envs.core import TERM_NAMES, CarryCore

FIELDS = ("obs", "amp_obs", "reward", "terminated", "truncated", "reason", "success", "distance")


def _assert_same(core: CarryCore, ids=None, rewards=True) -> None:
    got, want = core.compute(ids, rewards), core.compute_reference(ids, rewards)
    for f in FIELDS:
        a, b = getattr(got, f), getattr(want, f)
        assert a.shape == b.shape and a.dtype == b.dtype, f
        np.testing.assert_allclose(a, b, rtol=1e-6, atol=1e-6, err_msg=f)
    for name in TERM_NAMES:
        np.testing.assert_allclose(got.terms[name], want.terms[name], rtol=1e-9, atol=1e-12, err_msg=name)


def _stir(core: CarryCore, steps: int = 25, seed: int = 0) -> None:
    """Random actions: humanoids mid-fall, on the floor, or standing, box knocked about."""
    rng = np.random.default_rng(seed)
    core.reset()
    for _ in range(steps):
        res = core.step(rng.uniform(-1, 1, (core.B, core.A, 28)))
        done = np.flatnonzero(res.terminated | res.truncated)
        core.reset(done)


def _force_branches(core: CarryCore) -> None:
    """Put worlds where the rarer branches fire: placed, near the target, kicked, lifted."""
    ix = core.idx
    obj = core._xpos[:, ix.object_body].copy()
    core.target_pos[0] = obj[0] + [0.05, -0.03, 0.0]  # within 0.1 m: the near carry branch, and placed
    core.target_pos[1] = obj[1] + [0.15, 0.0, 0.3]  # xy within the place radius, far in 3-D
    o = ix.object_qpos
    core._qpos[2, o + 2] = core._qpos[2, o + 2] + 0.3  # lifted: the walk term is 1
    core._qvel[3, ix.object_qvel : ix.object_qvel + 2] = [3.0, -1.0]  # kicked (low and fast)
    core.steps[4] = core.cfg.max_episode_steps  # truncated
    core.batch.forward()


CONFIGS = {
    "default": CarryConfig(),
    "whole_object_obs": CarryConfig(whole_object_obs=True),
    "no_stand_point": CarryConfig(use_stand_point=False),
    "observe_mass_forward_only": CarryConfig(observe_mass=True, face_backward=False),
    "variants": CarryConfig(object="box", dimension_variants=4),
    "coop_shared": CarryConfig(**COOP_DEFAULTS, shared_reward=True),
    "coop_no_stand_point_whole": CarryConfig(**COOP_DEFAULTS, use_stand_point=False, whole_object_obs=True),
}


@pytest.mark.parametrize("name", sorted(CONFIGS))
def test_compiled_terms_equal_the_numpy_terms(name):
    core = CarryCore(CONFIGS[name], num_worlds=8, seed=3)
    _stir(core)
    _assert_same(core)
    _force_branches(core)
    got = core.compute()
    assert got.terminated[3] and got.reason[3] == 2 and got.truncated[4]  # the forced branches fired
    assert got.terms["reward_walk"][2].min() == 1.0 and got.terms["reward_held"][0].min() == 1.0
    _assert_same(core)
    _assert_same(core, np.array([5, 1, 1]), rewards=False)  # a subset, repeated, observation only


def test_fallen_branch_and_grace_period():
    core = CarryCore(CarryConfig(), num_worlds=4, seed=1)
    _stir(core, steps=10)
    r = core.idx.root_qpos[0]
    core._qpos[0, r : r + 7] = [0.0, 0.0, -0.4, 1.0, 0.0, 0.0, 0.0]  # upright, sunk: head below 0.3 m
    core.steps[0] = core.cfg.termination_grace_steps
    core.batch.forward()
    res = core.compute()
    assert res.terminated[0] and res.reason[0] == 1  # fallen
    _assert_same(core)
    core.steps[:] = 0  # inside the grace period: nothing terminates
    assert not core.compute().terminated.any()
    _assert_same(core)


def test_observation_noise_only_on_task_features():
    core = CarryCore(CarryConfig(obs_noise_std=0.1), num_worlds=4, seed=0)
    core.reset()
    clean = core.compute_reference().obs
    noisy = core.compute().obs
    d = noisy - clean
    assert np.abs(d[..., :223]).max() < 1e-6
    assert 0.05 < d[..., 223:298].std() < 0.15

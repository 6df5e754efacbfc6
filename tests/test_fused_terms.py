"""The compiled pass (``CarryCore.compute``) equals the numpy term functions' composition
(``compute_reference``) over random states and every config branch of SPEC §4–6."""

import numpy as np
import pytest

from coohoi_envs.terms import reference_terms
from coohoi_envs.config import COOP_DEFAULTS, CarryConfig
from coohoi_envs.core import TERM_NAMES, CarryCore

FIELDS = ("obs", "amp_obs", "reward", "terminated", "truncated", "reason", "success", "distance",
          "bottom", "stand_distance", "root_speed", "grip_distance")


def _assert_same(core: CarryCore, ids=None, rewards=True) -> None:
    got, want = core.compute(ids, rewards), reference_terms.compute_reference(core, ids, rewards)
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
    """Put worlds where the rarer branches fire: placed, near, lifted (bottom height), kicked,
    truncated, hands at the grip points. Each condition is set, not hoped for from the rollout."""
    ix, o, ov = core.idx, core.idx.object_qpos, core.idx.object_qvel
    rest = core.pool.rest_height[core.variant] * core.scale
    # worlds 0, 1, 3 and 5: the object upright at rest (b = 0, not lifted), still
    for w in (0, 1, 3, 5):
        core._qpos[w, o + 2], core._qpos[w, o + 3 : o + 7] = rest[w], [1.0, 0.0, 0.0, 0.0]
        core._qvel[w, ov : ov + 6] = 0.0
    core.batch.forward()
    obj = core._xpos[:, ix.object_body].copy()
    core.target_pos[0] = obj[0] + [0.05, -0.03, 0.0]  # resting within the place radius: placed, near
    core.target_pos[1] = obj[1] + [0.3, 0.0, 0.3]  # near (xy within 0.5 m), not placed, far in 3-D
    core._qpos[2, o + 2] = rest[2] + 0.3  # lifted (bottom 0.3 m up): r_walk is 1
    core._qpos[2, o + 3 : o + 7] = [1.0, 0.0, 0.0, 0.0]
    core._qvel[2, ov : ov + 6] = [0.6, 0.0, 0.0, 0.0, 0.0, 0.0]  # ... carried at 0.6 m/s straight at its target
    core.target_pos[2, :2] = obj[2, :2] + [2.0, 0.0]
    core._qvel[3, ov : ov + 2] = [3.0, -1.0]  # kicked: the object rests low (below 0.3 m) and slides fast
    for a in range(core.A):  # ... and world 3's humanoids stand upright, away from it (no fall first)
        r, v = ix.root_qpos[a], ix.root_qvel[a]
        core._qpos[3, r : r + 7] = [obj[3, 0] + 2.0, obj[3, 1] + 2.0 * a, core._root_z, 1.0, 0.0, 0.0, 0.0]
        core._qpos[3, ix.dof_qpos[a]] = core.scene.qpos0[ix.dof_qpos[a]]
        core._qvel[3, v : v + 6] = 0.0
        core._qvel[3, ix.dof_qvel[a]] = 0.0
    core.steps[3] = core.cfg.termination_grace_steps
    core.steps[4] = core.cfg.max_episode_steps  # truncated
    core.target_pos[5] = obj[5] + [0.1, 0.0, 0.0]  # placed and near with the target rotated: c_dir < 1
    core.target_quat[5] = [np.cos(0.4), 0.0, 0.0, np.sin(0.4)]
    core.batch.forward()
    # world 7: the box tipped 45° onto an edge, resting on it: its centre is up, b is 0 (not lifted)
    core._qpos[7, o + 3 : o + 7] = [np.cos(np.pi / 8), np.sin(np.pi / 8), 0.0, 0.0]
    core._qvel[7, ov : ov + 6] = 0.0
    core.batch.forward()
    core._qpos[7, o + 2] -= core.compute().bottom[7]
    core.batch.forward()
    # world 6: each agent's grip points moved onto its hands (object frame), so r_held is 1
    hands = core._xpos[6][ix.body[:, [8, 5]]]  # (A, 2, 3) left, right hand
    R = core._xmat[6, ix.object_body].reshape(3, 3)
    core._grip[6] = (hands - core._xpos[6, ix.object_body]) @ R


def rest_of(core: CarryCore, w: int) -> float:
    return float(core.pool.rest_height[core.variant[w]] * core.scale[w])


CONFIGS = {
    "default": CarryConfig(),
    "whole_object_obs": CarryConfig(whole_object_obs=True),
    "no_stand_point": CarryConfig(use_stand_point=False),
    "observe_mass_forward_only": CarryConfig(observe_mass=True, face_backward=False),
    "variants": CarryConfig(object="box", dimension_variants=4),
    "coop_shared": CarryConfig(**COOP_DEFAULTS, shared_reward=True),
    "coop_no_stand_point_whole": CarryConfig(**COOP_DEFAULTS, use_stand_point=False, whole_object_obs=True),
    # hands metres from their grip points: r_held is ~0 at SPEC's sharpness 5 and ~0.5 at 0.2, so a
    # path that ignored the field would differ from the other
    "held_sharpness": CarryConfig(held_sharpness=0.2),
    "carry_speed_weight": CarryConfig(carry_speed_weight=0.4, face_weight=0.3),
    "face_done_near": CarryConfig(carry_speed_weight=0.4, face_weight=0.3, face_done_near=True),
    "put_weight": CarryConfig(carry_speed_weight=0.4, face_weight=0.3, face_done_near=True, put_weight=1.0),
    "put_sharpness": CarryConfig(face_weight=0.3, put_weight=1.0, put_sharpness=50.0),
    "stance_weight": CarryConfig(stance_weight=0.3, stance_range=(0.1, 0.6), stance_sharpness=20.0),
    "stance_height": CarryConfig(stance_weight=0.3, stance_height=(0.3, 1.4), stance_reach=(0.1, 0.5), stance_sharpness=5.0),
    # ^ above a standing root while the hands are far, so a path that ignored the height would differ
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
    # r_carry_speed of the carried box: exp(-2 (1 - 0.6)^2); 1 where near (worlds 0, 1, 5)
    np.testing.assert_allclose(got.terms["reward_carry_speed"][2], np.exp(-2 * 0.4**2), rtol=1e-9)
    assert got.terms["reward_carry_speed"][[0, 1, 5]].min() == 1.0
    # r_put: 0 for the carried box away from its target (world 2), positive where near
    assert got.terms["reward_put"][2].max() == 0.0 and got.terms["reward_put"][[0, 1, 5]].min() > 0.0
    # r_face where near (worlds 0, 1, 5): 1 with face_done_near; without it some agent there scores < 1
    face_near = got.terms["reward_face"][[0, 1, 5]]
    assert face_near.min() == 1.0 if core.cfg.face_done_near else face_near.max() < 1.0
    assert got.bottom[2] == pytest.approx(0.3, abs=1e-6) and abs(got.bottom[0]) < 1e-6
    assert got.terms["reward_lift"][2].min() == 1.0 and got.terms["reward_lift"][1].min() == 1.0  # lifted; near
    assert got.terms["reward_carry"][3].max() == 0.0  # resting far from the target: no carry reward
    assert 0.2 < got.terms["reward_carry"][5].min() < 1.0  # near: c_far 1, c_near, c_dir < 1, c_put
    # tipped onto an edge: the centre is up, the lowest corner on the floor, so no lift reward
    assert abs(got.bottom[7]) < 1e-9 and core._xpos[7, core.idx.object_body, 2] > rest_of(core, 7) + 0.03
    near7 = np.linalg.norm((core.target_pos[7] - core._xpos[7, core.idx.object_body])[:2]) <= core.cfg.near_radius
    assert near7 or got.terms["reward_lift"][7].max() == 0.0
    assert got.grip_distance[6].max() < 1e-9 and got.terms["reward_held"][6].min() == pytest.approx(1.0)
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


@pytest.mark.parametrize("min_root, falls", [(0.0, False), (0.3, False), (0.95, True)])
def test_a_low_pelvis_is_a_fall(min_root, falls):
    """``fall_root_height``: a default start stands with the pelvis at ≈ 0.88 m, so only a
    threshold above that fells it; the compiled and numpy tests agree either way."""
    core = CarryCore(CarryConfig(fall_root_height=min_root), num_worlds=4, seed=1)
    core.reset()
    core.steps[:] = core.cfg.termination_grace_steps
    res = core.compute()
    assert np.all(res.terminated == falls) and np.all((res.reason == 1) == falls)
    _assert_same(core)


def test_the_sit_on_the_heels_is_a_fall_only_with_the_pelvis_criterion():
    """Session 7's policy sat with the pelvis ≈ 0.12 m above the floor and only its feet down:
    SPEC §6's contact-and-head test passes that pose, the pelvis criterion does not."""
    from coohoi_envs.terms.terminations import fallen

    no_contact = np.zeros((3, 4))
    head = np.array([0.75, 0.75, 1.5])  # sitting upright on the heels, and standing
    pelvis = np.array([0.12, 0.29, 0.9])
    assert not fallen(no_contact, head).any()
    np.testing.assert_array_equal(fallen(no_contact, head, 0.3, pelvis, 0.3), [True, True, False])
    np.testing.assert_array_equal(fallen(no_contact, head, 0.3, pelvis, 0.0), [False, False, False])


def test_observation_noise_only_on_task_features():
    core = CarryCore(CarryConfig(obs_noise_std=0.1), num_worlds=16, seed=0)
    core.reset()
    clean = reference_terms.compute_reference(core).obs  # the reference composition draws no noise
    assert np.array_equal(clean, reference_terms.compute_reference(core).obs)
    noisy = core.compute().obs
    d = noisy - clean
    assert np.abs(d[..., :223]).max() < 1e-6
    assert d[..., 298:].size == 0
    # 16 x 75 draws of N(0, 0.1): the sample std is within 0.1 ± 0.01 (> 5 standard errors)
    assert abs(d[..., 223:298].std() - 0.1) < 0.01

"""Physics you can trust (issue 2 part 7-8): random actions never produce NaN or MuJoCo
warnings; a forced fault truncates only its own world, which then resets cleanly."""

import numpy as np

from coohoi_envs.config import CarryConfig
from coohoi_envs.core import REASONS, CarryCore


def test_ten_thousand_random_action_steps_without_nan_or_warning():
    B, T = 16, 625  # 10 000 control steps (40 000 physics steps) in all
    core = CarryCore(CarryConfig(max_episode_steps=10_000), num_worlds=B, seed=0)
    core.reset()
    rng = np.random.default_rng(0)
    for _ in range(T):
        res = core.step(rng.uniform(-1, 1, (B, 1, 28)))
        assert not np.any(res.reason == REASONS.index("physics"))
        assert np.all(np.isfinite(res.obs))
    assert core._warning_totals().sum() == 0
    assert np.all(np.isfinite(core._qpos)) and np.all(np.isfinite(core._qvel))


def test_forced_fault_truncates_only_that_world_and_resets_it():
    cfg = CarryConfig()
    a = CarryCore(cfg, num_worlds=3, seed=4)
    b = CarryCore(cfg, num_worlds=3, seed=4)
    a.reset()
    b.reset()
    act = np.random.default_rng(1).uniform(-0.3, 0.3, (3, 1, 28))
    for _ in range(3):
        a.step(act)
        b.step(act)
    a._qvel[1, :] = 1e30  # a blow-up in world 1 only
    ra, rb = a.step(act), b.step(act)
    assert ra.truncated.tolist() == [False, True, False]
    assert REASONS[ra.reason[1]] == "physics" and not ra.terminated[1]
    np.testing.assert_array_equal(ra.obs[[0, 2]], rb.obs[[0, 2]])  # the other worlds are untouched
    assert a.steps[1] == 0 and np.all(np.isfinite(ra.obs[1]))
    # world 1 restarted from a standing pose and keeps stepping normally
    assert 0.8 < ra.obs[1, 0, 0] < 1.0
    nxt = a.step(act)
    assert not nxt.truncated[1] and np.all(np.isfinite(nxt.obs))


def test_nan_state_is_a_physics_fault():
    core = CarryCore(CarryConfig(), num_worlds=2, seed=0)
    core.reset()
    core._qpos[0, 10] = np.nan
    res = core.step(np.zeros((2, 1, 28)))
    assert REASONS[res.reason[0]] == "physics" and res.truncated[0] and not res.truncated[1]
    assert np.all(np.isfinite(res.obs))


def test_an_ejected_object_is_a_physics_fault_and_the_bound_is_configurable():
    """Session 26's box flung at 15-18 m/s met neither SPEC check: fault_object_speed [10 m/s] flags it."""
    for bound, want in ((10.0, [True, False, False]), (0.0, [False, False, False]), (30.0, [False, False, False])):
        core = CarryCore(CarryConfig(fault_object_speed=bound), num_worlds=3, seed=0)
        core.reset()
        ov = core.idx.object_qvel
        core._qvel[0, ov : ov + 3] = (0.0, 0.0, 25.0)  # thrown straight up: nothing in its way
        core._qvel[1, ov : ov + 3] = (0.0, 0.0, 8.0)  # fast, but a free fall from 3 m is as fast
        res = core.step(np.zeros((3, 1, 28)))
        assert [REASONS[r] == "physics" for r in res.reason] == want, bound
        assert res.truncated.tolist()[0] == want[0] and np.all(np.isfinite(res.obs))


def test_get_state_set_state_continues_bit_for_bit():
    cfg = CarryConfig(object="table", dimension_variants=3, obs_noise_std=0.01)
    a = CarryCore(cfg, num_worlds=4, seed=2)
    a.reset()
    rng = np.random.default_rng(0)
    acts = rng.uniform(-1, 1, (12, 4, 1, 28))
    for t in range(4):
        a.step(acts[t])
    snap = a.get_state()
    b = CarryCore(cfg, num_worlds=4, seed=99)
    b.reset()
    b.set_state(snap)
    for t in range(4, 12):
        ra, rb = a.step(acts[t]), b.step(acts[t])
        np.testing.assert_array_equal(ra.obs, rb.obs)
        np.testing.assert_array_equal(ra.reward, rb.reward)
    a.reset(np.array([1]))
    b.reset(np.array([1]))  # the reset draws continue identically too
    np.testing.assert_array_equal(a.compute().obs, b.compute().obs)


def test_sparse_jacobian_is_the_default_and_steps_like_dense():
    """The sparse constraint Jacobian (faster at 40 DOFs) changes the layout, not the physics."""
    import mujoco

    from coohoi_envs.objects import make_object
    from coohoi_envs.scene import PhysicsConfig, build_scene

    out = {}
    for jac in ("dense", "sparse"):
        scene = build_scene(make_object("box"), physics=PhysicsConfig(jacobian=jac))
        m = scene.model
        assert m.opt.jacobian == getattr(mujoco.mjtJacobian, "mjJAC_" + jac.upper())
        d = mujoco.MjData(m)
        d.qpos[:] = scene.qpos0
        rng = np.random.default_rng(0)
        for _ in range(60):  # ≈ 0.5 s of random PD targets: the humanoid falls onto the floor
            d.ctrl[:] = rng.uniform(-1, 1, m.nu)
            mujoco.mj_step(m, d)
        assert d.ncon > 0
        out[jac] = d.qpos.copy()
    assert PhysicsConfig().jacobian == "sparse"
    np.testing.assert_allclose(out["sparse"], out["dense"], atol=1e-8)


def test_an_episode_start_is_mujocos_reset_state_and_the_same_trajectory():
    # CarryCore.reset writes MuJoCo's reset state into the rows (no Batch.reset) and computes
    # positions and velocities only: a world restarted after stepping (warm start, time and
    # controls all left over) must continue exactly as if MuJoCo had reset it
    import mujoco

    cfg = CarryConfig(start_mix={"default": 0.5, "holding": 0.5})
    a = CarryCore(cfg, num_worlds=4, seed=3)
    b = CarryCore(cfg, num_worlds=4, seed=3)
    # b's starts run MuJoCo's whole mj_forward (the acceleration stage too), as before the change
    forward = b.batch.forward
    b.batch.forward = lambda ids=None, stage=None: forward(ids)
    a.reset()
    b.reset()
    act = np.random.default_rng(2).uniform(-1, 1, (30, 4, 1, 28))
    for t in range(10):
        a.step(act[t])
        b.step(act[t])
    assert np.abs(a.batch.bind("qacc_warmstart")).max() > 0  # there is something to clear
    ids = np.array([0, 2])
    b.batch.reset(ids, stage=mujoco.mjtStage.mjSTAGE_NONE)  # MuJoCo's own reset first, in b only
    a.reset(ids)
    b.reset(ids)
    np.testing.assert_array_equal(a.batch.state, b.batch.state)
    assert np.all(a.batch.bind("time")[ids] == 0) and np.all(a.batch.bind("qacc_warmstart")[ids] == 0)
    for t in range(10, 30):
        ra, rb = a.step(act[t]), b.step(act[t])
        np.testing.assert_array_equal(ra.obs, rb.obs)
        np.testing.assert_array_equal(ra.reward, rb.reward)

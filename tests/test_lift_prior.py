"""The lift prior (amp/lift_prior.py): the pick-up clip's lift as action targets on grip-start steps,
its loss, the env's ``episode_step`` info it reads, and the trainer's term."""

import numpy as np
import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("torchrl")

from coohoi_baselines.amp.config import preset  # noqa: E402
from coohoi_baselines.amp.lift_prior import GRIP_CODE, LiftPrior, lift_prior_loss, near_target_rows  # noqa: E402
from coohoi_baselines.amp.trainer import PRIOR_MASK_KEY, PUT_MASK_KEY, AmpTrainer  # noqa: E402
from coohoi_envs.config import PRESETS, START_TYPES, CarryConfig  # noqa: E402
from coohoi_envs.core import CarryCore  # noqa: E402
from coohoi_envs.humanoid import action_map  # noqa: E402
from coohoi_envs.terms.observations import AMP_JOINT_FEATURES, amp_features, joint_features  # noqa: E402

GRIP_ENV = dict(PRESETS["easy_aligned"], start_mix={"grip": 1.0}, max_episode_steps=6)


def test_the_table_starts_at_a_grip_start_pose_and_follows_the_clip():
    prior = LiftPrior.from_env_kwargs(GRIP_ENV, speed=1.0, steps=60)
    core = CarryCore(CarryConfig(**GRIP_ENV), num_worlds=2, seed=0)
    core.reset()
    assert (core.start_type == GRIP_CODE).all()
    # a grip start is the clip's grip frame: its joint angles are the table's first row
    start_actions = action_map().actions(core.dof_pos()[:, 0])
    np.testing.assert_allclose(prior.table[0].numpy(), start_actions[0], atol=1e-5)
    assert prior.table.shape[0] > 10 and prior.table.shape[1] == 28
    assert (prior.table[-1] - prior.table[0]).abs().max() > 0.1  # the lift moves the joints


def test_time_phase_targets_cover_grip_starts_before_steps_at_the_clip_speed():
    table = torch.arange(5.0)[:, None].expand(5, 28)
    prior = LiftPrior(table, speed=0.5, steps=8, phase="time")
    start = torch.tensor([GRIP_CODE, GRIP_CODE, GRIP_CODE, GRIP_CODE, START_TYPES.index("lift"), 0], dtype=torch.float32)
    step = torch.tensor([0.0, 3.0, 7.0, 8.0, 1.0, 1.0])
    action, mask = prior.targets(start, step)
    assert mask.tolist() == [True, True, True, False, False, False]
    # frame ⌊t · 0.5⌋, held at the last: 0, 1, 3, then 4 (= min(4, 4))
    assert action[:4, 0].tolist() == [0.0, 1.0, 3.0, 4.0]


def test_state_phase_targets_the_frame_nearest_the_pose_plus_lookahead():
    prior = LiftPrior.from_env_kwargs(GRIP_ENV, steps=60, lookahead=4)
    F = prior.table.shape[0]
    feats = prior.features
    # AMP frames whose joint features are clip frames 0, 10 and the last: targets 4, 14, last
    amp = torch.zeros(3, 105)
    amp[:, AMP_JOINT_FEATURES] = feats[[0, 10, F - 1]]
    start = torch.full((3,), float(GRIP_CODE))
    action, mask = prior.targets(start, torch.tensor([0.0, 70.0, 5.0]), amp)
    assert mask.tolist() == [True, False, True]
    torch.testing.assert_close(action, prior.table[[4, 14, F - 1]])
    # the env's own AMP frame at a grip start is the clip's grip frame: nearest frame 0
    core = CarryCore(CarryConfig(**GRIP_ENV), num_worlds=2, seed=0)
    core.reset()
    amp_env = torch.as_tensor(core.compute(rewards=False).amp_obs[:, 0], dtype=torch.float32)
    d = torch.cdist(amp_env[:, AMP_JOINT_FEATURES], feats)
    assert (d.argmin(-1) == 0).all()
    with pytest.raises(ValueError, match="AMP frames"):
        prior.targets(start, torch.zeros(3))
    with pytest.raises(ValueError, match="phase"):
        LiftPrior(prior.table, 1.0, 60, prior.features, phase="tempo")


def test_loss_is_the_masked_mean_of_the_summed_square():
    loc = torch.zeros(3, 2, requires_grad=True)
    target = torch.tensor([[1.0, 1.0], [2.0, 0.0], [5.0, 5.0]])
    mask = torch.tensor([True, True, False])
    loss = lift_prior_loss(loc, target, mask)
    assert loss.item() == pytest.approx((2.0 + 4.0) / 2)
    loss.backward()
    assert loc.grad[2].abs().sum() == 0 and loc.grad[0].abs().sum() > 0  # unmasked rows get no gradient
    assert lift_prior_loss(loc, target, torch.zeros(3, dtype=torch.bool)).item() == 0.0


def test_envs_report_the_episode_step():
    import gymnasium as gym

    import coohoi_envs  # noqa: F401
    from coohoi_envs.faces.torchrl_env import CoopCarryTorchEnv

    env = gym.make("CooHOI-Carry-v0", max_episode_steps=50)
    _, info = env.reset(seed=0)
    assert info["episode_step"] == 0
    for k in range(1, 4):
        _, _, term, trunc, info = env.step(env.action_space.sample() * 0)
        assert info["episode_step"] == k
    tenv = CoopCarryTorchEnv(num_worlds=2, num_agents=1, object="box", max_episode_steps=50, seed=0)
    td = tenv.reset()
    assert (td["humanoid", "info", "episode_step"] == 0).all()
    td = tenv.rand_step(td)
    assert (td["next", "humanoid", "info", "episode_step"] == 1).all()


def test_reach_table_begins_standing_at_the_box_and_leads_a_reach_in_start_into_the_lift():
    """lift_prior_from="reach": the table starts at the pick-up clip's first frame, so a grip start
    drawn along the reach-in (grip_phase) is pulled on along the clip (crouch, squeeze, lift); the
    lift table's nearest frame to that standing pose would be the lift's top."""
    from coohoi_envs.starts.builders import lift_frames, reach_frames

    reach, lift = LiftPrior.from_env_kwargs(GRIP_ENV, start="reach"), LiftPrior.from_env_kwargs(GRIP_ENV)
    core = CarryCore(CarryConfig(**dict(GRIP_ENV, grip_phase=(0.0, 0.0))), num_worlds=2, seed=0)
    core.reset()
    lib = core.motions
    first, grip, top = reach_frames(lib)[0], *lift_frames(lib)
    assert reach.table.shape[0] == top - first + 1 and lift.table.shape[0] == top - grip + 1
    torch.testing.assert_close(reach.table[grip - first:], lift.table)  # the lift is its tail
    np.testing.assert_allclose(reach.table[0].numpy(), action_map().actions(core.dof_pos()[:, 0])[0], atol=1e-5)
    amp = torch.as_tensor(core.compute(rewards=False).amp_obs[:, 0], dtype=torch.float32)
    start, t = torch.full((2,), float(GRIP_CODE)), torch.zeros(2)
    torch.testing.assert_close(reach.targets(start, t, amp)[0], reach.table[[4, 4]])  # on from standing
    assert int(torch.cdist(amp[:, AMP_JOINT_FEATURES], lift.features).argmin(-1)[0]) > lift.table.shape[0] // 2
    grip_core = CarryCore(CarryConfig(**GRIP_ENV), num_worlds=2, seed=0)  # the grip frame: into the lift, as before
    grip_core.reset()
    amp_g = torch.as_tensor(grip_core.compute(rewards=False).amp_obs[:, 0], dtype=torch.float32)
    torch.testing.assert_close(reach.targets(start, t, amp_g)[0], lift.targets(start, t, amp_g)[0])
    with pytest.raises(ValueError, match="table start"):
        LiftPrior.from_env_kwargs(GRIP_ENV, start="walk")


def test_forward_phase_searches_from_the_grip_frame_on_once_the_hands_hold_the_grip():
    """lift_prior_phase="forward": the "state" rule, except that a gripping row cannot be sent back
    to the reach-in (session 29: crouched early-lift poses fell back into the crouch's frames)."""
    state = LiftPrior.from_env_kwargs(GRIP_ENV, start="reach", lookahead=2)
    fwd = LiftPrior.from_env_kwargs(GRIP_ENV, start="reach", lookahead=2, phase="forward")
    g = fwd.grip_index
    assert g > 0 and fwd.grip_index == state.grip_index
    amp = torch.zeros(4, 105)
    amp[:, AMP_JOINT_FEATURES] = fwd.features[[0, g - 15, g - 15, g + 5]]  # standing, crouch, crouch, lifting
    start, t = torch.full((4,), float(GRIP_CODE)), torch.zeros(4)
    gripping = torch.tensor([False, False, True, True])
    assert state.frames(t, amp).tolist() == [2, g - 13, g - 13, g + 7]
    d = torch.cdist(fwd.features[[g - 15]], fwd.features[g:])
    # not gripping: as "state"; gripping: the nearest frame at or after the grip frame, + lookahead
    assert fwd.frames(t, amp, gripping).tolist() == [2, g - 13, g + int(d.argmin()) + 2, g + 7]
    a_fwd, mask = fwd.targets(start, t, amp, gripping=gripping)
    torch.testing.assert_close(a_fwd, fwd.table[fwd.frames(t, amp, gripping)])
    assert mask.all()
    with pytest.raises(ValueError, match="gripping"):
        fwd.targets(start, t, amp)
    with pytest.raises(ValueError, match="grip_index"):
        LiftPrior(fwd.table, 1.0, 60, fwd.features, grip_index=fwd.table.shape[0])


def test_staged_phase_keeps_open_hands_in_the_reach_in():
    """lift_prior_phase="staged": "forward" for gripping rows; a row whose hands are open searches
    only up to the grip frame, so a crouch with the arms up (a walk's end) that matches a lift frame
    best is sent to the reach-in, not the lift (session 32: the lift's top in most walk ends)."""
    fwd = LiftPrior.from_env_kwargs(GRIP_ENV, start="reach", lookahead=2, phase="forward")
    staged = LiftPrior.from_env_kwargs(GRIP_ENV, start="reach", lookahead=2, phase="staged")
    g, last = staged.grip_index, staged.table.shape[0] - 1
    amp = torch.zeros(4, 105)
    amp[:, AMP_JOINT_FEATURES] = staged.features[[g - 15, last, last, g + 5]]
    t = torch.zeros(4)
    gripping = torch.tensor([False, False, True, True])
    d = torch.cdist(staged.features[[last]], staged.features[: g + 1])
    assert fwd.frames(t, amp, gripping).tolist() == [g - 13, last, last, g + 7]
    # open hands on the lift's top: the nearest reach-in frame (at most the grip frame), + lookahead
    assert staged.frames(t, amp, gripping).tolist() == [g - 13, int(d.argmin()) + 2, last, g + 7]
    assert int(d.argmin()) <= g
    with pytest.raises(ValueError, match="'staged' lift prior phase needs the rows' gripping flags"):
        staged.frames(t, amp)


def test_grip_or_reached_rows_add_walks_from_the_stand_point_until_the_lift():
    from coohoi_envs.terms.stage_metrics import STAGES

    prior = LiftPrior.from_env_kwargs(GRIP_ENV, start="reach", phase="forward", rows="grip_or_reached")
    codes = [GRIP_CODE, START_TYPES.index("default"), START_TYPES.index("default"), START_TYPES.index("walking"),
             START_TYPES.index("holding"), GRIP_CODE, START_TYPES.index("walk_end"), START_TYPES.index("walk_end")]
    stages = torch.zeros(8, len(STAGES), dtype=torch.bool)
    stages[[1, 3, 4, 6], STAGES.index("reached")] = True
    stages[3, STAGES.index("lifted")] = True
    t = torch.tensor([5.0, 300.0, 300.0, 300.0, 300.0, 300.0, 300.0, 300.0])  # walks cover any step; grip starts t < 60
    amp = torch.zeros(8, 105)
    _, mask = prior.targets(torch.tensor(codes, dtype=torch.float32), t, amp, gripping=torch.zeros(8, dtype=torch.bool),
                            stages=stages)
    assert mask.tolist() == [True, True, False, False, False, False, True, False]
    with pytest.raises(ValueError, match="stage flags"):
        prior.targets(torch.tensor(codes, dtype=torch.float32), t, amp, gripping=torch.zeros(8, dtype=torch.bool))


def test_grip_or_at_box_rows_add_walk_end_starts_from_their_first_step():
    """A walk_end start begins at a walk's end: under "grip_or_at_box" it is a prior row from t = 0,
    "reached" or not, until its lift holds; the other rows are "grip_or_reached"'s."""
    from coohoi_envs.terms.stage_metrics import STAGES

    kw = dict(start="reach", phase="staged")
    at_box = LiftPrior.from_env_kwargs(GRIP_ENV, rows="grip_or_at_box", **kw)
    reached = LiftPrior.from_env_kwargs(GRIP_ENV, rows="grip_or_reached", **kw)
    we, default = START_TYPES.index("walk_end"), START_TYPES.index("default")
    codes = torch.tensor([we, we, we, default, default, GRIP_CODE, GRIP_CODE], dtype=torch.float32)
    stages = torch.zeros(7, len(STAGES), dtype=torch.bool)
    stages[[1, 2, 4], STAGES.index("reached")] = True
    stages[2, STAGES.index("lifted")] = True
    t = torch.tensor([0.0, 3.0, 200.0, 10.0, 10.0, 5.0, 90.0])
    args = dict(amp_frame=torch.zeros(7, 105), gripping=torch.zeros(7, dtype=torch.bool), stages=stages)
    assert at_box.targets(codes, t, **args)[1].tolist() == [True, True, False, False, True, True, False]
    assert reached.targets(codes, t, **args)[1].tolist() == [False, True, False, False, True, True, False]


def test_grip_or_near_stand_rows_add_walks_near_their_stand_point():
    """Under "grip_or_near_stand" a walk is a prior row while its root is near its stand point (the
    ``near`` flags) or it has reached it, until its lift holds; without the flags it says so."""
    from coohoi_envs.terms.stage_metrics import STAGES

    prior = LiftPrior.from_env_kwargs(GRIP_ENV, start="reach", phase="staged", rows="grip_or_near_stand")
    d, w, h = START_TYPES.index("default"), START_TYPES.index("walking"), START_TYPES.index("holding")
    codes = torch.tensor([d, d, d, w, h, GRIP_CODE], dtype=torch.float32)
    stages = torch.zeros(6, len(STAGES), dtype=torch.bool)
    stages[2, STAGES.index("lifted")] = True
    near = torch.tensor([True, False, True, True, True, False])
    t = torch.tensor([40.0, 40.0, 40.0, 40.0, 40.0, 5.0])
    args = dict(amp_frame=torch.zeros(6, 105), gripping=torch.zeros(6, dtype=torch.bool), stages=stages)
    assert prior.targets(codes, t, near=near, **args)[1].tolist() == [True, False, False, True, False, True]
    with pytest.raises(ValueError, match="near-stand-point flags"):
        prior.targets(codes, t, **args)


def test_near_stand_rows_read_the_stand_distance_from_the_observation():
    from coohoi_baselines.amp.lift_prior import near_stand_rows
    from coohoi_envs.config import CarryConfig
    from coohoi_envs.core import CarryCore

    core = CarryCore(CarryConfig(start_mix={"default": 0.5, "stand_point": 0.5}), num_worlds=16, seed=3)
    core.reset()
    res = core.compute(rewards=False)
    flags = near_stand_rows(torch.as_tensor(res.obs[:, 0]), 1.0)  # stand-point starts stand 0.3 m from it
    assert flags.tolist() == (res.stand_distance[:, 0] <= 1.0).tolist()
    assert 0 < int(flags.sum()) < 16  # stand-point starts at it, default starts metres away


def test_envs_report_the_farther_hands_grip_distance():
    import gymnasium as gym

    import coohoi_envs  # noqa: F401
    from coohoi_envs.faces.torchrl_env import CoopCarryTorchEnv

    env = gym.make("CooHOI-Carry-v0", **GRIP_ENV)
    _, info = env.reset(seed=0)
    assert 0.0 <= info["grip_distance"] <= 0.1  # a grip start: the hands at their grip points
    far = gym.make("CooHOI-Carry-v0", **dict(GRIP_ENV, start_mix={"default": 1.0}))
    _, info_far = far.reset(seed=0)
    assert info_far["grip_distance"] > 0.5  # a default start, metres from the box
    tenv = CoopCarryTorchEnv(num_worlds=2, num_agents=1, object="box", seed=0, **{k: v for k, v in GRIP_ENV.items()})
    td = tenv.rand_step(tenv.reset())
    g = td["next", "humanoid", "info", "grip_distance"]
    assert g.shape == (2, 1) and torch.isfinite(g).all() and (g >= 0).all()
    env.close(), far.close(), tenv.close()


@pytest.mark.parametrize("phase,rows", [("forward", "grip_or_reached"), ("staged", "grip_or_reached"),
                                        ("staged", "grip_or_near_stand")])
def test_trainer_runs_the_gripping_phases_over_grip_and_reached_rows(phase, rows):
    m, share = _one_iteration_cfg(dict(lift_prior_coeff=1.0, lift_prior_from="reach", lift_prior_phase=phase,
                                       lift_prior_rows=rows))
    assert share == 1.0 and np.isfinite(m["ppo/loss_lift_prior"]) and m["ppo/loss_lift_prior"] > 0


def test_bad_values_are_refused():
    for field, bad in (("lift_prior_coeff", -1.0), ("lift_prior_speed", 0.0), ("lift_prior_steps", 0),
                       ("lift_prior_phase", "tempo"), ("lift_prior_lookahead", -1), ("lift_prior_from", "walk"),
                       ("lift_prior_rows", "near_target"), ("lift_prior_rows", "all")):
        with pytest.raises(ValueError, match=field):
            preset("tiny", **{field: bad})


def _one_iteration(coeff, env=GRIP_ENV, field="lift_prior_coeff", mask_key=PRIOR_MASK_KEY):
    """One tiny-preset iteration with the prior ``field`` at ``coeff``: its metrics, and the share
    of the first rollout's rows the prior covers (None when off)."""
    return _one_iteration_cfg({field: coeff}, env, mask_key, on=coeff > 0)


def _one_iteration_cfg(sets, env=GRIP_ENV, mask_key=PRIOR_MASK_KEY, on=True):
    tr = AmpTrainer(preset("tiny", env_kwargs=dict(env), seed=3, **sets), None)
    try:
        td = tr._rollout()[0] if on else None
        mask_share = float(td.get(mask_key).float().mean()) if td is not None else None
        return tr.iteration(), mask_share
    finally:
        tr.close()


def test_trainer_adds_and_logs_the_prior_on_grip_starts():
    m, share = _one_iteration(1.0)
    # every tiny episode is a 6-step grip start, so every row is a prior row (t < 60)
    assert share == 1.0
    assert m["ppo/loss_lift_prior"] > 0 and np.isfinite(m["ppo/loss_lift_prior"])
    m0, _ = _one_iteration(0.0)
    assert "ppo/loss_lift_prior" not in m0


def test_amp_joint_features_slice_holds_the_joint_rotations():
    rng = np.random.default_rng(0)
    dof = rng.uniform(-1, 1, (3, 28))
    f = amp_features(rng.normal(size=(3, 3)), np.tile([1.0, 0, 0, 0], (3, 1)), rng.normal(size=(3, 3)),
                     rng.normal(size=(3, 3)), dof, rng.normal(size=(3, 28)), rng.normal(size=(3, 4, 3)))
    np.testing.assert_allclose(f[:, AMP_JOINT_FEATURES], joint_features(dof))


def test_the_curriculum_preset_is_the_shipped_policys_run():
    """`coohoi train amp --preset cpu-curriculum` is the command of the shipped `carry_easy`
    (session 18: the state lift prior and widen_reached 0.3), not a --set away from it."""
    cfg = preset("cpu-curriculum")
    assert cfg.lift_prior_coeff == 1.0 and cfg.lift_prior_phase == "state" and cfg.lift_prior_steps == 60
    assert cfg.curriculum.widen_reached == 0.3


PUT_ENV = dict(PRESETS["easy_aligned"], start_mix={"put_down": 0.5, "grip": 0.5}, max_episode_steps=6)


def test_put_down_prior_reads_the_lift_backwards_on_rows_near_the_target():
    prior = LiftPrior.put_down(GRIP_ENV, lookback=2)
    F = prior.table.shape[0]
    amp = torch.zeros(3, 105)
    amp[:, AMP_JOINT_FEATURES] = prior.features[[0, 10, F - 1]]
    near = torch.tensor([True, False, True])
    action, mask = prior.targets(torch.zeros(3), torch.tensor([0.0, 5.0, 900.0]), amp, near)
    assert mask.tolist() == [True, False, True]  # near rows at any step, whatever their start type
    torch.testing.assert_close(action, prior.table[[0, 8, F - 3]])  # 2 frames back, held at the grip frame
    with pytest.raises(ValueError, match="near flags"):
        prior.targets(torch.zeros(3), torch.zeros(3), amp)
    with pytest.raises(ValueError, match="rows"):
        LiftPrior(prior.table, 1.0, 60, prior.features, rows="far")


def test_put_down_prior_as_pd_targets_sets_the_box_down_from_a_carry():
    """A physics check (SPEC §8's kind): from holding starts, the box 0.7 m up in a carry pose, the
    prior's targets set the box on the floor without a fall, where holding the start pose falls."""
    from coohoi_envs.core import REASONS
    from coohoi_envs.starts.builders import LIFTED_BOTTOM, bottom_height

    prior = LiftPrior.put_down(GRIP_ENV, lookback=2)
    kw = dict(PRESETS["easy_aligned"], start_mix={"holding": 1.0}, termination_grace_steps=0)
    results = {}
    for rule in ("prior", "hold"):
        core = CarryCore(CarryConfig(**kw), num_worlds=8, seed=5)
        core.reset()
        res = core.compute(rewards=False)
        assert (bottom_height(core) > 0.4).all()
        pose = core.dof_pos()[:, 0].copy()
        fell = np.zeros(8, bool)
        for _ in range(150):
            if rule == "prior":
                amp = torch.as_tensor(res.amp_obs[:, 0], dtype=torch.float32)
                a = prior.targets(torch.zeros(8), torch.zeros(8), amp, torch.ones(8, dtype=torch.bool))[0].double().numpy()
            else:
                a = action_map().actions(pose)
            res = core.step(a[:, None])
            fell |= res.reason == REASONS.index("fall")
        results[rule] = float(np.mean(~fell & (bottom_height(core) < LIFTED_BOTTOM)))
    assert results["prior"] >= 0.75 and results["hold"] <= 0.25, results


def _one_put_iteration(coeff):
    return _one_iteration(coeff, PUT_ENV, "put_prior_coeff", PUT_MASK_KEY)


def test_trainer_adds_and_logs_the_put_down_prior_near_the_target():
    m, share = _one_put_iteration(1.0)
    # a put-down start's target is within 0.5 m of the box, uniformly in distance (0.2 m in
    # 40 % of them); grip starts are 1-3 m from it
    assert 0.05 < share < 0.5
    assert m["ppo/loss_put_prior"] > 0 and np.isfinite(m["ppo/loss_put_prior"])
    m0, _ = _one_put_iteration(0.0)
    assert "ppo/loss_put_prior" not in m0


def test_near_target_rows_read_the_handles_distance_to_its_target_place_from_the_observation():
    core = CarryCore(CarryConfig(**dict(PUT_ENV, start_mix={"put_down": 1.0})), num_worlds=16, seed=2)
    core.reset()
    obs = torch.as_tensor(core.compute(rewards=False).obs[:, 0])
    # aligned layout: the box keeps the target's yaw, so the handle's offset is the object's
    obj = core._xpos[:, core.idx.object_body, :2]
    dist = np.linalg.norm(core.target_pos[:, :2] - obj, axis=1)
    assert dist.max() < 0.5 and dist.min() < 0.2 < dist.max()
    for radius in (0.2, 0.35):
        np.testing.assert_array_equal(near_target_rows(obs, radius).numpy(), dist <= radius)


def test_put_prior_bad_values_are_refused():
    for field, bad in (("put_prior_coeff", -1.0), ("put_prior_coeff", float("nan")), ("put_prior_lookback", -1),
                       ("put_prior_lookback", 1.5), ("put_prior_radius", 0.0), ("put_prior_radius", float("inf"))):
        with pytest.raises(ValueError, match=field):
            preset("tiny", **{field: bad})

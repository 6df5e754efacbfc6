"""The action anchor (amp/anchor.py): a frozen copy of the actor the anchored start types' means
are pulled towards, its loss in the trainer, and its survival across a checkpoint."""

import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("torchrl")

from coohoi_baselines.amp.anchor import ActionAnchor, anchor_codes  # noqa: E402
from coohoi_baselines.amp.config import preset  # noqa: E402
from coohoi_baselines.amp.trainer import ANCHOR_MASK_KEY, AmpTrainer  # noqa: E402
from coohoi_baselines.common.networks import NetConfig, PolicyNet  # noqa: E402
from coohoi_envs.config import PRESETS, START_TYPES  # noqa: E402

MIX_ENV = dict(PRESETS["easy_aligned"], start_mix={"holding": 0.5, "default": 0.5}, max_episode_steps=6)


def test_anchor_is_a_frozen_copy_and_masks_its_start_types():
    policy = PolicyNet(8, 3, NetConfig(actor_hidden=(16,)))
    anchor = ActionAnchor(policy, "holding+lift")
    obs = torch.randn(5, 8)
    before, _ = policy(obs)
    with torch.no_grad():
        policy.mlp[0].weight.add_(1.0)  # the trained actor moves; the anchor does not
    loc, mask = anchor.targets(obs, torch.tensor([3.0, 5.0, 0.0, 4.0, 3.0]))
    torch.testing.assert_close(loc, before.detach())
    assert mask.tolist() == [True, True, False, False, True]
    assert not any(p.requires_grad for p in anchor.policy.parameters())


def test_bad_anchor_starts_are_refused():
    assert anchor_codes("holding") == (START_TYPES.index("holding"),)
    for bad in ("", "carry", "holding+carry"):
        with pytest.raises(ValueError, match="anchor_starts"):
            anchor_codes(bad)
    with pytest.raises(ValueError, match="anchor_starts"):
        preset("tiny", anchor_starts="carry")
    with pytest.raises(ValueError, match="anchor_coeff"):
        preset("tiny", anchor_coeff=-1.0)


def test_trainer_pulls_anchored_rows_and_keeps_the_anchor_across_a_resume(tmp_path):
    cfg = preset("tiny", env_kwargs=dict(MIX_ENV), seed=3, anchor_coeff=1.0, anchor_starts="holding")
    tr = AmpTrainer(cfg, tmp_path)
    try:
        td = tr._rollout()[0]
        mask = td.get(ANCHOR_MASK_KEY)
        start = td.get(("humanoid", "info", "start_type"))
        assert torch.equal(mask, start.round().long() == START_TYPES.index("holding")) and mask.any()
        m = tr.iteration()
        assert "ppo/loss_anchor" in m and m["ppo/loss_anchor"] >= 0.0
        for _ in range(2):
            m = tr.iteration()
        assert m["ppo/loss_anchor"] > 0.0  # the actor has moved away from its start
        anchor_state = {k: v.clone() for k, v in tr.anchor.state_dict().items()}
        tr.save()
    finally:
        tr.close()
    resumed = AmpTrainer(cfg, tmp_path, resume=True)
    try:
        for k, v in resumed.anchor.state_dict().items():
            torch.testing.assert_close(v, anchor_state[k])  # the run's first actor, not the resumed one
        moved = any(not torch.equal(v, resumed.policy.state_dict()[k]) for k, v in resumed.anchor.state_dict().items())
        assert moved
    finally:
        resumed.close()
    off = AmpTrainer(preset("tiny", env_kwargs=dict(MIX_ENV), seed=3), None)
    try:
        assert off.anchor is None and "ppo/loss_anchor" not in off.iteration()
    finally:
        off.close()


def test_the_lift_priors_rows_are_never_anchored():
    from coohoi_baselines.amp.trainer import PRIOR_MASK_KEY

    env = dict(PRESETS["easy_aligned"], start_mix={"grip": 0.5, "holding": 0.5}, max_episode_steps=6)
    tr = AmpTrainer(preset("tiny", env_kwargs=env, seed=3, anchor_coeff=1.0, anchor_starts="all", lift_prior_coeff=1.0),
                    None)
    try:
        td = tr._rollout()[0]
        prior, anchored = td.get(PRIOR_MASK_KEY).bool(), td.get(ANCHOR_MASK_KEY)
        assert prior.any() and anchored.any()
        assert torch.equal(anchored, ~prior)  # every grip-start step (t < 60) is the prior's, the rest anchored
    finally:
        tr.close()
    assert anchor_codes("all") == tuple(range(len(START_TYPES)))


def test_the_walks_last_stretch_is_free_of_the_anchor():
    """anchor_free_radius: walk rows whose root is within it of the stand point, before the lift,
    are not anchored; every other row still is."""
    from coohoi_baselines.amp.lift_prior import near_stand_rows

    env = dict(PRESETS["easy_aligned"], start_mix={"walk_end": 0.5, "default": 0.25, "holding": 0.25},
               max_episode_steps=6)
    kw = dict(env_kwargs=env, seed=3, anchor_coeff=1.0, anchor_starts="all")
    tr = AmpTrainer(preset("tiny", anchor_free_radius=0.6, **kw), None)
    try:
        td = tr._rollout()[0]
        anchored = td.get(ANCHOR_MASK_KEY)
        start = td.get(("humanoid", "info", "start_type")).round().long()
        near = near_stand_rows(td.get(("humanoid", "observation")), 0.6)
        walks = torch.isin(start, torch.tensor([START_TYPES.index(s) for s in ("default", "walking", "walk_end")]))
        free = walks & near  # no lift holds within 6 steps
        assert free.any() and (~free).any()  # walk_end starts begin at the stand point, default ones 1-3 m off
        assert torch.equal(anchored, ~free)
    finally:
        tr.close()
    with pytest.raises(ValueError, match="anchor_free_radius"):
        preset("tiny", anchor_free_radius=-0.1)


def test_mappo_refuses_the_anchor():
    from coohoi_baselines.mappo.config import preset as mappo_preset

    with pytest.raises(ValueError, match="anchor_coeff"):
        mappo_preset("tiny", anchor_coeff=1.0)

"""The start-mix curriculum: moves towards default starts only as carrying, then lifting, is learnt."""

import math

import pytest

from coohoi_baselines.amp.curriculum import CurriculumConfig, StartCurriculum


def rates(carry: float, lift: float, reached: float = 0.0) -> dict:
    return {"holding": {"success": carry, "lifted": 1.0}, "stand_point": {"success": 0.0, "lifted": lift},
            "default": {"success": 0.0, "lifted": 0.0, "approached": reached}}


def test_mix_is_the_start_mix_until_something_is_learnt_and_sums_to_one():
    cur = StartCurriculum(CurriculumConfig(enabled=True))
    m = cur.update(rates(0.0, 0.0), {"holding": 50, "stand_point": 50})
    assert m == pytest.approx(cur.cfg.mix_start)
    assert sum(m.values()) == pytest.approx(1.0)


def test_default_share_grows_with_carry_then_lift():
    cur = StartCurriculum(CurriculumConfig(enabled=True, smoothing=0.0))
    d0 = cur.mix(0.0, 0.0)["default"]
    d_carry = cur.mix(0.5, 0.0)["default"]
    d_lift_without_carry = cur.mix(0.0, 1.0)["default"]
    d_both = cur.mix(0.5, 0.5)["default"]
    assert d0 < d_carry < d_both
    assert d_lift_without_carry == pytest.approx(d0)  # lifting counts only once carrying does
    assert d_both == pytest.approx(cur.cfg.mix_lifted["default"])


def test_rates_are_smoothed_and_thin_iterations_pooled():
    cur = StartCurriculum(CurriculumConfig(enabled=True, smoothing=0.5, widen_success=1.0))
    cur.update(rates(0.8, 0.0), {"holding": 50, "stand_point": 50})
    assert cur.carry == pytest.approx(0.4)
    cur.update(rates(0.0, 1.0), {"holding": 3, "stand_point": 50})  # 3 holding episodes: pooled, not folded yet
    assert cur.carry == pytest.approx(0.4) and cur.lift == pytest.approx(0.5)
    saved = cur.state_dict()
    other = StartCurriculum(cur.cfg)
    other.load_state_dict(saved)
    assert other.mix() == cur.mix() and other.state_dict() == saved
    for c in (cur, other):  # 3 + 5 = 8 pooled episodes at (0·3 + 1·5) / 8: folded in, resumed or not
        c.update(rates(1.0, 0.0), {"holding": 5})
        assert c.carry == pytest.approx(0.5 * 0.4 + 0.5 * 5 / 8) and c.pending["carry"] == [0.0, 0]
    old = StartCurriculum(cur.cfg)
    old.load_state_dict({k: v for k, v in saved.items() if k != "pending"})  # stored before pooling
    assert old.pending == {"carry": [0.0, 0], "lift": [0.0, 0], "reach": [0.0, 0]}


def test_carry_curriculum_widens_the_holding_target_once_carrying_is_learnt():
    cur = StartCurriculum(CurriculumConfig(enabled=True, smoothing=0.0, target_scale_start=0.2, target_scale_step=0.3,
                                           widen_success=0.5, widen_min_episodes=0))
    assert cur.target_scale == pytest.approx(0.2)
    cur.update(rates(0.3, 0.0), {"holding": 50})  # below widen_success: stays
    assert cur.target_scale == pytest.approx(0.2)
    # success at 0.2 of the distance counts as 0.2 of the carry competence
    assert cur.mix() == pytest.approx(cur.mix(carry=0.3 * 0.2, lift=0.0))
    cur.update(rates(0.6, 0.0), {"holding": 50})
    assert cur.target_scale == pytest.approx(0.5) and cur.carry == 0.0  # measured afresh at the new distance
    for _ in range(3):
        cur.update(rates(0.9, 0.0), {"holding": 50})
    assert cur.target_scale == 1.0  # capped at the drawn distance
    assert cur.carry == pytest.approx(0.9) and cur.mix() == pytest.approx(cur.mix(carry=0.9, lift=0.0))
    other = StartCurriculum(cur.cfg)
    other.load_state_dict(cur.state_dict())
    assert other.target_scale == 1.0
    other.load_state_dict({"carry": 0.1, "lift": 0.2})  # a checkpoint from before the carry curriculum
    assert other.target_scale == 1.0


def test_widening_has_its_own_threshold_below_the_mix_competence():
    cur = StartCurriculum(CurriculumConfig(enabled=True, smoothing=0.0, carry_success=0.5, widen_success=0.2,
                                           widen_min_episodes=100))
    cur.update(rates(0.25, 0.0), {"holding": 50})  # only 50 holding episodes at this distance: stays
    assert cur.target_scale == pytest.approx(0.2)
    cur.update(rates(0.25, 0.0), {"holding": 50})  # 0.25: the mix's competence is far from 0.5, yet it widens
    assert cur.target_scale == pytest.approx(0.4) and cur.episodes_at_scale == 0
    cur.update(rates(0.9, 0.0), {"holding": 60})  # the count starts again at the new distance
    assert cur.target_scale == pytest.approx(0.4) and cur.episodes_at_scale == 60
    other = StartCurriculum(cur.cfg)
    other.load_state_dict(cur.state_dict())
    assert other.episodes_at_scale == 60


def test_approach_curriculum_widens_the_default_start_distance_once_reaching_is_learnt():
    cur = StartCurriculum(CurriculumConfig(enabled=True, smoothing=0.0, approach_scale_start=0.2,
                                           approach_scale_step=0.4, widen_reached=0.5, widen_min_episodes=100))
    assert cur.approach_scale == pytest.approx(0.2)
    cur.update(rates(0.0, 0.0, reached=0.9), {"default": 50})  # 50 default episodes: too few to widen
    assert cur.approach_scale == pytest.approx(0.2) and cur.reach == pytest.approx(0.9)
    cur.update(rates(0.0, 0.0, reached=0.4), {"default": 60})  # enough episodes, below widen_reached
    assert cur.approach_scale == pytest.approx(0.2)
    cur.update(rates(0.0, 0.0, reached=0.6), {"default": 10})
    assert cur.approach_scale == pytest.approx(0.6) and cur.reach == 0.0 and cur.episodes_at_approach == 0
    assert cur.mix() == pytest.approx(cur.cfg.mix_start)  # the walk's distance does not move the mix
    for _ in range(20):
        cur.update(rates(0.0, 0.0, reached=1.0), {"default": 100})
    assert cur.approach_scale == 1.0  # capped at the drawn distance
    other = StartCurriculum(cur.cfg)
    other.load_state_dict(cur.state_dict())
    assert other.state_dict() == cur.state_dict()
    other.load_state_dict({"carry": 0.1, "lift": 0.2})  # a checkpoint from before the approach curriculum
    assert other.approach_scale == 1.0
    assert StartCurriculum(CurriculumConfig(enabled=True)).approach_scale == 1.0  # off unless asked for


def test_a_stored_curriculum_without_widen_success_widens_where_it_did():
    from coohoi_baselines.amp.config import AmpConfig

    cfg = AmpConfig(curriculum={"enabled": True, "carry_success": 0.5})  # a session-6 checkpoint's dict
    assert cfg.curriculum.widen_success == 0.5


@pytest.mark.parametrize("kw, match", [
    ({"mix_start": {"holdin": 1.0}}, "unknown start type"),
    ({"mix_lifted": {"default": -1.0, "holding": 2.0}}, "must be finite, >= 0"),
    ({"carry_success": 0.0}, "carry_success must be in"),
    ({"widen_success": 1.5}, "widen_success must be in"),
    ({"widen_min_episodes": -1}, "widen_min_episodes must be an int"),
    ({"smoothing": 1.0}, "smoothing must be in"),
    ({"target_scale_start": 0.0}, "target_scale_start must be in"),
    ({"target_scale_step": 2.0}, "target_scale_step must be in"),
    ({"approach_scale_start": 0.0}, "approach_scale_start must be in"),
    ({"widen_reached": 0.0}, "widen_reached must be in"),
])
def test_bad_config_is_a_clear_error(kw, match):
    with pytest.raises(ValueError, match=match):
        CurriculumConfig(**kw)


# ---------------------------------------------------------------- the trainer's use of it
def _tiny_curriculum(approach: float = 0.4, **kw):
    from coohoi_baselines.amp.config import preset

    env = {"max_episode_steps": 6, "agent_distance": (1.0, 2.0), "target_distance": (1.0, 2.0),
           "layout": "aligned", "handle": "facing"}
    return preset("tiny", env_kwargs=env, seed=2, curriculum={"enabled": True, "smoothing": 0.0, "min_episodes": 1,
                                                              "approach_scale_start": approach},
                  **kw)


def test_trainer_sets_the_mix_each_iteration_and_resumes_it(tmp_path):
    from coohoi_baselines.amp.trainer import AmpTrainer

    tr = AmpTrainer(_tiny_curriculum(checkpoint_every=1, total_frames=10_000), tmp_path / "r", tensorboard=False)
    assert tr.env.core.start_mix == pytest.approx({k: v for k, v in tr.cfg.curriculum.mix_start.items() if v > 0})
    tr.curriculum.carry = 0.5  # as if carrying had been learnt: the next update moves the mix
    m = tr.iteration()
    mix = {t: m[f"curriculum/{t}"] for t in ("default", "stand_point", "holding")}
    assert sum(mix.values()) == pytest.approx(1.0)
    assert tr.env.core.start_mix == pytest.approx({k: v for k, v in mix.items() if v > 0})
    tr.save()
    again = AmpTrainer(_tiny_curriculum(checkpoint_every=1, total_frames=10_000), tmp_path / "r", resume=True,
                       tensorboard=False)
    assert again.curriculum.state_dict() == tr.curriculum.state_dict()
    assert again.env.core.start_mix == pytest.approx(tr.env.core.start_mix)
    assert m["curriculum/holding_target_scale"] == tr.curriculum.target_scale
    assert again.env.core.holding_target_scale == tr.env.core.holding_target_scale == tr.curriculum.target_scale
    assert m["curriculum/approach_scale"] == tr.curriculum.approach_scale
    assert again.env.core.approach_scale == tr.env.core.approach_scale == tr.curriculum.approach_scale


def test_a_stored_curriculum_restarts_a_distance_whose_start_changed():
    """restart_changed: the approach (or holding-target) distance starts again at the new config's
    start where the stored run's config had another; the other distance and the competences the
    mix reads keep their stored values."""
    stored = StartCurriculum(CurriculumConfig(enabled=True, approach_scale_start=1.0, target_scale_start=1.0))
    stored.carry, stored.reach, stored.episodes_at_approach, stored.target_scale = 0.4, 0.2, 300, 0.6
    stored.pending["reach"] = [3.0, 5]
    new = StartCurriculum(CurriculumConfig(enabled=True, approach_scale_start=0.05, target_scale_start=1.0))
    new.load_state_dict(stored.state_dict())
    assert new.approach_scale == 1.0  # load alone keeps the stored distance
    new.restart_changed({"approach_scale_start": 1.0, "target_scale_start": 1.0})
    assert (new.approach_scale, new.reach, new.episodes_at_approach) == (0.05, 0.0, 0)
    assert new.pending["reach"] == [0.0, 0]
    assert (new.carry, new.target_scale) == (0.4, 0.6)  # target_scale_start unchanged: kept
    same = StartCurriculum(CurriculumConfig(enabled=True, approach_scale_start=1.0, target_scale_start=1.0))
    same.load_state_dict(stored.state_dict())
    same.restart_changed({"approach_scale_start": 1.0, "target_scale_start": 1.0})
    assert same.state_dict() == stored.state_dict()
    old = StartCurriculum(CurriculumConfig(enabled=True, target_scale_start=0.2))
    old.load_state_dict(stored.state_dict())
    old.restart_changed({"target_scale_start": 1.0})
    assert (old.carry, old.target_scale, old.episodes_at_scale, old.approach_scale) == (0.0, 0.2, 0, 1.0)
    old.restart_changed({})  # a checkpoint config without the fields: nothing restarts
    assert old.target_scale == 0.2


def test_a_resume_with_a_new_approach_start_walks_from_it(tmp_path):
    """--resume --set curriculum.approach_scale_start=X: default starts begin at X of their
    distance from the first resumed reset (the stored scale would otherwise win)."""
    from coohoi_baselines.amp.trainer import AmpTrainer

    tr = AmpTrainer(_tiny_curriculum(checkpoint_every=1, total_frames=10_000), tmp_path / "r", tensorboard=False)
    tr.iteration()
    tr.save()
    again = AmpTrainer(_tiny_curriculum(0.1, checkpoint_every=1, total_frames=10_000), tmp_path / "r", resume=True,
                       tensorboard=False)
    assert again.curriculum.approach_scale == again.env.core.approach_scale == 0.1
    same = AmpTrainer(_tiny_curriculum(checkpoint_every=1, total_frames=10_000), tmp_path / "r", resume=True,
                      tensorboard=False)
    assert same.curriculum.approach_scale == tr.curriculum.approach_scale


def test_curriculum_refuses_worker_collection():
    with pytest.raises(ValueError, match="needs in-process collection"):
        _tiny_curriculum(collector_workers=2)


def test_env_overrides_merge_into_the_presets_task():
    """`coohoi train amp --preset cpu-curriculum --env-set mass=3,3` keeps the preset's easy aligned
    task (the CLI passes an env_kwargs dict, empty without --env-set)."""
    from coohoi_baselines.amp.cli import training_overrides
    from coohoi_baselines.amp.config import preset
    import argparse

    cfg = preset("cpu-curriculum", env_kwargs={})
    assert cfg.env_kwargs["layout"] == "aligned" and cfg.env_kwargs["handle"] == "facing"
    cfg = preset("cpu-curriculum", env_kwargs={"mass": (3.0, 3.0)})
    assert cfg.env_kwargs["mass"] == (3.0, 3.0) and cfg.env_kwargs["layout"] == "aligned"
    args = argparse.Namespace(set=[], env_set=[], num_envs=None, total_frames=None, seed=None, device=None,
                              checkpoint_every=None, workers=None, collector=None, ray_address=None,
                              init=None, critic_warmup=None)
    cfg = preset("cpu-curriculum", **training_overrides(args))
    assert cfg.env_kwargs["agent_distance"] == (1.0, 3.0) and cfg.curriculum.enabled


def test_approach_counts_episodes_that_end_up_at_the_stand_point_whatever_their_speed():
    """The approach curriculum's signal (trainer.stage_metrics_of): an ended episode counts when
    its last step pays r_walk 1 (at the stand point) and it did not fall; SPEC's "reached" (still
    for 0.5 s) is reported beside it, unchanged."""
    import torch
    from tensordict import TensorDict

    from coohoi_baselines.amp.trainer import GROUP, INFO, stage_metrics_of
    from coohoi_envs.config import START_TYPES
    from coohoi_envs.terms.stage_metrics import INFO_KEYS as STAGE_KEYS

    n = 4  # four ended default-start episodes: at the stand point up, at it fallen, away, at it and reached
    info = {k: torch.zeros(n, 1) for k in STAGE_KEYS}
    info["reward_walk"] = torch.tensor([[1.0], [1.0], [0.6], [1.0]])
    info[STAGE_KEYS[0]] = torch.tensor([[0.0], [1.0], [0.0], [0.0]])  # fell
    info[STAGE_KEYS[1]] = torch.tensor([[0.0], [0.0], [0.0], [1.0]])  # reached
    info["start_type"] = torch.full((n, 1), float(START_TYPES.index("default")))
    td = TensorDict({"next": {GROUP: {"info": info}}}, batch_size=[n])
    assert INFO == ("next", GROUP, "info")
    m = stage_metrics_of(td, torch.ones(n, dtype=torch.bool))
    assert m["approach/default"] == pytest.approx(0.5) and m["stages/default/reached"] == pytest.approx(0.25)
    assert m["episodes/ended_default"] == 4 and math.isnan(m["approach/holding"])

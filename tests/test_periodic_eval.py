"""Periodic evaluation during AMP training: scores in metrics.csv, best.pt kept by success, resume."""

import csv
import json

import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("torchrl")

from coohoi_baselines.amp.config import preset  # noqa: E402
from coohoi_baselines.amp.trainer import AmpTrainer  # noqa: E402
from coohoi_baselines.common.periodic_eval import PeriodicEvaluator, eval_score, is_better  # noqa: E402
from coohoi_envs.terms.stage_metrics import STAGES  # noqa: E402

ENV = {"max_episode_steps": 6, "agent_distance": (1.0, 2.0), "target_distance": (1.0, 2.0)}


def tiny(**kw):
    kw = {"eval_episodes": 4, "eval_max_episode_steps": 5, "eval_start": "default", "env_kwargs": dict(ENV), **kw}
    return preset("tiny", seed=3, **kw)


class Scripted:
    """Stands in for the evaluator: returns the given success rates in turn."""

    def __init__(self, successes):
        self.successes = list(successes)
        self.calls = 0

    def __call__(self, actor):
        s = self.successes[self.calls]
        self.calls += 1
        return {name: (s if name == "success" else 0.0) for name in STAGES}

    def close(self):
        pass


def _policy(sd):
    return {k: v.clone() for k, v in sd.items()}


def test_better_is_success_then_fewer_falls():
    a = {"success": 10.0, "fell": 5.0}
    assert is_better(a, None)
    assert is_better({"success": 11.0, "fell": 50.0}, a)
    assert is_better({"success": 10.0, "fell": 4.0}, a)
    assert not is_better({"success": 10.0, "fell": 5.0}, a)  # a tie keeps the earlier one
    assert not is_better({"success": 9.0, "fell": 0.0}, a)


def test_rank_compares_the_named_stages_in_order():
    rank = ("lifted", "reached", "-fell")
    a = {"success": 0.0, "lifted": 10.0, "reached": 30.0, "fell": 5.0}
    assert eval_score(a, rank) == (10.0, 30.0, -5.0)
    assert is_better({**a, "lifted": 11.0, "reached": 0.0, "fell": 90.0}, a, rank)
    assert is_better({**a, "reached": 31.0}, a, rank)
    assert is_better({**a, "fell": 4.0}, a, rank)
    assert not is_better({**a, "success": 50.0, "lifted": 9.0}, a, rank)  # success is not in this rank
    assert is_better({**a, "success": 50.0, "lifted": 9.0}, a)  # the default rank: success first
    assert tiny(eval_rank="lifted,-fell").eval_rank == ("lifted", "-fell")  # --set's comma form


def test_scores_logged_and_best_checkpoint_is_the_best_scoring_state(tmp_path):
    out = tmp_path / "run"
    tr = AmpTrainer(tiny(eval_every=2, total_frames=10_000), out, tensorboard=False)
    tr._evaluator = Scripted([5.0, 10.0, 30.0, 20.0])  # the starting actor first (iteration 0)
    tr.train(max_iterations=4, progress=False, save_final=False)
    at_4 = _policy(tr.policy.state_dict())
    tr.train(max_iterations=2, progress=False, save_final=False)
    tr.logger.flush()
    rows = list(csv.DictReader(open(out / "metrics.csv")))
    evald = {int(r["iteration"]): float(r["eval/success"]) for r in rows if r.get("eval/success") not in ("", "nan", None)}
    assert evald == {0: 5.0, 2: 10.0, 4: 30.0, 6: 20.0}
    assert [float(r["eval/best_success"]) for r in rows if int(r["iteration"]) in (0, 2, 4, 6)] == [5.0, 10.0, 30.0, 30.0]
    best = torch.load(out / "best.pt", weights_only=True)
    assert best["iteration"] == 4 and best["best_eval"]["success"] == 30.0
    assert json.loads((out / "best.json").read_text())["iteration"] == 4
    for k, v in at_4.items():
        assert torch.equal(best["models"]["policy"][k], v), k
    # and not the last state: the actor moved after iteration 4
    assert any(not torch.equal(v, at_4[k]) for k, v in tr.policy.state_dict().items())
    tr.close()


def _two_iterations_best_50(tmp_path):
    """A run of 2 iterations, scored 0 % at iteration 0 and 50 % at 2, checkpointed at 2."""
    out = tmp_path / "run"
    tr = AmpTrainer(tiny(eval_every=2, checkpoint_every=2, total_frames=10_000), out, tensorboard=False)
    tr._evaluator = Scripted([0.0, 50.0])
    tr.train(max_iterations=2, progress=False, save_final=False)
    tr.close()
    return out


def test_resume_keeps_the_best_score(tmp_path):
    out = _two_iterations_best_50(tmp_path)
    again = AmpTrainer(tiny(eval_every=2, checkpoint_every=2, total_frames=10_000), out, resume=True, tensorboard=False)
    assert again.best_eval["success"] == 50.0 and again.best_eval["iteration"] == 2
    again._evaluator = Scripted([40.0])  # worse (and no iteration-0 evaluation on resume): best.pt stays iteration 2's
    again.train(max_iterations=2, progress=False, save_final=False)
    assert torch.load(out / "best.pt", weights_only=True)["iteration"] == 2
    again.close()


def test_resume_with_other_evaluation_settings_scores_afresh(tmp_path):
    out = _two_iterations_best_50(tmp_path)
    # holding-start scores cannot rank grip-start ones: the kept best is dropped and the resumed
    # actor scored first, at the iteration it resumes from
    again = AmpTrainer(tiny(eval_every=2, checkpoint_every=2, total_frames=10_000, eval_start="grip"), out,
                       resume=True, tensorboard=False)
    assert again.best_eval is None
    again._evaluator = Scripted([5.0, 3.0])
    again.train(max_iterations=2, progress=False, save_final=False)
    assert again._evaluator.calls == 2
    best = torch.load(out / "best.pt", weights_only=True)
    assert best["iteration"] == 2 and best["best_eval"]["success"] == 5.0
    assert best["best_eval"]["settings"]["eval_start"] == "grip"
    again.close()
    # the same settings keep it, also from a checkpoint written before settings were stored
    ck = torch.load(out / "checkpoint.pt", weights_only=True)
    del ck["best_eval"]["settings"]
    torch.save(ck, out / "checkpoint.pt")
    third = AmpTrainer(tiny(eval_every=2, checkpoint_every=2, total_frames=10_000, eval_start="grip"), out,
                       resume=True, tensorboard=False)
    assert third.best_eval is not None and third.best_eval["success"] == 5.0
    third.close()
    fourth = AmpTrainer(tiny(eval_every=2, checkpoint_every=2, total_frames=10_000, eval_start="grip",
                             eval_rank=("lifted", "-fell")), out, resume=True, tensorboard=False)
    assert fourth.best_eval is None  # another rank is another question
    fourth.close()


def test_resume_on_another_evaluation_env_scores_afresh(tmp_path):
    """A score measured where the stand point was elsewhere does not rank the resumed run's; a
    training-only change (lift_phase) or the start mix (the evaluator sets its own) keeps it."""
    out = _two_iterations_best_50(tmp_path)
    moved = AmpTrainer(tiny(eval_every=2, checkpoint_every=2, total_frames=10_000,
                            env_kwargs={**ENV, "stand_offset": 0.35}), out, resume=True, tensorboard=False)
    assert moved.best_eval is None
    moved.close()
    aids = AmpTrainer(tiny(eval_every=2, checkpoint_every=2, total_frames=10_000,
                           env_kwargs={**ENV, "lift_phase": (0.0, 0.45), "start_mix": {"holding": 1.0}}),
                      out, resume=True, tensorboard=False)
    assert aids.best_eval is not None and aids.best_eval["success"] == 50.0
    aids.close()
    # a checkpoint saved before the env was kept beside its score: compared with its own config's env
    ck = torch.load(out / "checkpoint.pt", weights_only=True)
    del ck["best_eval"]["settings"]["eval_env"]
    torch.save(ck, out / "checkpoint.pt")
    kept = AmpTrainer(tiny(eval_every=2, checkpoint_every=2, total_frames=10_000), out, resume=True, tensorboard=False)
    assert kept.best_eval is not None
    kept.close()
    moved = AmpTrainer(tiny(eval_every=2, checkpoint_every=2, total_frames=10_000,
                            env_kwargs={**ENV, "stand_offset": 0.35}), out, resume=True, tensorboard=False)
    assert moved.best_eval is None
    moved.close()


def test_real_evaluator_scores_on_the_evaluation_env_without_touching_torch_rng(tmp_path):
    tr = AmpTrainer(tiny(eval_every=1, total_frames=10_000,
                         env_kwargs={**ENV, "drop_termination": True}), tmp_path / "run", tensorboard=False)
    state = torch.get_rng_state()
    m = tr.periodic_eval()
    assert torch.equal(state, torch.get_rng_state())  # the run's own draws go on where they were
    assert set(m) == {f"eval/{s}" for s in STAGES} | {"eval/best_success"}
    assert all(type(v) is float and 0.0 <= v <= 100.0 for v in m.values())  # plain floats: weights_only loads them
    best = torch.load(tmp_path / "run" / "best.pt", weights_only=True)  # the real scores load as plain data
    assert best["best_eval"]["success"] == m["eval/success"]
    ev = tr._evaluator
    assert isinstance(ev, PeriodicEvaluator)
    conf = ev.env.config
    assert conf.drop_termination is False and conf.max_episode_steps == 5  # training-only aid off
    assert ev.env.batch_size[0] == 4
    # the same episodes every time: a policy that did not change scores the same
    assert tr.periodic_eval() == {**m, "eval/best_success": m["eval/best_success"]}
    tr.close()


def test_several_start_types_score_each_and_rank_by_the_signed_sum(tmp_path):
    """eval_start="default+grip": each start type plays its episodes; the rank names start:stage,
    and eval_score="sum" ranks by the signed sum (a best.pt picked on one start type gave back others)."""
    tr = AmpTrainer(tiny(eval_every=1, total_frames=10_000, eval_start="default+grip",
                         eval_rank="default:reached,grip:lifted,-default:fell", eval_score="sum"),
                    tmp_path / "run", tensorboard=False)
    m = tr.periodic_eval()
    assert set(m) == {f"eval/{s}:{k}" for s in ("default", "grip") for k in STAGES} | {"eval/best_success"}
    ev = tr._evaluator
    assert ev.starts == ("default", "grip") and ev.env is ev.envs["default"]
    assert ev.envs["grip"].config.start_mix == {"grip": 1.0} and ev.envs["grip"].batch_size[0] == 4
    best = json.loads((tmp_path / "run" / "best.json").read_text())
    assert best["grip:lifted"] == m["eval/grip:lifted"] and best["settings"]["eval_score"] == "sum"
    tr.close()
    # the signed sum: 30 + 10 - 5 = 35 beats 40 + 0 - 10 = 30, which "order" would keep
    rank = ("default:reached", "grip:lifted", "-default:fell")
    a = {"default:reached": 40.0, "grip:lifted": 0.0, "default:fell": 10.0}
    b = {"default:reached": 30.0, "grip:lifted": 10.0, "default:fell": 5.0}
    assert eval_score(b, rank, "sum") == (35.0,) and is_better(b, a, rank, "sum") and not is_better(b, a, rank)
    with pytest.raises(ValueError, match="eval_score"):
        eval_score(a, rank, "mean")


def test_a_checkpoint_from_before_eval_score_keeps_its_best_on_resume(tmp_path):
    out = tmp_path / "run"
    tr = AmpTrainer(tiny(eval_every=2, checkpoint_every=2, total_frames=10_000), out, tensorboard=False)
    tr.train(max_iterations=2, progress=False)
    tr.close()
    ck = torch.load(out / "checkpoint.pt", weights_only=True)
    del ck["best_eval"]["settings"]["eval_score"], ck["config"]["eval_score"]  # as saved before the field
    torch.save(ck, out / "checkpoint.pt")
    again = AmpTrainer(tiny(eval_every=2, checkpoint_every=2, total_frames=10_000), out, resume=True, tensorboard=False)
    assert again.best_eval is not None and again.best_eval["iteration"] == ck["best_eval"]["iteration"]
    again.close()


@pytest.mark.parametrize("field,value", [("eval_start", "sofa"), ("eval_every", -1), ("eval_episodes", 0),
                                         ("eval_max_episode_steps", 1.5), ("eval_rank", "lifte"),
                                         ("eval_rank", ""), ("eval_rank", ("success", "--fell")),
                                         ("eval_start", "default+default"), ("eval_start", "default+sofa"),
                                         ("eval_score", "mean")])
def test_bad_eval_fields_are_named(field, value):
    with pytest.raises(ValueError, match=field):
        tiny(**{field: value})


def test_several_starts_need_qualified_rank_entries():
    with pytest.raises(ValueError, match="start:stage"):
        tiny(eval_start="default+grip", eval_rank="reached,-fell")
    with pytest.raises(ValueError, match="eval_rank"):
        tiny(eval_start="default+grip", eval_rank="holding:success")
    with pytest.raises(ValueError, match="eval_rank"):
        tiny(eval_rank="default:reached")  # one start: plain stages
    assert tiny(eval_start="default+grip", eval_rank="grip:lifted,-default:fell").eval_rank == ("grip:lifted", "-default:fell")


def test_cli_run_keeps_best_and_says_where(tmp_path, capsys):
    from coohoi_envs.cli import main

    out = tmp_path / "run"
    rc = main(["train", "amp", "--preset", "tiny", "--num-envs", "4", "--total-frames", "128", "--out", str(out),
               "--no-progress", "--env-set", "max_episode_steps=6",
               "--set", "eval_every=2", "eval_episodes=4", "eval_max_episode_steps=5", "eval_start=default"])
    assert rc == 0
    said = capsys.readouterr().out
    assert f"best {out / 'best.pt'} (success 0.0 %, fell 0.0 % of 4 default starts at iteration 0)" in said  # ties keep the first
    assert torch.load(out / "best.pt", weights_only=True)["kind"] == "amp"


def test_a_fine_tune_that_only_gets_worse_keeps_its_starting_actor(tmp_path):
    out = tmp_path / "run"
    tr = AmpTrainer(tiny(eval_every=2, total_frames=10_000), out, tensorboard=False)
    start = _policy(tr.policy.state_dict())
    tr._evaluator = Scripted([40.0, 10.0, 20.0])
    tr.train(max_iterations=4, progress=False, save_final=False)
    best = torch.load(out / "best.pt", weights_only=True)
    assert best["iteration"] == 0 and best["frames"] == 0
    for k, v in start.items():
        assert torch.equal(best["models"]["policy"][k], v), k
    tr.close()

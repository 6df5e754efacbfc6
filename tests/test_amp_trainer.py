"""AMP trainer end to end on tiny nets: logs, checkpoints, exact resume, killed runs, NaN guards, evaluation."""

import csv

import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("torchrl")

from coohoi_baselines.amp.config import preset  # noqa: E402
from coohoi_baselines.amp.evaluate import evaluate_amp, load_policy  # noqa: E402
from coohoi_baselines.amp.trainer import AmpTrainer  # noqa: E402
from coohoi_baselines.common.checkpoint import load_checkpoint  # noqa: E402
from coohoi_baselines.common.collect import NonFiniteError  # noqa: E402
from coohoi_envs.cli import main  # noqa: E402

# short episodes so that dones, resets and AMP history restarts happen inside a few iterations
ENV = {"max_episode_steps": 6, "agent_distance": (1.0, 2.0), "target_distance": (1.0, 2.0)}


def tiny(**kw):
    return preset("tiny", env_kwargs=dict(ENV), seed=3, **kw)


def _params(tr):
    sd = {}
    for name, mod in (("policy", tr.policy), ("value", tr.value), ("disc", tr.disc)):
        sd.update({f"{name}.{k}": v.clone() for k, v in mod.state_dict().items()})
    return sd


def test_cli_tiny_run_writes_logs_and_checkpoint(tmp_path):
    out = tmp_path / "run"
    rc = main(["train", "amp", "--preset", "tiny", "--num-envs", "4", "--total-frames", "96", "--out", str(out),
               "--seed", "1", "--no-progress", "--env-set", "max_episode_steps=6"])
    assert rc == 0
    rows = list(csv.DictReader(open(out / "metrics.csv")))
    assert [int(r["iteration"]) for r in rows] == [1, 2, 3]
    for col in ("reward/walk", "reward/held", "reward/lift", "reward/carry", "reward/face", "reward/style",
                "reward/total", "disc/acc_motion", "disc/acc_policy", "episodes/success_rate", "time/fps",
                "stages/all/reached", "stages/default/lifted", "stages/reference/fell", "episodes/ended_default"):
        assert col in rows[0], col
    # 6-step episodes from default starts: every episode of an iteration (4 worlds x 8 steps) is a default start
    assert all(float(r["episodes/ended_default"]) > 0 and r["stages/reference/fell"] == "nan" for r in rows)
    assert all(float(r["stages/all/lifted"]) == 0.0 for r in rows)  # nothing lifts a box in 0.2 s
    # no lean_termination in this env: no episode ends as a lean (a rate where episodes ended)
    assert all(float(r["episodes/lean_rate"]) == 0.0 for r in rows)
    assert any(p.name.startswith("events.out.tfevents") for p in (out / "tb").iterdir())
    ckpt = torch.load(out / "checkpoint.pt", weights_only=True)  # plain data only
    assert ckpt["kind"] == "amp" and ckpt["iteration"] == 3 and ckpt["frames"] == 96
    assert set(ckpt["models"]) == {"policy", "value", "discriminator"}
    assert "obs_norm.mean" in ckpt["models"]["policy"]
    with pytest.raises(FileExistsError):  # never clobbers a run silently
        AmpTrainer(tiny(), out)


def test_resume_continues_exactly_and_a_killed_run_loses_at_most_one_interval(tmp_path):
    # uninterrupted: 5 iterations, checkpoint every 2
    a = AmpTrainer(tiny(checkpoint_every=2, total_frames=10_000), tmp_path / "a", tensorboard=False)
    a.train(max_iterations=5, progress=False, save_final=False)
    want = _params(a)
    # "killed" after 5 iterations without a final checkpoint: the last one is at iteration 4
    b = AmpTrainer(tiny(checkpoint_every=2, total_frames=10_000), tmp_path / "b", tensorboard=False)
    b.train(max_iterations=5, progress=False, save_final=False)
    del b
    c = AmpTrainer(tiny(checkpoint_every=2, total_frames=10_000), tmp_path / "b", resume=True, tensorboard=False)
    assert c.iteration_count == 4  # lost 1 iteration < one interval of 2
    rows = list(csv.DictReader(open(tmp_path / "b" / "metrics.csv")))
    assert [int(r["iteration"]) for r in rows] == [1, 2, 3, 4]  # the lost iteration's row is dropped
    c.train(max_iterations=1, progress=False, save_final=False)
    assert c.iteration_count == 5
    got = _params(c)
    assert got.keys() == want.keys()
    for k in want:
        assert torch.equal(got[k], want[k]), f"{k} differs after resume"
    # and the logged metrics of the re-run iteration match the uninterrupted run
    ra = list(csv.DictReader(open(tmp_path / "a" / "metrics.csv")))[4]
    rc = list(csv.DictReader(open(tmp_path / "b" / "metrics.csv")))[4]
    for k in ("reward/total", "disc/loss", "ppo/loss_critic"):
        assert ra[k] == rc[k]


def test_nan_in_batch_is_caught_before_the_update():
    tr = AmpTrainer(tiny())
    before = _params(tr)
    collect = tr.collector.collect

    def poisoned(horizon, **kw):
        td = collect(horizon, **kw)
        td["next", "humanoid", "reward"][1, 2] = float("nan")
        return td

    tr.collector.collect = poisoned
    with pytest.raises(NonFiniteError, match=r"collected next/humanoid/reward .*non-finite.*index \(1, 2, 0, 0\)"):
        tr.iteration()
    after = _params(tr)
    assert all(torch.equal(before[k], after[k]) for k in before)
    assert tr.iteration_count == 0


def _inf_value_bias(tr, monkeypatch):
    with torch.no_grad():
        tr.value.mlp[-1].bias.fill_(float("inf"))


def _inf_ppo_loss(tr, monkeypatch):
    loss = tr.loss

    def poisoned(mb):
        out = loss(mb)
        out.set("loss_objective", out.get("loss_objective") * float("inf"))
        return out

    tr.loss = poisoned


def _inf_policy_gradient(tr, monkeypatch):
    # the loss stays finite: only the gradient reaching the actor's first layer is inf
    tr.policy.mlp[0].weight.register_hook(lambda g: torch.full_like(g, float("inf")))


def _inf_disc_loss(tr, monkeypatch):
    import coohoi_baselines.amp.trainer as amp_trainer

    real = amp_trainer.discriminator_loss

    def poisoned(*args, **kwargs):
        out = real(*args, **kwargs)
        out.loss = out.loss * float("inf")
        return out

    monkeypatch.setattr(amp_trainer, "discriminator_loss", poisoned)


def _inf_disc_gradient(tr, monkeypatch):
    tr.disc.mlp[0].weight.register_hook(lambda g: torch.full_like(g, float("inf")))


@pytest.mark.parametrize("inject, check, frozen", [
    (_inf_value_bias, r"^value targets holds", ("policy", "disc")),  # GAE, before any update
    (_inf_ppo_loss, r"^PPO loss holds", ("policy", "value", "disc")),
    (_inf_policy_gradient, r"^PPO gradient norm holds", ("policy", "value", "disc")),
    # the discriminator steps after the first PPO minibatch: actor and critic have moved, it has not
    (_inf_disc_loss, r"^discriminator loss holds", ("disc",)),
    (_inf_disc_gradient, r"^discriminator gradient norm holds", ("disc",)),
], ids=["value_targets", "ppo_loss", "ppo_grad_norm", "disc_loss", "disc_grad_norm"])
def test_each_nonfinite_check_catches_its_own_fault(inject, check, frozen, monkeypatch):
    """A fault injected where one check sits is reported by that check, and nothing it guards moves."""
    tr = AmpTrainer(tiny())
    weights = lambda: {f"{n}.{k}": p.detach().clone() for n, m in (("policy", tr.policy), ("value", tr.value),  # noqa: E731
                                                                    ("disc", tr.disc)) for k, p in m.named_parameters()}
    before = weights()
    inject(tr, monkeypatch)
    with pytest.raises(NonFiniteError, match=check):
        tr.iteration()
    after = weights()
    for k in before:
        if k.split(".")[0] in frozen:
            assert torch.equal(before[k], after[k]), f"{k} was updated despite the fault"
    assert tr.iteration_count == 0


def test_evaluate_table_and_deterministic_policy(tmp_path, capsys):
    tr = AmpTrainer(tiny(), tmp_path / "run", tensorboard=False)
    tr.train(max_iterations=1, progress=False)
    # known outcome: the target on the box and the humanoid 6 m away, so an untouched box succeeds
    # (tests/test_evaluation.py checks the evaluator's counting in depth)
    on_box = {"target_distance": (0.0, 0.0), "agent_distance": (6.0, 6.0)}
    rows = evaluate_amp(tmp_path / "run", episodes=6, seeds=2, obs_noise=[0, 2], env_overrides=on_box,
                        progress=False)
    assert len(rows) == 2 and rows[1]["Obs. noise"] == "2"
    assert rows[0]["Agent Number"] == "Single Agent" and rows[0]["Weight (kg)"] == "[2,13]"
    assert rows[0]["Distance (m)"] == "0" and rows[0]["Method"] == "CooHOI (AMP, ours)"
    assert [r["Success Rate (%)"] for r in rows] == ["100.00", "100.00"]
    assert all(0.0 <= float(r["Precision (cm)"]) < 0.5 for r in rows)
    assert (tmp_path / "run" / "eval.csv").exists() and (tmp_path / "run" / "eval.md").exists()
    # CLI prints the Markdown table
    assert main(["evaluate", str(tmp_path / "run"), "--episodes", "4", "--seeds", "1"]) == 0
    out = capsys.readouterr().out
    assert "| Agent Number | Method | Weight (kg) | Distance (m)" in out
    assert "| Start | Fell (%) | Reached (%) | Gripped (%) | Lifted (%) | Halfway (%) |" in out  # SPEC §6 stages
    assert "| Random actions (reference) |" in out and "| Hold start pose (reference) |" in out
    assert (tmp_path / "run" / "eval_reference.md").exists()
    # the loaded actor is the trained one, and its deterministic action is the mean
    policy, _ = load_policy(load_checkpoint(tmp_path / "run"))
    obs = torch.randn(5, 298)
    assert torch.equal(policy(obs)[0], tr.policy(obs)[0])


@pytest.mark.parametrize("opts", [
    {"normalize_value": False},
    {"net": {"distribution": "tanh_normal", "learn_log_std": True}},
    {"amp_obs_steps": 3, "normalize_advantage": False},
])
def test_config_options_train(opts):
    net = opts.pop("net", None)
    cfg = tiny(**opts)
    if net:
        from dataclasses import replace

        cfg = replace(cfg, net=replace(cfg.net, **net))
    tr = AmpTrainer(cfg)
    m = tr.iteration()
    # no NaN metrics, except per-episode ones (NaN when no episode of that kind ended this iteration)
    assert all(v == v for k, v in m.items() if not k.startswith(("episodes/", "stages/", "approach/")))
    if cfg.net.learn_log_std:
        assert tr.policy.log_std.requires_grad


def test_device_auto_resolves_and_bad_devices_are_named():
    from coohoi_baselines.common.device import resolve_device

    assert preset("cpu").device == "auto"  # CUDA when present, else CPU
    assert resolve_device("auto").type == ("cuda" if torch.cuda.is_available() else "cpu")
    with pytest.raises(ValueError, match="gpu0"):
        preset("tiny", device="gpu0")
    if not torch.cuda.is_available():
        with pytest.raises(ValueError, match="no CUDA"):
            resolve_device("cuda")


def test_a_task_reward_only_run_is_not_labelled_amp(tmp_path):
    tr = AmpTrainer(tiny(task_reward_weight=1.0, style_reward_weight=0.0), tmp_path / "run", tensorboard=False)
    tr.train(max_iterations=1, progress=False)
    rows = evaluate_amp(tmp_path / "run", episodes=2, seeds=1, progress=False)
    assert rows[0]["Method"] == "PPO, task reward only (ours)"
    assert (tmp_path / "run" / "eval_reference.md").exists()
    # --no-reference: the policy's table only
    assert main(["evaluate", str(tmp_path / "run"), "--episodes", "2", "--seeds", "1", "--no-reference",
                 "--out", str(tmp_path / "bare")]) == 0
    assert (tmp_path / "bare.md").exists() and not (tmp_path / "bare_reference.md").exists()


def test_task_reward_only_skips_the_discriminator():
    """w_S = 0: no style reward, so the discriminator is neither run nor trained (its updates were
    ≈ half of an iteration's update time for nothing); w_S > 0 trains it."""
    for w_style, trains in ((0.0, False), (0.5, True)):
        tr = AmpTrainer(tiny(task_reward_weight=1.0, style_reward_weight=w_style))
        before = [p.detach().clone() for p in tr.disc.parameters()]
        m = tr.iteration()
        moved = any(not torch.equal(a, b) for a, b in zip(before, tr.disc.parameters()))
        assert moved == trains and (len(tr.replay) > 0) == trains
        assert ("disc/loss" in m) == trains
        if not trains:
            assert m["reward/style"] == 0.0

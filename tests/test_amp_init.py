"""`coohoi train amp --init`: a new AMP run starts from a shipped policy or a run's actor (fine-tuning,
or continuing a skill on another task), with a critic warm-up; log-std from the new config."""

import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("torchrl")

from torchrl.envs.utils import ExplorationType, set_exploration_type  # noqa: E402

from coohoi_baselines import pretrained  # noqa: E402
from coohoi_baselines.amp.config import preset  # noqa: E402
from coohoi_baselines.amp.trainer import AmpTrainer  # noqa: E402
from coohoi_baselines.common.checkpoint import load_checkpoint  # noqa: E402

ENV = {"max_episode_steps": 6}


@pytest.fixture(scope="module")
def amp_run(tmp_path_factory):
    """A tiny AMP run whose actor differs from the tiny preset's ((24, 24) vs (32,))."""
    out = tmp_path_factory.mktemp("amp")
    cfg = preset("tiny", seed=5, env_kwargs=ENV, net={"actor_hidden": (24, 24), "disc_hidden": (20,)})
    tr = AmpTrainer(cfg, out, tensorboard=False)
    tr.train(max_iterations=2, progress=False)
    return out


def test_init_from_a_run_takes_its_actor_and_discriminator(amp_run):
    ckpt = load_checkpoint(amp_run)
    tr = AmpTrainer(preset("tiny", init=str(amp_run), env_kwargs=ENV))
    assert tr.cfg.net.actor_hidden == (24, 24) and tr.cfg.net.disc_hidden == (20,)
    for k, v in ckpt["models"]["policy"].items():
        assert torch.equal(tr.policy.state_dict()[k], v), k
    for k, v in ckpt["models"]["discriminator"].items():
        assert torch.equal(tr.disc.state_dict()[k], v), k
    fresh = AmpTrainer(preset("tiny", env_kwargs=ENV, net={"actor_hidden": (24, 24)}))
    assert any(not torch.equal(fresh.policy.state_dict()[k], v) for k, v in ckpt["models"]["policy"].items())


def test_init_from_a_policy_file_acts_like_it_and_keeps_the_configured_log_std(amp_run, tmp_path):
    ckpt = load_checkpoint(amp_run)
    path = pretrained.export(ckpt, tmp_path / "p.pt", "p", {}, {"command": "test"})
    tr = AmpTrainer(preset("tiny", init=str(path), env_kwargs=ENV, net={"leg_log_std": -5.0}))
    shipped = pretrained.load(path)
    obs = tr.collector.env.reset().get(("humanoid", "observation"))[:, 0]
    obs = torch.cat((obs, obs + torch.randn_like(obs)))
    with set_exploration_type(ExplorationType.DETERMINISTIC):
        loc, scale = tr.policy(obs)
    torch.testing.assert_close(loc.clamp(-1, 1), shipped(obs), rtol=1e-4, atol=1e-5)
    # the file holds no log-std: the new config's (legs at -5, the rest at log_std_init)
    log_std = tr.policy.log_std.detach()
    assert log_std.min() == pytest.approx(-5.0) and log_std.max() == pytest.approx(tr.cfg.net.log_std_init)


def test_critic_warmup_leaves_actor_and_normaliser_untouched(amp_run):
    tr = AmpTrainer(preset("tiny", init=str(amp_run), critic_warmup_iters=2, env_kwargs=ENV))
    actor0 = {k: v.clone() for k, v in tr.policy.state_dict().items()}
    critic0 = {k: v.clone() for k, v in tr.value.state_dict().items() if not k.startswith("obs_norm")}
    for _ in range(2):
        assert tr.iteration()["train/actor_trains"] == 0.0
    assert all(torch.equal(tr.policy.state_dict()[k], v) for k, v in actor0.items())  # incl. obs_norm
    assert any(not torch.equal(tr.value.state_dict()[k], v) for k, v in critic0.items())
    assert tr.iteration()["train/actor_trains"] == 1.0
    assert any(not torch.equal(tr.policy.state_dict()[k], v) for k, v in actor0.items())


def test_cli_init_errors_name_the_flag(tmp_path, capsys):
    from coohoi_envs.cli import main

    assert main(["train", "amp", "--init", str(tmp_path / "nothing.pt"), "--preset", "tiny",
                 "--out", str(tmp_path / "a")]) == 2
    err = capsys.readouterr().err
    assert "--init" in err and "nothing.pt" in err and "Traceback" not in err

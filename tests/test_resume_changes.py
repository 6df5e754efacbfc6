"""--resume with --set / --env-set: the run continues from its checkpoint with those fields changed."""

import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("torchrl")

from coohoi_envs.cli import main  # noqa: E402

BASE = ["train", "amp", "--preset", "tiny", "--num-envs", "4", "--no-progress"]


def _run(out, *extra):
    return main(BASE + ["--out", str(out), *extra])


def _assert_refused(tmp_path, capsys, cases):
    """Each (``--set`` fields, message) of ``cases`` exits 2 with the message and no traceback."""
    capsys.readouterr()
    for bad, said in cases:
        assert _run(tmp_path / "bad", "--total-frames", "32", "--set", *bad.split()) == 2
        err = capsys.readouterr().err
        assert said in err and "Traceback" not in err


def test_resume_applies_changes_and_adam_takes_the_new_rate(tmp_path, capsys):
    out = tmp_path / "run"
    assert _run(out, "--total-frames", "64", "--env-set", "max_episode_steps=6") == 0
    before = torch.load(out / "checkpoint.pt", weights_only=True)
    assert before["optim"]["ppo"]["param_groups"][0]["lr"] == 1e-3  # the tiny preset's
    assert _run(out, "--resume", "--total-frames", "128", "--set", "lr=3e-5", "--env-set", "put_sharpness=50") == 0
    assert "with lr=3e-5 put_sharpness=50" in capsys.readouterr().out
    after = torch.load(out / "checkpoint.pt", weights_only=True)
    assert after["iteration"] == 4 and after["config"]["lr"] == 3e-5
    assert all(g["lr"] == 3e-5 for g in after["optim"]["ppo"]["param_groups"])
    assert all(g["lr"] == 3e-5 for g in after["optim"]["discriminator"]["param_groups"])  # disc_lr None = lr
    # the task change reached the env, and the rest of the run's task is kept
    assert after["config"]["env_kwargs"] == {"max_episode_steps": 6, "put_sharpness": 50}
    assert "--set lr=3e-5" in (out / "command.txt").read_text()  # provenance for the card


def test_resume_without_changes_keeps_the_config(tmp_path, capsys):
    out = tmp_path / "run"
    assert _run(out, "--total-frames", "64", "--set", "lr=2e-4") == 0
    assert _run(out, "--resume", "--total-frames", "96") == 0
    said = capsys.readouterr().out
    assert "resuming" in said and " with " not in said.split("resuming", 1)[1].splitlines()[0]
    ck = torch.load(out / "checkpoint.pt", weights_only=True)
    assert ck["config"]["lr"] == 2e-4 and ck["optim"]["ppo"]["param_groups"][0]["lr"] == 2e-4


@pytest.mark.parametrize("flag, value, named", [("--set", "net.actor_hidden=64", "--set net"),
                                                ("--set", "num_envs=8", "--set num_envs"),
                                                ("--env-set", "object=sofa", "--env-set object"),
                                                ("--set", "lr=7", "--set lr must be in (0, 1], got 7")])
def test_resume_refuses_shape_changes_and_bad_values_with_exit_2(tmp_path, capsys, flag, value, named):
    out = tmp_path / "run"
    assert _run(out, "--total-frames", "32") == 0
    capsys.readouterr()
    assert _run(out, "--resume", "--total-frames", "64", flag, value) == 2
    err = capsys.readouterr().err
    assert named in err and "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert torch.load(out / "checkpoint.pt", weights_only=True)["iteration"] == 1  # nothing ran


def test_exploration_arm_log_std_sets_the_arms_sigma_over_the_rest(tmp_path, capsys):
    """exploration_arm_log_std moves the shoulders' and elbows' fixed σ only, over
    exploration_log_std, on a resume as on a new run; bad values exit 2 naming the field."""
    from coohoi_envs.humanoid import DOF_NAMES

    arms = torch.tensor([("shoulder" in n or "elbow" in n) for n in DOF_NAMES])
    assert int(arms.sum()) == 8
    out = tmp_path / "run"
    assert _run(out, "--total-frames", "64") == 0
    assert _run(out, "--resume", "--total-frames", "96", "--set", "exploration_log_std=-3.7",
                "exploration_arm_log_std=-2.3") == 0
    log_std = torch.load(out / "checkpoint.pt", weights_only=True)["models"]["policy"]["log_std"]
    assert torch.equal(log_std[arms], torch.full((8,), -2.3)) and torch.equal(log_std[~arms], torch.full((20,), -3.7))
    fresh = tmp_path / "fresh"  # alone: over the net's own σ
    assert _run(fresh, "--total-frames", "32", "--set", "exploration_arm_log_std=-2") == 0
    log_std = torch.load(fresh / "checkpoint.pt", weights_only=True)["models"]["policy"]["log_std"]
    assert torch.equal(log_std[arms], torch.full((8,), -2.0)) and torch.equal(log_std[~arms], torch.full((20,), -2.9))
    _assert_refused(tmp_path, capsys, (("exploration_arm_log_std=2", "exploration_arm_log_std must be None or a number in [-10, 1]"),
                                       ("exploration_arm_log_std=-3 net.learn_log_std=True", "exploration_arm_log_std=-3 sets a fixed σ")))


def test_exploration_log_std_sets_the_fixed_sigma_and_a_resume_can_lower_it(tmp_path, capsys):
    """net.log_std_init is frozen on resume (the net's shape); exploration_log_std sets the fixed σ
    of a new run or of a resumed one over the checkpoint's, the weights continuing unchanged."""
    out = tmp_path / "run"
    assert _run(out, "--total-frames", "64") == 0
    first = torch.load(out / "checkpoint.pt", weights_only=True)["models"]["policy"]
    assert torch.allclose(first["log_std"], torch.full_like(first["log_std"], -2.9))  # the net's (AMP's)
    assert _run(out, "--resume", "--total-frames", "96", "--set", "exploration_log_std=-3.7") == 0
    ck = torch.load(out / "checkpoint.pt", weights_only=True)
    assert ck["config"]["exploration_log_std"] == -3.7 and ck["iteration"] == 3
    assert torch.equal(ck["models"]["policy"]["log_std"], torch.full_like(first["log_std"], -3.7))
    assert _run(out, "--resume", "--total-frames", "128") == 0  # kept by later resumes
    after = torch.load(out / "checkpoint.pt", weights_only=True)["models"]["policy"]
    assert torch.equal(after["log_std"], torch.full_like(first["log_std"], -3.7))
    fresh = tmp_path / "fresh"
    assert _run(fresh, "--total-frames", "32", "--set", "exploration_log_std=-4") == 0
    new = torch.load(fresh / "checkpoint.pt", weights_only=True)["models"]["policy"]["log_std"]
    assert torch.equal(new, torch.full_like(new, -4.0))
    _assert_refused(tmp_path, capsys, (("exploration_log_std=3", "exploration_log_std must be None or a number in [-10, 1]"),
                                       ("exploration_log_std=-3 net.learn_log_std=True", "it needs net.learn_log_std=False")))

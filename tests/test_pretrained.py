"""Policy-only files: export from a trainer checkpoint, weights_only load, same deterministic actions."""

import numpy as np
import pytest
import torch

from coohoi_baselines import pretrained
from coohoi_baselines.amp.config import preset
from coohoi_baselines.amp.trainer import AmpTrainer

ENV = {"max_episode_steps": 6, "agent_distance": (1.0, 2.0), "target_distance": (1.0, 2.0)}


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    tr = AmpTrainer(preset("tiny", env_kwargs=dict(ENV), seed=5), None, tensorboard=False)
    tr.train(max_iterations=2, progress=False, save_final=False)
    # a normaliser far from identity, so a file that dropped it would act differently
    tr.obs_norm.mean.add_(0.3)
    tr.obs_norm.var.mul_(4.0)
    path = pretrained.export(tr.state_dict(), tmp_path_factory.mktemp("p") / "tiny.pt", "tiny", ENV,
                             {"command": "test", "frames": tr.frames})
    return tr, path


def test_file_is_policy_only_and_weights_only_loadable(trained):
    _, path = trained
    blob = torch.load(path, weights_only=True)
    assert blob["format"] == pretrained.FORMAT
    assert not {"optim", "replay", "env_state", "models", "value", "discriminator"} & set(blob)
    pol = pretrained.load(path)
    assert pol.env_kwargs == ENV and pol.card["command"] == "test"


def test_actions_equal_the_trainers_deterministic_actor(trained):
    tr, path = trained
    pol = pretrained.load(path)
    obs = torch.randn(16, tr.env.core.obs_dim) * 3
    with torch.no_grad():
        loc, _ = tr.policy(obs)  # the Gaussian's mean: the deterministic action
    want = loc.clamp(-1, 1)
    got = pol(obs)
    assert got.shape == (16, 28)
    assert (want.abs() < 1).any()  # not a comparison of two saturated clips
    torch.testing.assert_close(got, want, rtol=1e-5, atol=1e-5)
    np.testing.assert_allclose(pol(obs.numpy()), want.numpy(), rtol=1e-5, atol=1e-5)


def test_bad_names_and_shapes_are_clear(trained, tmp_path):
    _, path = trained
    with pytest.raises(ValueError, match="no pretrained policy 'nope'"):
        pretrained.load("nope")
    with pytest.raises(ValueError, match="expects 298"):
        pretrained.load(path)(np.zeros((2, 5), np.float32))
    bad = tmp_path / "bad.pt"
    torch.save({"format": "other"}, bad)
    with pytest.raises(ValueError, match="not a coohoi policy file"):
        pretrained.load(bad)


def test_evaluate_and_demo_run_a_policy_file(trained, tmp_path, capsys):
    from coohoi_envs.cli import main

    _, path = trained
    out = tmp_path / "ev"
    assert main(["evaluate", "--pretrained", str(path), "--episodes", "4", "--seeds", "1", "--out", str(out)]) == 0
    table = (tmp_path / "ev.md").read_text()
    assert "pretrained tiny" in table and "Reached (%)" in table
    assert (tmp_path / "ev_reference.md").exists()  # the reference controllers on the same seeds
    gif = tmp_path / "p.gif"
    assert main(["demo", "--policy", str(path), "--start", "default", "--seconds", "0.2", "--out", str(gif)]) == 0
    assert gif.stat().st_size > 0
    assert "frames from a default start" in capsys.readouterr().out


def test_evaluate_needs_exactly_one_source(capsys):
    from coohoi_envs.cli import main

    assert main(["evaluate"]) == 2
    assert main(["evaluate", "--pretrained", "nope"]) == 2
    assert "--pretrained: no pretrained policy 'nope'" in capsys.readouterr().err


def test_train_records_its_command_and_export_writes_a_card(tmp_path, capsys):
    """`coohoi train` writes command.txt; `coohoi export` turns the run into a policy file whose
    card holds that command, frames, wall time and the evaluation tables given."""
    from coohoi_envs.cli import main

    run = tmp_path / "run"
    line = ["train", "amp", "--preset", "tiny", "--out", str(run), "--no-progress", "--env-set", "max_episode_steps=6",
            "drop_termination=True"]
    assert main(line) == 0
    assert (run / "command.txt").read_text().strip() == "coohoi " + " ".join(line)
    table = tmp_path / "eval.md"
    table.write_text("| SR |\n|---|\n| 0.0 |\n")
    out = tmp_path / "mine.pt"
    assert main(["export", str(run), "--name", "mine", "--out", str(out), "--eval", str(table),
                 "--notes", "learns nothing"]) == 0
    pol = pretrained.load(out)
    card = pol.card
    assert pol.name == "mine" and pol.env_kwargs["max_episode_steps"] == 6
    assert "drop_termination" not in pol.env_kwargs  # a training-only field: the file keeps SPEC's env
    assert card["command"] == "coohoi " + " ".join(line) and card["frames"] == 4 * 8 * 3
    assert card["wall_minutes"] > 0 and card["evaluation"] == {"eval": table.read_text()}
    assert card["notes"] == "learns nothing"
    # bad input: one line, exit 2
    capsys.readouterr()
    assert main(["export", str(tmp_path / "nothing"), "--name", "x"]) == 2
    assert main(["export", str(run), "--name", "x", "--eval", str(tmp_path / "missing.md")]) == 2
    err = capsys.readouterr().err
    assert "RUN " in err and "no checkpoint there" in err and "--eval" in err and "Traceback" not in err


@pytest.mark.parametrize("name", ["carry_easy", "carry_easy_s9", "carry_hold"])
def test_the_shipped_policy_loads_and_runs_on_its_own_config(name):
    """The package's policy files: weights_only loadable, (B, 298) → (B, 28) in [-1, 1], their
    env_kwargs build the env, and their cards say how they were made and how they did."""
    import gymnasium as gym

    assert name in pretrained.available()
    pol = pretrained.load(name)
    card = pol.card
    assert card["command"].startswith("coohoi train amp --preset cpu-curriculum") and card["frames"] > 1_000_000
    assert card["wall_minutes"] > 60 and any("Success Rate (%)" in t for t in card["evaluation"].values())
    env = gym.make_vec("CooHOI-Carry-v0", num_envs=3, **dict(pol.env_kwargs, start_mix={"holding": 1.0}))
    obs, _ = env.reset(seed=0)
    a = pol(obs.astype(np.float32))
    assert a.shape == (3, 28) and a.dtype == np.float32 and np.abs(a).max() <= 1.0
    obs, *_ = env.step(a)
    assert np.isfinite(obs).all()


def test_the_fine_tuned_put_down_policy_loads_and_names_its_start():
    """carry_put is carry_hold fine-tuned (sessions 26-28): its card names the policy it started from and the
    training-only lift practice, which its env_kwargs (what it is evaluated on) leave out."""
    import gymnasium as gym

    pol = pretrained.load("carry_put")
    card = pol.card
    assert "--init carry_hold" in card["command"] and "put_prior_coeff=1.0" in card["command"]
    assert "lift_phase=(0.0,0.45)" in card["command"] and "lift_phase" not in pol.env_kwargs
    assert card["frames"] > 1_000_000 and any("Success Rate (%)" in t for t in card["evaluation"].values())
    env = gym.make_vec("CooHOI-Carry-v0", num_envs=3, **dict(pol.env_kwargs, start_mix={"holding": 1.0}))
    obs, _ = env.reset(seed=0)
    a = pol(obs.astype(np.float32))
    assert a.shape == (3, 28) and np.abs(a).max() <= 1.0


def test_a_snapshot_card_counts_the_training_minutes_up_to_its_own_iteration(tmp_path):
    """A checkpoint copied mid-run is exported with the minutes it trained, not the whole run's."""
    from coohoi_baselines.pretrained.export_cli import training_minutes

    rows = ["iteration,frames,time/iteration_s"] + [f"{i},{i * 10},30.0" for i in range(1, 11)]
    (tmp_path / "metrics.csv").write_text("\n".join(rows) + "\n")
    assert training_minutes(tmp_path) == 5.0
    assert training_minutes(tmp_path, 4) == 2.0
    assert training_minutes(tmp_path / "missing") is None


def test_load_all_returns_named_policies_and_names_the_one_that_fails():
    pols = pretrained.load_all(["carry_put", "carry_hold"])
    assert [n for n, _ in pols] == ["carry_put", "carry_hold"] and all(callable(p) for _, p in pols)
    with pytest.raises(ValueError, match=r"^'no_such': no pretrained policy 'no_such'"):
        pretrained.load_all(["carry_put", "no_such"])

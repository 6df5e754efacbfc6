"""MAPPO end to end on tiny nets: CLI run from an AMP checkpoint, logs per agent, exact resume, evaluation."""

import csv

import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("torchrl")

from coohoi_baselines.amp.config import preset as amp_preset  # noqa: E402
from coohoi_baselines.amp.trainer import AmpTrainer  # noqa: E402
from coohoi_baselines.mappo.config import preset  # noqa: E402
from coohoi_baselines.mappo.evaluate import evaluate_mappo  # noqa: E402
from coohoi_baselines.mappo.trainer import MappoTrainer  # noqa: E402
from coohoi_envs.cli import main  # noqa: E402

ENV = {"max_episode_steps": 6, "agent_distance": (2.0, 3.0), "target_distance": (2.0, 3.0)}


@pytest.fixture(scope="module")
def amp_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("amp")
    AmpTrainer(amp_preset("tiny", seed=2, env_kwargs={"max_episode_steps": 6}), out, tensorboard=False).train(
        max_iterations=1, progress=False)
    return out


def _params(tr):
    sd = {}
    for name, mod in (("policy", tr.policy), ("value", tr.value), ("disc", tr.disc)):
        sd.update({f"{name}.{k}": v.clone() for k, v in mod.state_dict().items()})
    return sd


def test_cli_tiny_run_from_amp_checkpoint(tmp_path, amp_run, capsys):
    out = tmp_path / "coop"
    rc = main(["train", "mappo", "--num-agents", "2", "--object", "long_box", "--init", str(amp_run),
               "--preset", "tiny", "--num-envs", "2", "--total-frames", "48", "--out", str(out), "--seed", "1",
               "--no-progress", "--env-set", "max_episode_steps=6", "agent_distance=2,3", "target_distance=2,3"])
    assert rc == 0
    rows = list(csv.DictReader(open(out / "metrics.csv")))
    assert [int(r["iteration"]) for r in rows] == [1, 2, 3]
    assert [float(r["train/actor_trains"]) for r in rows] == [0.0, 1.0, 1.0]  # tiny preset: 1 warm-up iteration
    for col in ("reward/held", "reward/carry", "reward/style", "episodes/success_rate", "agent0/reward/held",
                "agent1/reward/held", "agent1/reward/walk", "agent0/reward/style", "disc/acc_policy",
                "stages/all/fell", "stages/default/reached", "stages/holding/lifted", "episodes/ended_default"):
        assert col in rows[0], col
    ckpt = torch.load(out / "checkpoint.pt", weights_only=True)
    assert ckpt["kind"] == "mappo" and ckpt["num_agents"] == 2 and ckpt["frames"] == 48
    assert ckpt["config"]["init"] == str(amp_run)
    with pytest.raises(FileExistsError):
        MappoTrainer(preset("tiny", env_kwargs=dict(ENV)), out)
    # evaluation: paper-format rows for two and four agents from the same shared actor
    capsys.readouterr()
    assert main(["evaluate", str(out), "--episodes", "2", "--seeds", "2", "--num-agents", "2", "4"]) == 0
    text = capsys.readouterr().out
    assert "| Two Agent | CooHOI (MAPPO, ours) | [15,40] | [2,3] | 0 |" in text
    assert "| Four Agent | CooHOI (MAPPO, ours) |" in text
    assert (out / "eval.md").exists()


def test_from_scratch_and_noise_levels(tmp_path):
    tr = MappoTrainer(preset("tiny", env_kwargs=dict(ENV), seed=4), tmp_path / "s", tensorboard=False)
    assert tr.cfg.from_scratch
    tr.train(max_iterations=1, progress=False)
    # known outcomes: the target on the long box with both humanoids 6 m away (an untouched box
    # succeeds), then the target 8 m off (every episode fails)
    on_box = {"target_distance": (0.0, 0.0), "agent_distance": (6.0, 6.0)}
    rows = evaluate_mappo(tmp_path / "s", episodes=2, seeds=1, obs_noise=[0, 2], env_overrides=on_box,
                          progress=False)
    assert [r["Method"] for r in rows] == ["From Scratch"] * 2 and rows[1]["Obs. noise"] == "2"
    assert [r["Success Rate (%)"] for r in rows] == ["100.00", "100.00"]
    assert all(0.0 <= float(r["Precision (cm)"]) < 0.5 for r in rows)
    far = evaluate_mappo(tmp_path / "s", episodes=2, seeds=1, progress=False,
                         env_overrides={"target_distance": (8.0, 8.0), "agent_distance": (6.0, 6.0)})
    assert far[0]["Success Rate (%)"] == "0.00" and far[0]["Precision (cm)"] == "NAN"
    assert far[0]["Distance (m)"] == "8" and far[0]["Agent Number"] == "Two Agent"


def test_resume_continues_exactly(tmp_path, amp_run):
    kw = dict(init=str(amp_run), checkpoint_every=2, total_frames=10_000, env_kwargs=dict(ENV), seed=7)
    a = MappoTrainer(preset("tiny", **kw), tmp_path / "a", tensorboard=False)
    a.train(max_iterations=3, progress=False, save_final=False)
    want = _params(a)
    b = MappoTrainer(preset("tiny", **kw), tmp_path / "b", tensorboard=False)
    b.train(max_iterations=3, progress=False, save_final=False)  # "killed" after 3: last checkpoint at 2
    del b
    c = MappoTrainer(preset("tiny", **kw), tmp_path / "b", resume=True, tensorboard=False)
    assert c.iteration_count == 2
    c.train(max_iterations=1, progress=False, save_final=False)
    got = _params(c)
    for k in want:
        assert torch.equal(got[k], want[k]), f"{k} differs after resume"
    ra = list(csv.DictReader(open(tmp_path / "a" / "metrics.csv")))[2]
    rc = list(csv.DictReader(open(tmp_path / "b" / "metrics.csv")))[2]
    for k in ("reward/total", "agent1/reward/total", "disc/loss", "ppo/loss_critic"):
        assert ra[k] == rc[k]


def test_exploration_log_std_sets_the_shared_actors_sigma(tmp_path):
    """MAPPO's actor is AMP's PolicyNet: exploration_log_std reaches it as it does AMP's."""
    tr = MappoTrainer(preset("tiny", env_kwargs=dict(ENV), seed=4, exploration_log_std=-3.7), None, tensorboard=False)
    assert torch.equal(tr.policy.log_std, torch.full_like(tr.policy.log_std, -3.7))
    default = MappoTrainer(preset("tiny", env_kwargs=dict(ENV), seed=4), None, tensorboard=False)
    assert torch.equal(default.policy.log_std, torch.full_like(default.policy.log_std, default.cfg.net.log_std_init))

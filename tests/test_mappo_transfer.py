"""MAPPO networks: AMP → MAPPO transfer is exact, one actor serves every agent, CTDE inputs, critic warm-up."""

import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("torchrl")

from tensordict import TensorDict  # noqa: E402
from torchrl.envs.utils import ExplorationType, set_exploration_type  # noqa: E402

from coohoi_baselines.amp.config import preset as amp_preset  # noqa: E402
from coohoi_baselines.amp.evaluate import load_policy  # noqa: E402
from coohoi_baselines.amp.trainer import AmpTrainer  # noqa: E402
from coohoi_baselines.common.checkpoint import load_checkpoint  # noqa: E402
from coohoi_baselines.mappo.config import preset  # noqa: E402
from coohoi_baselines.mappo.trainer import MappoTrainer  # noqa: E402

ENV = {"max_episode_steps": 6, "agent_distance": (2.0, 3.0), "target_distance": (2.0, 3.0)}


@pytest.fixture(scope="module")
def amp_run(tmp_path_factory):
    """A tiny AMP run whose actor differs from the MAPPO tiny preset's ((24, 24) vs (32,))."""
    out = tmp_path_factory.mktemp("amp")
    net = {"actor_hidden": (24, 24), "disc_hidden": (20,)}
    cfg = amp_preset("tiny", seed=5, env_kwargs={"max_episode_steps": 6}, net=net)
    tr = AmpTrainer(cfg, out, tensorboard=False)
    tr.train(max_iterations=2, progress=False)
    return out


def _td(obs, state=None):
    B, N, _ = obs.shape
    state = obs.reshape(B, -1) if state is None else state
    return TensorDict({"humanoid": TensorDict({"observation": obs}, batch_size=(B, N)), "state": state},
                      batch_size=(B,))


def test_single_agent_transfer_is_bit_exact(amp_run):
    ckpt = load_checkpoint(amp_run)
    amp_policy, amp_actor = load_policy(ckpt)
    tr = MappoTrainer(preset("tiny", num_agents=1, object="box", init=str(amp_run), env_kwargs=dict(ENV)))
    assert tr.cfg.net.actor_hidden == (24, 24) and tr.cfg.net.disc_hidden == (20,)  # adopted from the checkpoint
    for k, v in ckpt["models"]["policy"].items():
        assert torch.equal(tr.policy.state_dict()[k], v), k
    tr.policy.eval()
    obs = tr.collector.env.reset().get(("humanoid", "observation"))  # real observations (B, 1, 298)
    obs = torch.cat((obs, obs + torch.randn_like(obs)))
    with set_exploration_type(ExplorationType.DETERMINISTIC):
        a = tr.actor(_td(obs.clone()))
        b = amp_actor(_td(obs.clone()))
    assert torch.equal(a["humanoid", "action"], b["humanoid", "action"])
    assert torch.equal(a["humanoid", "loc"], b["humanoid", "loc"])
    # and the discriminator continues from the AMP one
    for k, v in ckpt["models"]["discriminator"].items():
        assert torch.equal(tr.disc.state_dict()[k], v), k


def test_init_from_a_shipped_policy_file_acts_like_it(amp_run, tmp_path):
    """`coohoi train mappo --init POLICY`: the policy file's actor (normaliser included, sample
    count kept) starts the shared actor; the discriminator, which a file lacks, starts fresh."""
    from coohoi_baselines import pretrained

    ckpt = load_checkpoint(amp_run)
    path = pretrained.export(ckpt, tmp_path / "p.pt", "p", {}, {"command": "test"})
    tr = MappoTrainer(preset("tiny", init=str(path), env_kwargs=dict(ENV)))
    assert tr.cfg.net.actor_hidden == (24, 24)
    assert float(tr.policy.obs_norm.count) == float(ckpt["models"]["policy"]["obs_norm.count"]) > 0
    shipped = pretrained.load(path)
    obs = tr.collector.env.reset().get(("humanoid", "observation"))  # (B, 2, 298)
    obs = torch.cat((obs, obs + torch.randn_like(obs)))
    with set_exploration_type(ExplorationType.DETERMINISTIC):
        a = tr.actor(_td(obs.clone()))["humanoid", "action"].clamp(-1, 1)
    torch.testing.assert_close(a, shipped(obs.reshape(-1, obs.shape[-1])).reshape(a.shape), rtol=1e-4, atol=1e-5)
    # no discriminator in the file: a fresh one of the preset's shape, not the AMP run's (20,)
    assert tr.cfg.net.disc_hidden == preset("tiny").net.disc_hidden != (20,)
    assert tr.disc.mlp[0].out_features == preset("tiny").net.disc_hidden[0]
    from coohoi_envs.cli import main

    assert main(["train", "mappo", "--init", str(tmp_path / "nothing.pt"), "--preset", "tiny",
                 "--out", str(tmp_path / "m")]) == 2


def test_one_parameter_set_serves_all_agents_and_ctde_inputs(amp_run):
    tr = MappoTrainer(preset("tiny", init=str(amp_run), env_kwargs=dict(ENV)))
    assert tr.n_agents == 2
    assert list(tr.actor.in_keys) == [("humanoid", "observation")]  # no global state for the actor
    assert set(tr.critic.in_keys) == {("humanoid", "observation"), "state"}
    torch.manual_seed(0)
    obs = torch.randn(3, 2, 298)
    obs[:, 1] = obs[:, 0]  # identical observations → identical actions (same weights)
    with set_exploration_type(ExplorationType.DETERMINISTIC), torch.no_grad():
        loc = tr.actor(_td(obs.clone()))["humanoid", "loc"]
        # (rows of one batched matmul may differ in the last bit: compare to float32 round-off)
        assert torch.allclose(loc[:, 0], loc[:, 1], rtol=0, atol=1e-6)
        assert torch.allclose(loc[:, 0], tr.policy(obs[:, 0])[0], rtol=0, atol=1e-6)
        # agent i's action depends only on agent i's observation
        obs2 = obs.clone()
        obs2[:, 1] += 1.0
        loc2 = tr.actor(_td(obs2))["humanoid", "loc"]
        assert torch.allclose(loc2[:, 0], loc[:, 0], rtol=0, atol=1e-6)
        assert not torch.allclose(loc2[:, 1], loc[:, 1], rtol=0, atol=1e-4)
        # the critic sees the global state: agent 1's part of it moves agent 0's value
        v = tr.critic(_td(obs.clone()))["humanoid", "state_value"]
        assert v.shape == (3, 2, 1)
        state = obs.reshape(3, -1).clone()
        state[:, 298:] += 1.0
        v2 = tr.critic(_td(obs.clone(), state))["humanoid", "state_value"]
        assert not torch.allclose(v2[:, 0], v[:, 0])


def test_critic_warmup_leaves_the_actor_untouched(amp_run):
    tr = MappoTrainer(preset("tiny", init=str(amp_run), critic_warmup_iters=2, env_kwargs=dict(ENV)))
    actor0 = {k: v.clone() for k, v in tr.policy.state_dict().items()}
    critic0 = {k: v.clone() for k, v in tr.value.state_dict().items()}
    for _ in range(2):
        m = tr.iteration()
        assert m["train/actor_trains"] == 0.0
    assert all(torch.equal(tr.policy.state_dict()[k], v) for k, v in actor0.items())  # incl. obs_norm
    assert any(not torch.equal(tr.value.state_dict()[k], v) for k, v in critic0.items())
    m = tr.iteration()
    assert m["train/actor_trains"] == 1.0
    assert any(not torch.equal(tr.policy.state_dict()[k], v) for k, v in actor0.items())


def test_ablation_switches(amp_run):
    from coohoi_baselines.mappo.ablations import motion_library

    tr = MappoTrainer(preset("tiny", init=str(amp_run), no_stand_point=True, no_dynamics_obs=True,
                             no_reverse_walk=True, env_kwargs=dict(ENV)))
    cfg = tr.env.core.cfg  # the env carries the ablations out
    assert (cfg.use_stand_point, cfg.whole_object_obs, cfg.face_backward) == (False, True, False)
    names = tr.motion.clip_names if not callable(tr.motion.clip_names) else tr.motion.clip_names()
    assert not any("backward" in n for n in names) and "walk_forward" in names
    assert len(names) == len(motion_library().clip_names if not callable(motion_library().clip_names)
                             else motion_library().clip_names()) - 2
    tr.iteration()  # trains with all switches on

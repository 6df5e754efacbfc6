"""AMP objective pieces against hand computations on fixed inputs; presets match the paper."""

import math

import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("torchrl")
import torch.nn.functional as F  # noqa: E402

from coohoi_baselines.amp.config import AmpConfig, parse_assignments, preset  # noqa: E402
from coohoi_baselines.amp.discriminator import discriminator_loss, gradient_penalty, style_reward  # noqa: E402
from coohoi_baselines.common.networks import Discriminator, NetConfig  # noqa: E402
from coohoi_baselines.common.normalization import RunningNorm  # noqa: E402


def test_style_reward_formula():
    logits = torch.tensor([0.0, 2.0, -3.0, 20.0])
    got = style_reward(logits, scale=2.0)
    want = []
    for l in logits.tolist():
        d = 1.0 / (1.0 + math.exp(-l))
        want.append(-math.log(max(1.0 - d, 1e-4)) * 2.0)
    assert got.tolist() == pytest.approx(want, rel=1e-5)
    assert got[0].item() == pytest.approx(2 * math.log(2), rel=1e-6)
    assert got[3].item() == pytest.approx(-2 * math.log(1e-4), rel=1e-6)  # the 1e-4 floor


def _hand_disc() -> Discriminator:
    disc = Discriminator(2, NetConfig(disc_hidden=(2,), activation="relu"))
    with torch.no_grad():
        disc.mlp[0].weight.copy_(torch.tensor([[1.0, 2.0], [3.0, -1.0]]))
        disc.mlp[0].bias.zero_()
        disc.mlp[2].weight.copy_(torch.tensor([[0.5, -2.0]]))
        disc.mlp[2].bias.zero_()
    return disc


def test_gradient_penalty_matches_hand_computation():
    disc = _hand_disc()
    x = torch.tensor([[1.0, 1.0], [1.0, -1.0]])
    # x1: both units active, grad = 0.5*[1,2] - 2*[3,-1] = [-5.5, 3] -> 39.25
    # x2: only unit 2 active,  grad = -2*[3,-1] = [-6, 2]            -> 40
    assert gradient_penalty(disc, x).item() == pytest.approx((39.25 + 40.0) / 2)


def test_discriminator_loss_matches_hand_computation():
    disc = _hand_disc()
    disc.amp_norm = RunningNorm(2, eps=0.0)  # identity normalisation (mean 0, var 1)
    motion = torch.tensor([[1.0, 1.0], [1.0, -1.0]])
    policy = torch.tensor([[0.0, 1.0]])
    out = discriminator_loss(disc, motion, policy, w_gp=5.0, w_logit=0.01, w_decay=1e-4)
    # logits: motion x1 pre=(3,2) -> 1.5-4 = -2.5; x2 pre=(-1,4) -> -8; policy pre=(2,-1) -> 1.0
    bce_m = (F.softplus(torch.tensor(2.5)) + F.softplus(torch.tensor(8.0))).item() / 2  # -log sigmoid(l)
    bce_p = F.softplus(torch.tensor(1.0)).item()  # -log(1 - sigmoid(1))
    logit_reg = 0.25 + 4.0
    decay = (1 + 4 + 9 + 1) + logit_reg
    want = 0.5 * (bce_m + bce_p) + 5.0 * 39.625 + 0.01 * logit_reg + 1e-4 * decay
    assert out.bce_motion.item() == pytest.approx(bce_m, rel=1e-6)
    assert out.bce_policy.item() == pytest.approx(bce_p, rel=1e-6)
    assert out.logit_reg.item() == pytest.approx(logit_reg)
    assert out.weight_decay.item() == pytest.approx(decay)
    assert out.loss.item() == pytest.approx(want, rel=1e-6)
    assert out.acc_motion.item() == 0.0 and out.acc_policy.item() == 0.0


def test_discriminator_loss_gradients_are_those_of_separate_forwards():
    """The loss runs one forward over motion and policy rows; its parameter gradients are those of
    the objective written out with a forward each and the penalty's own."""
    torch.manual_seed(0)
    cfg = NetConfig(disc_hidden=(16, 8))
    disc = Discriminator(6, cfg)
    disc.amp_norm.update(torch.randn(50, 6) * 2 + 1)
    motion, policy = torch.randn(7, 6), torch.randn(5, 6)
    out = discriminator_loss(disc, motion, policy, w_gp=5.0, w_logit=0.01, w_decay=1e-4)
    got = torch.autograd.grad(out.loss, list(disc.parameters()))
    lm, lp = disc(motion), disc(policy)
    want_loss = (0.5 * (F.binary_cross_entropy_with_logits(lm, torch.ones_like(lm))
                        + F.binary_cross_entropy_with_logits(lp, torch.zeros_like(lp)))
                 + 5.0 * gradient_penalty(disc, disc.amp_norm(motion))
                 + 0.01 * disc.logit_weights().square().sum() + 1e-4 * sum(w.square().sum() for w in disc.all_weights()))
    want = torch.autograd.grad(want_loss, list(disc.parameters()))
    assert out.loss.item() == pytest.approx(want_loss.item(), rel=1e-6)
    for g, w in zip(got, want):
        torch.testing.assert_close(g, w, rtol=1e-5, atol=1e-6)
    assert discriminator_loss(disc, motion, policy, w_gp=0.0).grad_penalty.item() == 0.0


def test_running_norm_matches_batch_statistics():
    torch.manual_seed(0)
    x = torch.randn(1000, 3) * torch.tensor([1.0, 5.0, 0.1]) + 2.0
    n = RunningNorm(3)
    for chunk in x.split(137):
        n.update(chunk)
    assert torch.allclose(n.mean, x.double().mean(0), atol=1e-9)
    assert torch.allclose(n.var, x.double().var(0, unbiased=False), atol=1e-9)
    assert int(n.count) == 1000


def test_presets_and_overrides():
    paper = preset("paper")
    assert (paper.lr, paper.horizon, paper.gamma, paper.lmbda, paper.clip_epsilon) == (2e-5, 32, 0.99, 0.95, 0.2)
    assert (paper.ppo_minibatch, paper.amp_minibatch, paper.num_envs) == (16384, 4096, 4096)
    assert paper.net.actor_hidden == (1024, 1024, 512) and paper.net.disc_hidden == (1024, 1024, 512)
    assert (paper.task_reward_weight, paper.style_reward_weight, paper.style_reward_scale) == (0.5, 0.5, 2.0)
    assert (paper.disc_grad_penalty, paper.disc_logit_reg, paper.disc_weight_decay, paper.amp_obs_steps) == \
        (5.0, 0.01, 1e-4, 2)
    cpu = preset("cpu")
    assert cpu.num_envs == 64 and max(cpu.net.actor_hidden) <= 512
    cfg = preset("cpu", **parse_assignments(["lr=3e-4", "net.actor_hidden=64,64", "bf16=True"]))
    assert cfg.lr == 3e-4 and cfg.net.actor_hidden == (64, 64) and cfg.bf16
    assert AmpConfig.from_dict(cfg.to_dict()) == cfg
    with pytest.raises(ValueError):
        preset("cpu", horizon=0)
    with pytest.raises(ValueError):
        preset("nope")

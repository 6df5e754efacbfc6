"""Networks shared by the AMP and MAPPO trainers: actor, critic, discriminator (plain ``nn.Module``)
and their TorchRL wrappers (``ProbabilisticActor``, ``ValueOperator``).

The actor's architecture and its state-dict keys are the contract between the single-agent AMP
checkpoint and the cooperative MAPPO actor (one parameter set shared by every agent): build both
with ``PolicyNet(obs_dim, act_dim, NetConfig)`` and ``policy.load_state_dict(ckpt["models"]["policy"])``.
"""

from __future__ import annotations

from contextlib import contextmanager
from dataclasses import dataclass
from typing import Callable, Iterator, Optional, Sequence

import numpy as np
import torch
from tensordict import NestedKey, TensorDictBase
from tensordict.nn import TensorDictModuleBase
from torch import nn
from torchrl.modules import IndependentNormal, ProbabilisticActor, TanhNormal, ValueOperator

from .normalization import RunningNorm, RunningValueNorm  # noqa: F401  (re-exported)

ACTIVATIONS = {"relu": nn.ReLU, "elu": nn.ELU, "tanh": nn.Tanh, "silu": nn.SiLU}
DISTRIBUTIONS = ("normal", "tanh_normal")


def _joint_mask(act_dim: int, joints: tuple[str, ...], what: str) -> np.ndarray:
    from coohoi_envs.humanoid import DOF_NAMES, NUM_DOF

    if act_dim != NUM_DOF:
        raise ValueError(f"{what} needs the humanoid's {NUM_DOF} actions, got act_dim={act_dim}")
    return np.array([any(j in n for j in joints) for n in DOF_NAMES])


def leg_mask(act_dim: int, what: str = "a standing init_action") -> np.ndarray:
    """(28,) bool: the humanoid's hip, knee and ankle actions (``what`` names the caller in the error)."""
    return _joint_mask(act_dim, ("hip", "knee", "ankle"), what)


def arm_mask(act_dim: int, what: str = "exploration_arm_log_std") -> np.ndarray:
    """(28,) bool: the humanoid's shoulder and elbow actions (``what`` names the caller in the error)."""
    return _joint_mask(act_dim, ("shoulder", "elbow"), what)


def _standing_action(act_dim: int, legs_only: bool = False) -> torch.Tensor:
    from coohoi_envs.humanoid import standing_action

    mask = leg_mask(act_dim)
    a = standing_action()
    if legs_only:
        a = a * mask.astype(np.float32)
    return torch.as_tensor(a)


# the actor's initial mean action (its output bias): "zero" (AMP/ASE: knees and elbows bent ≈ 80°,
# the middle of their range); "standing": the default standing pose's PD targets, so that the
# first policy stands; "standing_legs": standing legs, AMP's zero elsewhere — the elbows stay bent,
# as holding starts need them (session 7: "standing" dropped the box from holding starts)
INIT_ACTIONS = {"zero": lambda act_dim: torch.zeros(act_dim), "standing": _standing_action,
                "standing_legs": lambda act_dim: _standing_action(act_dim, legs_only=True)}


@dataclass
class NetConfig:
    """Network sizes and the action distribution (plain data: stored in checkpoints)."""

    actor_hidden: tuple[int, ...] = (1024, 1024, 512)
    critic_hidden: tuple[int, ...] = (1024, 1024, 512)
    disc_hidden: tuple[int, ...] = (1024, 1024, 512)
    activation: str = "relu"
    distribution: str = "normal"  # "normal" (AMP's Gaussian, actions clipped by the env) | "tanh_normal"
    log_std_init: float = -2.9  # AMP/ASE: sigma = exp(-2.9) ~ 0.055, fixed
    learn_log_std: bool = False
    # the legs' (hip, knee, ankle) log-std, None: log_std_init. AMP's sigma 0.055 alone topples a
    # standing humanoid in 2.1 s (docs/benchmarks.md, session 7); 0.005 keeps it up for 10 s
    leg_log_std: Optional[float] = None
    obs_clip: float = 5.0  # normalised observations are clipped to +-obs_clip
    init_action: str = "zero"  # the actor's initial mean action: a key of INIT_ACTIONS

    def __post_init__(self) -> None:
        for name in ("actor_hidden", "critic_hidden", "disc_hidden"):
            sizes = tuple(int(h) for h in getattr(self, name))
            if not sizes or min(sizes) < 1:
                raise ValueError(f"{name} must be a non-empty list of positive sizes, got {getattr(self, name)!r}")
            setattr(self, name, sizes)
        if self.activation not in ACTIVATIONS:
            raise ValueError(f"activation={self.activation!r}; choose one of {sorted(ACTIVATIONS)}")
        if self.distribution not in DISTRIBUTIONS:
            raise ValueError(f"distribution={self.distribution!r}; choose one of {DISTRIBUTIONS}")
        if self.init_action not in INIT_ACTIONS:
            raise ValueError(f"init_action={self.init_action!r}; choose one of {sorted(INIT_ACTIONS)}")


def build_mlp(in_dim: int, hidden: Sequence[int], out_dim: int, activation: str = "relu") -> nn.Sequential:
    """Linear-activation stack ending in a linear layer of ``out_dim`` (no output activation)."""
    layers: list[nn.Module] = []
    d = in_dim
    for h in hidden:
        layers += [nn.Linear(d, h), ACTIVATIONS[activation]()]
        d = h
    layers.append(nn.Linear(d, out_dim))
    return nn.Sequential(*layers)


class PolicyNet(nn.Module):
    """obs → (loc, scale): normaliser, MLP, and a state-independent log-std (fixed or learned)."""

    def __init__(self, obs_dim: int, act_dim: int, cfg: NetConfig, obs_norm: Optional[RunningNorm] = None) -> None:
        super().__init__()
        self.obs_norm = obs_norm if obs_norm is not None else RunningNorm(obs_dim, clip=cfg.obs_clip)
        self.mlp = build_mlp(obs_dim, cfg.actor_hidden, act_dim, cfg.activation)
        nn.init.uniform_(self.mlp[-1].weight, -0.01, 0.01)  # small initial actions (AMP/ASE)
        bias = INIT_ACTIONS[cfg.init_action](act_dim)
        if cfg.distribution == "tanh_normal":  # the mean is squashed: start from its pre-image
            bias = torch.atanh(bias.clamp(-0.999, 0.999))
        with torch.no_grad():
            self.mlp[-1].bias.copy_(bias)
        log_std = torch.full((act_dim,), float(cfg.log_std_init))
        if cfg.leg_log_std is not None:
            log_std[torch.as_tensor(leg_mask(act_dim, "leg_log_std"))] = float(cfg.leg_log_std)
        self.log_std = nn.Parameter(log_std, requires_grad=cfg.learn_log_std)
        self._means: Optional[list[torch.Tensor]] = None
        # (raw obs, scale) -> scale: a state-dependent σ read from the observation, so the PPO loss
        # recomputes the rollout's (amp.reach_explore); not a parameter, set by the trainer
        self.scale_rule: Optional[Callable[[torch.Tensor, torch.Tensor], torch.Tensor]] = None

    def forward(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        # always float32, also under the trainer's bf16 autocast: bf16 means moved the PPO ratio by
        # up to 3e-2 on a cpu-preset batch (tests/test_trainer_speed.py holds it to 1e-3)
        with torch.autocast(obs.device.type, enabled=False):
            loc = self.mlp(self.obs_norm(obs.float())).float()
        if self._means is not None:
            self._means.append(loc)
        scale = self.log_std.exp().expand_as(loc)
        if self.scale_rule is not None:
            scale = self.scale_rule(obs, scale)
        return loc, scale

    @contextmanager
    def recording_means(self) -> Iterator[list[torch.Tensor]]:
        """Collect the means (with their graph) of the forward calls made inside the block, so a
        loss can add terms on the means TorchRL's PPO loss computed without a second forward."""
        self._means = []
        try:
            yield self._means
        finally:
            self._means = None


class ValueNet(nn.Module):
    """input → value in reward units: the MLP predicts the *normalised* value, which the value
    normaliser maps back (``value_norm.denormalize``); the PPO loss regresses in normalised space.
    ``value_norm=None`` (no value normalisation): the MLP predicts the value directly."""

    def __init__(self, in_dim: int, cfg: NetConfig, in_norm: Optional[RunningNorm] = None,
                 value_norm: Optional[RunningValueNorm] = None) -> None:
        super().__init__()
        self.in_norm = in_norm if in_norm is not None else RunningNorm(in_dim, clip=cfg.obs_clip)
        self.mlp = build_mlp(in_dim, cfg.critic_hidden, 1, cfg.activation)
        self.value_norm = value_norm

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        v = self.mlp(self.in_norm(x)).float()
        return v if self.value_norm is None else self.value_norm.denormalize(v)


class Discriminator(nn.Module):
    """Stacked AMP features (K·105) → logit of "this transition comes from the motion data"."""

    def __init__(self, in_dim: int, cfg: NetConfig, amp_norm: Optional[RunningNorm] = None) -> None:
        super().__init__()
        self.amp_norm = amp_norm if amp_norm is not None else RunningNorm(in_dim, clip=cfg.obs_clip)
        self.mlp = build_mlp(in_dim, cfg.disc_hidden, 1, cfg.activation)
        nn.init.uniform_(self.mlp[-1].weight, -1.0, 1.0)  # ASE initialises the logit layer this way
        nn.init.zeros_(self.mlp[-1].bias)

    def logits_normalised(self, x_norm: torch.Tensor) -> torch.Tensor:
        """Logits of already-normalised features (the gradient penalty differentiates w.r.t. these)."""
        return self.mlp(x_norm).float().squeeze(-1)

    def forward(self, amp: torch.Tensor) -> torch.Tensor:
        return self.logits_normalised(self.amp_norm(amp))

    def logit_weights(self) -> torch.Tensor:
        """The last layer's weights (logit regularisation)."""
        return self.mlp[-1].weight

    def all_weights(self) -> list[torch.Tensor]:
        """Every linear layer's weight matrix (weight decay)."""
        return [m.weight for m in self.mlp if isinstance(m, nn.Linear)]


class PolicyModule(TensorDictModuleBase):
    """``policy`` reading ``obs_key`` and writing its (loc, scale) to ``loc_key`` / ``scale_key``.

    What ``TensorDictModule(policy, in_keys, out_keys)`` does, with the outputs set directly:
    tensordict 0.14's ``TensorDictModule`` passes each output through ``TensorDict.from_any``, which
    for a plain tensor ends in ``importlib.util.find_spec("pandas")``, a search of ``sys.path`` on
    every call where pandas is not installed (~80 µs an output, loaded core). The actor runs once
    per collection step, so this is collection's overhead, not the env's (issue 15). The wrapped
    net stays at ``.module``, as in ``TensorDictModule``, so state-dict keys are unchanged.
    """

    def __init__(self, policy: nn.Module, obs_key: NestedKey, loc_key: NestedKey, scale_key: NestedKey) -> None:
        super().__init__()
        self.module = policy
        self.in_keys, self.out_keys = [obs_key], [loc_key, scale_key]

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        loc, scale = self.module(tensordict.get(self.in_keys[0]))
        tensordict.set(self.out_keys[0], loc)
        tensordict.set(self.out_keys[1], scale)
        return tensordict


def make_actor(policy: PolicyNet, obs_key=("humanoid", "observation"), action_key=("humanoid", "action"),
               distribution: str = "normal") -> ProbabilisticActor:
    """TorchRL actor: writes ``action``, ``loc``, ``scale`` and ``action_log_prob`` beside ``action_key``."""
    prefix = action_key[:-1] if isinstance(action_key, tuple) else ()
    loc_key, scale_key = prefix + ("loc",), prefix + ("scale",)
    module = PolicyModule(policy, obs_key, loc_key, scale_key)
    dist = IndependentNormal if distribution == "normal" else TanhNormal
    kwargs = {"tanh_loc": False} if distribution == "normal" else {"low": -1.0, "high": 1.0}
    return ProbabilisticActor(
        module, in_keys={"loc": loc_key, "scale": scale_key}, out_keys=[action_key],
        distribution_class=dist, distribution_kwargs=kwargs, return_log_prob=True,
        log_prob_key=prefix + ("action_log_prob",),
    )


def make_critic(value: ValueNet, in_key=("humanoid", "observation"),
                value_key=("humanoid", "state_value")) -> ValueOperator:
    """TorchRL critic writing the (reward-unit) value to ``value_key``."""
    return ValueOperator(value, in_keys=[in_key], out_keys=[value_key])

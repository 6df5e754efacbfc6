"""Typed MAPPO configuration (CooHOI stage 2) with presets ``paper``, ``cpu``, ``tiny``.

``MappoConfig`` extends ``AmpConfig``: the PPO, AMP and network fields keep their meaning (the
style reward continues during cooperation with the same w_G / w_S), and the cooperative fields
say how many agents carry which object, where the shared actor and the discriminator come from
(``init``), how long the new centralised critic warms up, and which ablation switches are on.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ..amp.config import ACTOR_NET_FIELDS, AmpConfig, adopt_checkpoint_config, fast_bf16
from ..amp.config import preset as amp_preset
from ..common.networks import NetConfig


@dataclass
class MappoConfig(AmpConfig):
    """MAPPO with parameter sharing and a centralised critic, initialised from the single-agent skill.

    ``env_kwargs`` are ``CarryConfig`` overrides on top of ``COOP_DEFAULTS`` (15–40 kg long box,
    2–20 m) for ``num_agents > 1``.
    """

    env_id: str = "coohoi/coop_carry_v0"  # informational; the env is CoopCarryTorchEnv(num_agents, object)
    num_agents: int = 2
    object: str = "long_box"
    critic_input: str = "obs+state"  # V_i(o_i, s) ("obs+state", the paper's Eq. 4) or V(s) ("state")
    # ablations (paper §4.3 "Analysis of CooHOI Framework"); see docs/baselines.md for what each does here
    no_stand_point: bool = False  # env use_stand_point=False: walk to the nearest face, no stand-point obs
    no_dynamics_obs: bool = False  # env whole_object_obs=True: agents see the whole object, not their end box
    no_reverse_walk: bool = False  # env face_backward=False, and no backward clips for the discriminator

    def __post_init__(self) -> None:
        super().__post_init__()
        if not isinstance(self.num_agents, int) or self.num_agents < 1:
            raise ValueError(f"num_agents must be a positive int, got {self.num_agents!r}")
        if self.critic_input not in ("obs+state", "state"):
            raise ValueError(f"critic_input={self.critic_input!r}; choose 'obs+state' or 'state'")
        if self.anchor_coeff != 0:  # the MAPPO trainer builds no anchor (amp/anchor.py)
            raise ValueError(f"anchor_coeff={self.anchor_coeff!r}: the action anchor is AMP-only; leave it at 0 for MAPPO")
        if self.reach_explore_log_std is not None:  # the MAPPO trainer sets no scale rule (amp/reach_explore.py)
            raise ValueError(f"reach_explore_log_std={self.reach_explore_log_std!r} is AMP-only; leave it unset for MAPPO")

    @property
    def frames_per_iteration(self) -> int:
        """World-steps per iteration (each world step is ``num_agents`` agent transitions)."""
        return self.num_envs * self.horizon


def _paper() -> MappoConfig:
    # the paper: "the only difference between the multi-agent setting and the single-agent
    # setting during training is whether a pre-trained weight is loaded" -> the AMP paper sizes
    return MappoConfig(critic_warmup_iters=50)


def _cpu() -> MappoConfig:
    # [256,256] actor, [256,128] critic/discriminator: updates 0.34 s per 2048 frames on one core
    # against 0.71 s for [512,256] (docs/benchmarks.md), so training keeps pace with the physics
    net = NetConfig(actor_hidden=(256, 256), critic_hidden=(256, 128), disc_hidden=(256, 128))
    return MappoConfig(num_envs=64, horizon=32, num_epochs=2, ppo_minibatch=1024, amp_minibatch=512, lr=1e-4,
                       replay_size=32768, total_frames=500_000, checkpoint_every=25, critic_warmup_iters=10, net=net,
                       bf16=fast_bf16())


def _tiny() -> MappoConfig:
    net = NetConfig(actor_hidden=(32,), critic_hidden=(32,), disc_hidden=(32,))
    return MappoConfig(num_envs=2, horizon=8, num_epochs=2, ppo_minibatch=8, amp_minibatch=16, lr=1e-3,
                       replay_size=256, total_frames=2 * 8 * 3, checkpoint_every=1, critic_warmup_iters=1, net=net)


PRESETS = {"paper": _paper, "cpu": _cpu, "tiny": _tiny}


def preset(name: str, **overrides: Any) -> MappoConfig:
    """A MAPPO preset's config with field overrides (as ``amp.config.preset``)."""
    return amp_preset(name, PRESETS, **overrides)


__all__ = ["ACTOR_NET_FIELDS", "MappoConfig", "PRESETS", "adopt_checkpoint_config", "preset"]

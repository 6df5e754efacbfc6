"""Typed MAPPO configuration (CooHOI stage 2) with presets ``paper``, ``cpu``, ``tiny``.

``MappoConfig`` extends ``AmpConfig``: the PPO, AMP and network fields keep their meaning (the
style reward continues during cooperation with the same w_G / w_S), and the cooperative fields
say how many agents carry which object, where the shared actor and the discriminator come from
(``init``), how long the new centralised critic warms up, and which ablation switches are on.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

from ..amp.config import AmpConfig, fast_bf16
from ..amp.config import preset as amp_preset
from ..common.networks import NetConfig

# network fields that must equal the initialising checkpoint's, so its actor loads unchanged
ACTOR_NET_FIELDS = ("actor_hidden", "activation", "distribution", "log_std_init", "leg_log_std", "learn_log_std", "obs_clip",
                    "disc_hidden")


@dataclass
class MappoConfig(AmpConfig):
    """MAPPO with parameter sharing and a centralised critic, initialised from the single-agent skill.

    ``env_kwargs`` are ``CarryConfig`` overrides on top of ``COOP_DEFAULTS`` (15–40 kg long box,
    2–20 m) for ``num_agents > 1``.
    """

    env_id: str = "coohoi/coop_carry_v0"  # informational; the env is CoopCarryTorchEnv(num_agents, object)
    num_agents: int = 2
    object: str = "long_box"
    init: str = "none"  # AMP (or MAPPO) run directory / checkpoint, or "none" (from scratch)
    critic_warmup_iters: int = 0  # critic-only updates before the actor (and its obs normaliser) train
    critic_input: str = "obs+state"  # V_i(o_i, s) ("obs+state", the paper's Eq. 4) or V(s) ("state")
    # ablations (paper §4.3 "Analysis of CooHOI Framework"); see docs/baselines.md for what each does here
    no_stand_point: bool = False  # env use_stand_point=False: walk to the nearest face, no stand-point obs
    no_dynamics_obs: bool = False  # env whole_object_obs=True: agents see the whole object, not their end box
    no_reverse_walk: bool = False  # env face_backward=False, and no backward clips for the discriminator

    def __post_init__(self) -> None:
        super().__post_init__()
        if not isinstance(self.num_agents, int) or self.num_agents < 1:
            raise ValueError(f"num_agents must be a positive int, got {self.num_agents!r}")
        if not isinstance(self.critic_warmup_iters, int) or self.critic_warmup_iters < 0:
            raise ValueError(f"critic_warmup_iters must be an int >= 0, got {self.critic_warmup_iters!r}")
        if self.critic_input not in ("obs+state", "state"):
            raise ValueError(f"critic_input={self.critic_input!r}; choose 'obs+state' or 'state'")
        self.init = str(self.init) if self.init else "none"

    @property
    def from_scratch(self) -> bool:
        return self.init.lower() == "none"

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


def adopt_checkpoint_config(cfg: MappoConfig, src: dict[str, Any]) -> MappoConfig:
    """``cfg`` with the actor/discriminator architecture and ``amp_obs_steps`` of the checkpoint config ``src``.

    The actor and the discriminator are loaded unchanged, so their shapes come from the
    checkpoint, whatever the preset says; the critic (new: its input is the global state) keeps
    the preset's ``critic_hidden``.
    """
    src_net = src.get("net", {})
    net = replace(cfg.net, **{k: (tuple(v) if isinstance(v, list) else v)
                              for k, v in src_net.items() if k in ACTOR_NET_FIELDS})
    return replace(cfg, net=net, amp_obs_steps=int(src.get("amp_obs_steps", cfg.amp_obs_steps)))

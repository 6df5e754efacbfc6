"""The MAPPO trainer (CooHOI stage 2): collect → style reward → per-agent GAE → PPO + discriminator.

Read ``iteration()`` top to bottom (the structure of ``amp.trainer`` and of TorchRL's
``mappo_ippo.py``). Differences from the AMP trainer:

- N agents per world share one actor (``PolicyNet``, the AMP architecture: an AMP checkpoint's
  ``models.policy`` loads into it unchanged, observation normaliser included);
- the critic is centralised (``CentralValue`` on the global ``"state"``), new, and warmed up:
  for ``critic_warmup_iters`` iterations only the critic (and its normalisers) learns, the actor
  and its observation normaliser stay exactly as loaded;
- GAE runs per agent on ``("humanoid", "reward")`` (B, T, N, 1) with per-agent values;
- the discriminator starts from the AMP checkpoint and scores every agent's AMP features; it
  trains on motion-library samples vs all agents' transitions;
- ablation switches (``ablations.py``) mask observations, drop backward clips and make the face
  reward forward-only.

The discriminator step, the progress-bar loop and checkpoint writing are inherited from
``AmpTrainer`` (same names, same semantics); the checkpoint ``kind`` is ``"mappo"``.
"""

from __future__ import annotations

import json
import time
import warnings
from functools import partial
from pathlib import Path
from typing import Any, Callable, Optional

import torch
from tensordict import TensorDictBase

from coohoi_envs.faces.coop_common import TERM_KEYS
from coohoi_envs.humanoid import NUM_DOF
from coohoi_envs.terms.observations import AMP_FEATURE_DIM
from coohoi_envs.faces.torchrl_env import CoopCarryTorchEnv

from ..amp.trainer import INFO, AmpTrainer, load_init, load_init_models
from ..common.checkpoint import CHECKPOINT_NAME, load_checkpoint
from ..common.collect import GROUP
from ..common.device import resolve_device
from ..common.logger import RunLogger
from ..common.networks import Discriminator
from ..common.normalization import RunningValueNorm
from .ablations import env_switches, motion_library
from .config import MappoConfig
from .networks import CentralValue, build_policy, make_central_critic, make_shared_actor

OBS = (GROUP, "observation")


def make_coop_env(cfg: MappoConfig, num_worlds: Optional[int] = None, seed: Optional[int] = None,
                  **overrides: Any) -> CoopCarryTorchEnv:
    """The cooperative env of ``cfg`` (``COOP_DEFAULTS`` under ``cfg.env_kwargs`` for N > 1)."""
    kwargs = dict(cfg.env_kwargs)
    kwargs.update(env_switches(cfg.no_stand_point, cfg.no_dynamics_obs, cfg.no_reverse_walk))
    kwargs.update(overrides)
    num_agents = int(kwargs.pop("num_agents", cfg.num_agents))
    obj = kwargs.pop("object", cfg.object)
    return CoopCarryTorchEnv(num_worlds=num_worlds or cfg.num_envs, num_agents=num_agents, device=resolve_device(cfg.device),
                             seed=seed, object=obj, **kwargs)


class MappoTrainer(AmpTrainer):
    """MAPPO + AMP style reward on ``CoopCarryTorchEnv`` (N agents). ``out_dir=None`` trains without files."""

    KIND = "mappo"

    def _env_factory(self, num_worlds: int, seed: int, nthread: Optional[int] = None,
                     local: bool = False) -> Callable[[], Any]:
        return partial(make_coop_env, self.cfg, num_worlds, seed, nthread=nthread)

    def __init__(self, cfg: MappoConfig, out_dir: Optional[Path] = None, resume: bool = False,
                 tensorboard: bool = True) -> None:
        self.out_dir = None if out_dir is None else Path(out_dir)
        ckpt_path = self.checkpoint_path
        resuming = resume and ckpt_path is not None and ckpt_path.exists()
        if ckpt_path is not None and ckpt_path.exists() and not resume:
            raise FileExistsError(f"{ckpt_path} exists: pass resume=True (--resume) to continue, or pick a new --out")
        init_ckpt = None
        if not resuming:  # the single-agent skill: its shapes win over the preset's
            cfg, init_ckpt = load_init(cfg, resolve_device(cfg.device))
        self._setup_runtime(cfg)
        self.n_agents = self.env.n_agents
        self.motion = motion_library(cfg.motion_set, cfg.no_reverse_walk)
        obs_dim, amp_dim = self.env.core.obs_dim, cfg.amp_obs_steps * AMP_FEATURE_DIM

        # networks: the shared actor (own obs normaliser), the centralised critic, the discriminator
        self.policy = build_policy(obs_dim, NUM_DOF, cfg.net, self.device)
        value_norm = RunningValueNorm(shape=1) if cfg.normalize_value else None
        self.value = CentralValue(obs_dim, self.n_agents, cfg.net, cfg.critic_input, value_norm).to(self.device)
        self.disc = Discriminator(amp_dim, cfg.net).to(self.device)
        if init_ckpt is not None:
            load_init_models(init_ckpt, self.policy, self.disc)
        self.actor = make_shared_actor(self.policy, cfg.net.distribution)
        self.critic = make_central_critic(self.value)

        self._build_learning()
        self.iteration_count, self.frames = 0, 0
        self.logger: Optional[RunLogger] = None
        if resuming:
            self.load_state_dict(load_checkpoint(ckpt_path, map_location=self.device))
        self._set_exploration_sigma()
        if self.out_dir is not None:
            self.out_dir.mkdir(parents=True, exist_ok=True)
            (self.out_dir / "config.json").write_text(json.dumps(cfg.to_dict(), indent=2, default=str))
            self.logger = RunLogger(self.out_dir, self.iteration_count if resume else None, tensorboard)

    @property
    def checkpoint_path(self) -> Optional[Path]:
        return None if self.out_dir is None else self.out_dir / CHECKPOINT_NAME

    # ------------------------------------------------------------------ one update
    def iteration(self) -> dict[str, float]:
        """Collect one rollout; update critic (always), actor (after warm-up), discriminator, normalisers."""
        cfg = self.cfg
        train_actor = self.actor_trains
        t0 = time.perf_counter()
        td, amp, t_collect = self._rollout()

        stats, amp_policy, expert_seen = self._update(
            td, amp, lambda mb, st: self._mappo_step(mb, st, train_actor))

        # normalisers: fixed during the iteration, folded in after it (the actor's only once it trains)
        if train_actor:
            self.policy.obs_norm.update(td.get(OBS))
        self.value.update_input_norm(td.get(OBS), td.get("state"))
        if self.style_on:
            self.disc.amp_norm.update(torch.cat([amp_policy] + expert_seen))

        self.iteration_count += 1
        self.frames += cfg.frames_per_iteration
        dt = time.perf_counter() - t0
        m = self._metrics(td, stats, dt, t_collect)
        m["train/actor_trains"] = float(train_actor)
        return m

    def _mappo_step(self, mb: TensorDictBase, stats: dict[str, list[float]], train_actor: bool) -> None:
        with warnings.catch_warnings():
            # advantages are normalised jointly over the minibatch and all agents (shared actor): intended
            warnings.filterwarnings("ignore", message="You requested advantage normalization")
            out, extra = self._ppo_loss(mb)
        self._optimise(*self._ppo_total(out, extra, train_actor), out, stats)

    def _metrics(self, td: TensorDictBase, stats: dict[str, list[float]], dt: float, t_collect: float) -> dict:
        """Shared metrics (AMP's names: means over agents) plus ``agent{i}/...`` per agent."""
        m = super()._metrics(td, stats, dt, t_collect)
        info = td.get(INFO)
        for i in range(self.n_agents):
            for k in TERM_KEYS + ("reward_task",):
                m[f"agent{i}/reward/" + k.removeprefix("reward_")] = float(info.get(k)[..., i].mean())
            m[f"agent{i}/reward/style"] = float(td.get(("next", GROUP, "style_reward"))[..., i, :].mean())
            m[f"agent{i}/reward/total"] = float(td.get(("next", GROUP, "reward"))[..., i, :].mean())
        m["reward/task_used"] = float(td.get(("next", GROUP, "task_reward")).mean())
        m["time/frames_agent_steps"] = float(self.cfg.frames_per_iteration * self.n_agents)
        return m


__all__ = ["MappoTrainer", "make_coop_env"]

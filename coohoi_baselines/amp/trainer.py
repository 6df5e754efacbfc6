"""The AMP trainer: collect → style reward → GAE → PPO epochs + discriminator steps → normalisers.

Read top to bottom like CleanRL's or TorchRL's PPO examples: ``iteration()`` is one update.
All state needed to continue a run exactly (networks, optimisers, normalisers, replay buffer,
RNGs, the physics of every world and the collector's current observation) goes into one
checkpoint (``state_dict``), written atomically every ``checkpoint_every`` iterations.
"""

from __future__ import annotations

import copy
import json
import math
import time
from concurrent.futures import Future, ThreadPoolExecutor
from functools import partial
from pathlib import Path
from typing import Any, Callable, Optional

import numpy as np
import torch
from tensordict import TensorDictBase
from torchrl.data import LazyTensorStorage, ReplayBuffer
from torchrl.objectives.value import GAE

from coohoi_envs.config import START_TYPES, evaluation_kwargs
from coohoi_envs.faces.coop_common import TERM_KEYS
from coohoi_envs.cpus import usable_cpu_count
from coohoi_envs.step_result import REASONS
from coohoi_envs.terms.stage_metrics import INFO_KEYS as STAGE_KEYS
from coohoi_envs.terms.stage_metrics import STAGES, StageLimits
from coohoi_envs.humanoid import NUM_DOF
from coohoi_envs.motions import DEFAULT_MOTION_SET, MotionLibrary
from coohoi_envs.terms.observations import AMP_FEATURE_DIM

from ..common.bounds_loss import action_bounds_loss, replay_keep_mask
from ..common.checkpoint import CHECKPOINT_NAME, load_checkpoint, rng_state, save_checkpoint, set_rng_state
from ..common.collect import AMP_STACK_KEY, GROUP, NonFiniteError, RolloutCollector, check_finite
from ..common.multi_collect import MultiProcessCollector
from ..common.device import resolve_device
from ..common.envs import make_env
from ..common.logger import ProgressBar, RunLogger
from ..common.networks import Discriminator, PolicyNet, ValueNet, arm_mask, make_actor, make_critic
from ..common.normalization import RunningNorm, RunningValueNorm
from ..common.periodic_eval import BEST_NAME, EVAL_SETTINGS, SETTING_DEFAULTS, PeriodicEvaluator, eval_starts, is_better
from ..common.ppo import ValueNormClipPPOLoss, group_keys
from .config import AmpConfig, adopt_checkpoint_config
from .curriculum import START_KINDS, StartCurriculum
from .reach_explore import reach_exploration
from .discriminator import discriminator_loss, style_reward
from .anchor import ActionAnchor
from .lift_prior import NEAR_STAND_ROWS, LiftPrior, lift_prior_loss, near_stand_rows, near_target_rows, unlifted_walks

CHECKPOINT_FORMAT = "coohoi-checkpoint/1"
INFO = ("next", GROUP, "info")
# the lift prior's per-step targets (amp/lift_prior.py), set on the batch when lift_prior_coeff > 0
PRIOR_ACTION_KEY = (GROUP, "prior_action")
PRIOR_MASK_KEY = (GROUP, "prior_mask")
# the put-down prior's (LiftPrior.put_down), when put_prior_coeff > 0
PUT_ACTION_KEY = (GROUP, "put_prior_action")
PUT_MASK_KEY = (GROUP, "put_prior_mask")
# the action anchor's (amp/anchor.py), when anchor_coeff > 0
ANCHOR_ACTION_KEY = (GROUP, "anchor_action")
ANCHOR_MASK_KEY = (GROUP, "anchor_mask")


def eval_env_of(env_kwargs: Any) -> str:
    """The env the periodic evaluation plays, as canonical JSON: ``env_kwargs`` without the
    training-only fields and the two it sets itself (start mix, episode length)."""
    kw = {k: v for k, v in evaluation_kwargs(dict(env_kwargs)).items() if k not in ("start_mix", "max_episode_steps")}
    return json.dumps(kw, sort_keys=True, default=str)  # tuples are lists already; anything else by its text


def stage_metrics_of(td: TensorDictBase, done: torch.Tensor) -> dict[str, float]:
    """SPEC §6 stage metrics of the episodes that ended in a collected batch, overall and per start
    type: ``stages/<start>/<stage>`` (fraction of those episodes; NaN where none ended) and
    ``episodes/ended_<start>``; and ``approach/<start>``, the fraction that ended up, at the stand
    point (r_walk 1: within 0.2 m, or the box lifted). SPEC's "reached" also asks the root to be
    below 0.2 m/s for 0.5 s, which σ 0.055 exploration noise alone defeats (at the stand point
    the root jitters at 0.28 m/s median): "approach" is the training-noise-proof signal the
    approach curriculum widens on. Every key is present every iteration (fixed metrics.csv columns)."""
    start = td.get(INFO + ("start_type",))[..., 0][done].long()
    flags = {s: td.get(INFO + (k,))[..., 0][done] > 0 for s, k in zip(STAGES, STAGE_KEYS)}
    at_stand = (td.get(INFO + ("reward_walk",))[..., 0][done] >= 1.0 - 1e-6) & ~flags["fell"]
    m: dict[str, float] = {}
    for name, mask in [("all", torch.ones_like(start, dtype=torch.bool))] + [
            (t, start == i) for i, t in enumerate(START_TYPES)]:
        n = int(mask.sum())
        if name != "all":
            m[f"episodes/ended_{name}"] = n
        for s in STAGES:
            m[f"stages/{name}/{s}"] = float(flags[s][mask].float().mean()) if n else math.nan
        m[f"approach/{name}"] = float(at_stand[mask].float().mean()) if n else math.nan
    return m


def load_init(cfg: AmpConfig, device: Any) -> tuple[AmpConfig, Optional[dict[str, Any]]]:
    """The networks ``cfg.init`` names: (``cfg`` with their actor/discriminator shapes, a checkpoint
    dict whose ``models`` hold ``policy`` and maybe ``discriminator``), or (``cfg``, None) from scratch.
    A shipped policy file (name or path) gives the actor only; an AMP/MAPPO checkpoint both."""
    if cfg.from_scratch:
        return cfg, None
    from .. import pretrained

    # one read: a shipped policy (name or file) gives the actor only, a trainer checkpoint everything
    ckpt = load_checkpoint(pretrained.policy_path(cfg.init) or cfg.init, map_location=device)
    if pretrained.is_policy_blob(ckpt):
        ckpt = pretrained.as_init_checkpoint(ckpt)
    elif ckpt.get("format") != CHECKPOINT_FORMAT or ckpt.get("kind") not in ("amp", "mappo"):
        raise ValueError(f"--init {cfg.init}: not an AMP/MAPPO checkpoint")
    return adopt_checkpoint_config(cfg, ckpt["config"]), ckpt


def load_init_models(init: dict[str, Any], policy: torch.nn.Module, disc: torch.nn.Module) -> None:
    """``load_init``'s actor (and discriminator, when it has one: a policy file's starts untrained);
    parameters it lacks (a policy file's log-std) keep their freshly configured values."""
    policy.load_state_dict({**policy.state_dict(), **init["models"]["policy"]})
    if "discriminator" in init["models"]:
        disc.load_state_dict(init["models"]["discriminator"])


def make_adam(params: list, lr: float, impl: str = "fused") -> torch.optim.Adam:
    """Adam over ``params`` with the implementation ``impl`` (``AmpConfig.adam_impl``)."""
    kwargs = {"fused": {"fused": True}, "foreach": {"foreach": True}, "single": {"foreach": False}}[impl]
    return torch.optim.Adam(params, lr=lr, **kwargs)


class AmpTrainer:
    """PPO + AMP on ``CoopCarryTorchEnv`` (num_agents = 1). ``out_dir=None`` trains without files."""

    KIND = "amp"  # checkpoint kind; subclasses (MAPPO) name their own
    curriculum: Optional[StartCurriculum] = None  # the start-mix curriculum, when the config enables it
    anchor: Optional[ActionAnchor] = None  # the action anchor, when anchor_coeff > 0 (AMP only)
    # collect_ahead: the batch being collected in the background, its thread, the actor copy that
    # collects it, and whether a start-mix change waits for that collection to end
    _ahead: Optional[Future] = None
    _ahead_pool: Optional[ThreadPoolExecutor] = None
    _collect_actor: Any = None
    _curriculum_deferred: bool = False
    _env_seconds: float = 0.0  # the last batch's time in the env's step (its collector's, ahead or not)
    # eval_every: the evaluator (built at its first use) and the best score so far, with its iteration
    _evaluator: Optional[PeriodicEvaluator] = None
    best_eval: Optional[dict[str, float]] = None

    def __init__(self, cfg: AmpConfig, out_dir: Optional[Path] = None, resume: bool = False,
                 tensorboard: bool = True) -> None:
        self.out_dir = None if out_dir is None else Path(out_dir)
        ckpt = self.checkpoint_path
        resuming = resume and ckpt is not None and ckpt.exists()
        init = None
        if not resuming:  # the initialising actor's shapes win over the preset's
            cfg, init = load_init(cfg, resolve_device(cfg.device))
        self._setup_runtime(cfg)
        self.motion = MotionLibrary.from_file(cfg.motion_set or DEFAULT_MOTION_SET)
        obs_dim, amp_dim = self.env.core.obs_dim, cfg.amp_obs_steps * AMP_FEATURE_DIM

        # networks: one observation normaliser shared by actor and critic
        self.obs_norm = RunningNorm(obs_dim, clip=cfg.net.obs_clip)
        self.policy = PolicyNet(obs_dim, NUM_DOF, cfg.net, self.obs_norm).to(self.device)
        self.policy.scale_rule = reach_exploration(cfg.reach_explore_log_std, cfg.reach_explore_radius, NUM_DOF,
                                                   bool(cfg.env_kwargs.get("observe_mass", False)))
        value_norm = RunningValueNorm(shape=1) if cfg.normalize_value else None
        self.value = ValueNet(obs_dim, cfg.net, self.obs_norm, value_norm).to(self.device)
        self.disc = Discriminator(amp_dim, cfg.net).to(self.device)
        if init is not None:
            load_init_models(init, self.policy, self.disc)
        self.actor = make_actor(self.policy, distribution=cfg.net.distribution)
        self.critic = make_critic(self.value)

        self._build_learning()
        self.curriculum = StartCurriculum(cfg.curriculum) if cfg.curriculum.enabled else None
        if self.curriculum is not None:
            self._apply_curriculum()
        self.iteration_count, self.frames = 0, 0
        self.logger: Optional[RunLogger] = None
        if resuming:  # builds the anchor (anchor_coeff > 0): the checkpoint's own, else the resumed actor
            self.load_state_dict(load_checkpoint(ckpt, map_location=self.device))
        elif cfg.anchor_coeff > 0:  # the actor as built: its init's, or fresh
            self.anchor = ActionAnchor(self.policy, cfg.anchor_starts)
        elif ckpt is not None and ckpt.exists():
            raise FileExistsError(f"{ckpt} exists: pass resume=True (--resume) to continue, or pick a new --out")
        self._set_exploration_sigma()
        if self.out_dir is not None:
            self.out_dir.mkdir(parents=True, exist_ok=True)
            (self.out_dir / "config.json").write_text(json.dumps(cfg.to_dict(), indent=2, default=str))
            self.logger = RunLogger(self.out_dir, self.iteration_count if resume else None, tensorboard)

    def _set_exploration_sigma(self) -> None:
        """``exploration_log_std`` and then ``exploration_arm_log_std`` (shoulders, elbows), where
        set, as the actor's fixed log σ: called after any load, so they override the checkpoint's σ
        too (shared with MAPPO, whose actor is the same PolicyNet)."""
        with torch.no_grad():
            if self.cfg.exploration_log_std is not None:
                self.policy.log_std.fill_(float(self.cfg.exploration_log_std))
            if self.cfg.exploration_arm_log_std is not None:
                arms = torch.as_tensor(arm_mask(self.policy.log_std.numel()), device=self.policy.log_std.device)
                self.policy.log_std[arms] = float(self.cfg.exploration_arm_log_std)

    def _setup_runtime(self, cfg: AmpConfig) -> None:
        """Config, device, torch threads, seeds and this process's env (shared with MAPPO)."""
        self.cfg = cfg
        self.device = resolve_device(cfg.device)
        if cfg.collect_ahead:  # the update shares the cores with the physics of the next batch
            torch.set_num_threads(1)
        elif cfg.torch_threads > 0:
            torch.set_num_threads(cfg.torch_threads)
        torch.manual_seed(cfg.seed)
        self.np_rng = np.random.default_rng(cfg.seed)  # motion-library sampling
        self.env = self._env_factory(self._local_worlds(), cfg.seed, cfg.env_threads or None, local=True)()

    def _build_learning(self) -> None:
        """GAE, the PPO loss, optimisers, the policy AMP replay and the collector, over the networks
        ``__init__`` made (shared with the MAPPO trainer, whose actor and critic differ)."""
        cfg = self.cfg
        keys = group_keys(GROUP)
        self.gae = GAE(gamma=cfg.gamma, lmbda=cfg.lmbda, value_network=self.critic, average_gae=False)
        self.gae.set_keys(**{k: keys[k] for k in ("advantage", "value_target", "value", "reward", "done",
                                                   "terminated")})
        self.loss = ValueNormClipPPOLoss(
            self.actor, self.critic, clip_epsilon=cfg.clip_epsilon, entropy_bonus=cfg.entropy_coeff > 0,
            entropy_coeff=cfg.entropy_coeff if cfg.entropy_coeff > 0 else None, critic_coeff=cfg.critic_coeff,
            loss_critic_type=cfg.loss_critic_type, normalize_advantage=cfg.normalize_advantage,
            value_norm=self.value.value_norm if cfg.normalize_value else None, functional=False,
        )
        self.loss.set_keys(**keys)
        params = [p for p in list(self.policy.parameters()) + list(self.value.parameters()) if p.requires_grad]
        self.optim = make_adam(params, cfg.lr, cfg.adam_impl)
        self.disc_optim = make_adam(list(self.disc.parameters()), cfg.disc_lr or cfg.lr, cfg.adam_impl)
        # the minibatches carry only what the PPO loss reads (the batch also holds infos, next
        # observations and AMP stacks: gathering those for every minibatch cost ≈ 4 % of an update)
        self._ppo_keys = sorted({k for k in self.loss.in_keys if not (isinstance(k, tuple) and k[0] == "next")}
                                | {keys["advantage"], keys["value_target"], keys["value"]}, key=str)
        self.lift_prior = None
        if getattr(cfg, "lift_prior_coeff", 0.0) > 0:
            self.lift_prior = LiftPrior.from_env_kwargs(cfg.env_kwargs, cfg.lift_prior_speed, cfg.lift_prior_steps,
                                                        self.device, cfg.lift_prior_phase, cfg.lift_prior_lookahead,
                                                        cfg.lift_prior_from, cfg.lift_prior_rows)
            self._ppo_keys = sorted(set(self._ppo_keys) | {PRIOR_ACTION_KEY, PRIOR_MASK_KEY}, key=str)
        self.put_prior = None
        if getattr(cfg, "put_prior_coeff", 0.0) > 0:
            self.put_prior = LiftPrior.put_down(cfg.env_kwargs, cfg.put_prior_lookback, self.device)
            self._ppo_keys = sorted(set(self._ppo_keys) | {PUT_ACTION_KEY, PUT_MASK_KEY}, key=str)
        if cfg.anchor_coeff > 0:
            self._ppo_keys = sorted(set(self._ppo_keys) | {ANCHOR_ACTION_KEY, ANCHOR_MASK_KEY}, key=str)
        self.replay = ReplayBuffer(storage=LazyTensorStorage(cfg.replay_size, device=self.device))

        if cfg.collector == "ray":
            from ..common.ray_collect import RayCollectorAdapter

            W = cfg.collector_workers
            fns = [self._env_factory(cfg.num_envs // W, cfg.seed + 1 + w, cfg.ray_collector_cpus) for w in range(W)]
            self.collector = RayCollectorAdapter(fns, self.actor, cfg.num_envs, cfg.horizon, cfg.amp_obs_steps,
                                                 seed=cfg.seed + 1, address=cfg.ray_address,
                                                 cpus_per_collector=cfg.ray_collector_cpus)
        elif cfg.collector_workers > 1:
            W = cfg.collector_workers
            threads = max(1, usable_cpu_count() // W)  # physics threads per worker
            fns = [self._env_factory(cfg.num_envs // W, cfg.seed + 1 + w, threads) for w in range(W)]
            # the workers wait while this process updates (synchronous collection), so the updates
            # keep every core rather than TorchRL's default of cores - workers
            self.collector = MultiProcessCollector(fns, self.actor, cfg.num_envs, cfg.horizon, cfg.amp_obs_steps,
                                                   self.device, seed=cfg.seed + 1,
                                                   num_threads=cfg.torch_threads or torch.get_num_threads())
        elif cfg.collect_ahead:  # a copy collects, so the update may change the weights meanwhile
            self._collect_actor = copy.deepcopy(self.actor)
            self.collector = RolloutCollector(self.env, self._collect_actor, cfg.amp_obs_steps, self.device)
        else:
            self.collector = RolloutCollector(self.env, self.actor, cfg.amp_obs_steps, self.device)

    def _local_worlds(self) -> int:
        """Worlds of this process's env: all of them, or one (for specs) when workers collect."""
        remote = self.cfg.collector_workers > 1 or self.cfg.collector == "ray"
        return 1 if remote else self.cfg.num_envs

    def _env_factory(self, num_worlds: int, seed: int, nthread: Optional[int] = None,
                     local: bool = False) -> Callable[[], Any]:
        """A picklable callable building this trainer's env (here, ``local``, and in collector workers,
        whose envs are on the CPU)."""
        cfg = self.cfg
        device = self.device if local or not nthread else "cpu"
        return partial(make_env, cfg.env_id, num_worlds, 1, device, seed, nthread=nthread, **cfg.env_kwargs)

    def close(self) -> None:
        """Stop collector workers (if any) and close the logs."""
        self._finish_ahead()
        if self._ahead_pool is not None:
            self._ahead_pool.shutdown()
            self._ahead_pool = None
        self.collector.close()
        if self._evaluator is not None:
            self._evaluator.close()
            self._evaluator = None
        if self.logger is not None:
            self.logger.close()

    @property
    def checkpoint_path(self) -> Optional[Path]:
        return None if self.out_dir is None else self.out_dir / CHECKPOINT_NAME

    def _autocast(self):
        return torch.autocast(self.device.type, dtype=torch.bfloat16, enabled=self.cfg.bf16)

    def _rollout(self) -> tuple[TensorDictBase, torch.Tensor, float]:
        """Collect ``horizon`` steps, add style and total rewards and the advantages.

        Returns the (B, T) transitions, their policy AMP stacks and the collection time. Torch
        runs on one thread while collecting: its threads fight the physics' (docs/benchmarks.md).
        With ``collect_ahead`` the batch is the one collected during the previous update, and the
        next one starts here, with a copy of the current weights, before this batch's update.
        """
        cfg = self.cfg
        if self._ahead is not None:
            td, t_collect, self._env_seconds = self._ahead.result()
            self._ahead = None
        else:
            if self._collect_actor is not None:
                self._collect_actor.load_state_dict(self.actor.state_dict())
            td, t_collect, self._env_seconds = self._collect()
        if self._curriculum_deferred:
            self._curriculum_deferred = False
            self._apply_curriculum()
        if cfg.collect_ahead and self._may_collect_ahead():
            self._collect_actor.load_state_dict(self.actor.state_dict())
            if self._ahead_pool is None:
                self._ahead_pool = ThreadPoolExecutor(1, thread_name_prefix="collect-ahead")
            self._ahead = self._ahead_pool.submit(self._collect)
        self._check_batch(td)
        info, obs = td.get((GROUP, "info")), td.get((GROUP, "observation"))
        observe_mass = bool(cfg.env_kwargs.get("observe_mass", False))
        # the episodes' SPEC §6 stages so far, for the lift prior's rows and the anchor's free walk rows
        stages = torch.stack([info.get(k) for k in STAGE_KEYS], -1) \
            if self.lift_prior is not None or (self.anchor is not None and cfg.anchor_free_radius > 0) else None
        if self.lift_prior is not None:  # the clip's action at each grip-start step (amp/lift_prior.py)
            # the hands hold the grip: within SPEC §6's radius now, or the episode gripped already
            gripping = (info.get("grip_distance") <= StageLimits.grip_radius) \
                | stages[..., STAGES.index("gripped")].bool()
            # the root at its stand point (SPEC §6's reach radius), for the rows that read it
            near = near_stand_rows(obs, StageLimits.reach_radius, observe_mass) \
                if cfg.lift_prior_rows in NEAR_STAND_ROWS else None
            action, mask = self.lift_prior.targets(info.get("start_type"), info.get("episode_step"),
                                                   info.get("amp_obs"), near, gripping=gripping, stages=stages)
            td.set(PRIOR_ACTION_KEY, action)
            td.set(PRIOR_MASK_KEY, mask)
        if self.put_prior is not None:  # the lift read backwards where the handle is over its target place
            near = near_target_rows(obs, cfg.put_prior_radius, observe_mass)
            action, mask = self.put_prior.targets(info.get("start_type"), info.get("episode_step"),
                                                  info.get("amp_obs"), near)
            td.set(PUT_ACTION_KEY, action)
            td.set(PUT_MASK_KEY, mask)

        if self.anchor is not None:  # the frozen actor's means on the anchored start types' rows
            action, mask = self.anchor.targets(obs, info.get("start_type"))
            if self.lift_prior is not None:  # where the prior teaches, the run is to learn: never anchored
                mask = mask & ~td.get(PRIOR_MASK_KEY).bool()
            if cfg.anchor_free_radius > 0:  # nor the walk's last stretch (AmpConfig.anchor_free_radius)
                near = near_stand_rows(obs, cfg.anchor_free_radius, observe_mass)
                mask = mask & ~(unlifted_walks(info.get("start_type"), stages) & near)
            td.set(ANCHOR_ACTION_KEY, action)
            td.set(ANCHOR_MASK_KEY, mask)

        # rewards per agent: r = w_G r_G + w_S r_S, r_S from the discriminator (before its update)
        amp = td.get(AMP_STACK_KEY)  # (B, T, N, K*105)
        r_task = td.get(("next", GROUP, "reward"))
        if self.style_on:
            with torch.no_grad(), self._autocast():
                r_style = style_reward(self.disc(amp), cfg.style_reward_scale).unsqueeze(-1)
        else:  # task reward only: the discriminator is neither run nor trained
            r_style = torch.zeros_like(r_task)
        td.set(("next", GROUP, "task_reward"), r_task)
        td.set(("next", GROUP, "style_reward"), r_style)
        td.set(("next", GROUP, "reward"), cfg.task_reward_weight * r_task + cfg.style_reward_weight * r_style)

        # per-agent GAE (the critic sees what its trainer gives it)
        with torch.no_grad(), self._autocast():
            self.gae(td)
        check_finite("value targets", td.get((GROUP, "value_target")))
        if cfg.normalize_value:
            self.value.value_norm.update(td.get((GROUP, "value_target")))
        return td, amp, t_collect

    def _collect(self) -> tuple[TensorDictBase, float, float]:
        """One batch from the collector: (transitions, wall seconds, seconds in the env's step)."""
        t0 = time.perf_counter()
        threads = torch.get_num_threads()
        torch.set_num_threads(1)  # collect_ahead: already 1, and the update thread is not disturbed
        try:
            with self._autocast():
                td = self.collector.collect(self.cfg.horizon)
        finally:
            torch.set_num_threads(threads)
        return td, time.perf_counter() - t0, self.collector.env_seconds

    def _may_collect_ahead(self) -> bool:
        """Whether the iteration now starting may collect the next batch meanwhile: not when it ends
        in a checkpoint (the world state saved must be the one this run continues from) or the run."""
        cfg = self.cfg
        return (not self._checkpoints_after(self.iteration_count + 1)
                and self.frames + cfg.frames_per_iteration < cfg.total_frames)

    def _checkpoints_after(self, iteration: int) -> bool:
        """Whether ``train`` writes a checkpoint after iteration number ``iteration``."""
        return self.checkpoint_path is not None and iteration % self.cfg.checkpoint_every == 0

    def _finish_ahead(self) -> None:
        """Wait for a batch collected ahead (it is kept for the next iteration)."""
        if self._ahead is not None:
            self._ahead.result()

    # ------------------------------------------------------------------ one update
    @property
    def actor_trains(self) -> bool:
        """False during the critic warm-up (the first ``critic_warmup_iters`` iterations)."""
        return self.iteration_count >= self.cfg.critic_warmup_iters

    def iteration(self) -> dict[str, float]:
        """Collect one rollout and update actor, critic, discriminator and normalisers."""
        cfg = self.cfg
        train_actor = self.actor_trains
        t0 = time.perf_counter()
        td, amp, t_collect = self._rollout()

        stats, amp_policy, expert_seen = self._update(td, amp, self._ppo_step)

        # normalisers: fixed during the iteration, folded in after it; the observation normaliser
        # (the actor's input too) only once the actor trains
        if train_actor:
            self.obs_norm.update(td.get((GROUP, "observation")))
        if self.style_on:
            self.disc.amp_norm.update(torch.cat([amp_policy] + expert_seen))

        self.iteration_count += 1
        self.frames += cfg.frames_per_iteration
        dt = time.perf_counter() - t0
        m = self._metrics(td, stats, dt, t_collect)
        m["train/actor_trains"] = float(train_actor)
        if self.curriculum is not None:
            m.update(self._advance_curriculum(m))
        return m

    def _advance_curriculum(self, m: dict[str, float]) -> dict[str, float]:
        """Fold this iteration's per-start-type stage rates into the curriculum and set the start
        mix of the next resets; returns the mix and competences as metrics."""
        rates = {t: {"success": m[f"stages/{t}/success"], "lifted": m[f"stages/{t}/lifted"],
                     "approached": m[f"approach/{t}"]} for t in START_KINDS}
        counts = {t: int(m[f"episodes/ended_{t}"]) for t in START_KINDS}
        mix = self.curriculum.update(rates, counts)
        self._apply_curriculum()
        out = {f"curriculum/{t}": p for t, p in mix.items()}
        out["curriculum/competence_carry"] = self.curriculum.carry
        out["curriculum/competence_lift"] = self.curriculum.lift
        out["curriculum/holding_target_scale"] = self.curriculum.target_scale
        out["curriculum/competence_reach"] = self.curriculum.reach
        out["curriculum/approach_scale"] = self.curriculum.approach_scale
        return out

    def _apply_curriculum(self) -> None:
        """The curriculum's start mix and holding-start target distance on the env's next resets
        (after the batch being collected ahead, if any: the env is not touched mid-collection)."""
        if self._ahead is not None:
            self._curriculum_deferred = True
            return
        self.env.set_start_mix(self.curriculum.mix())
        self.env.set_holding_target_scale(self.curriculum.target_scale)
        self.env.set_approach_scale(self.curriculum.approach_scale)

    @property
    def style_on(self) -> bool:
        """Whether the style reward counts (w_S > 0); without it the discriminator is skipped."""
        return self.cfg.style_reward_weight > 0

    def _update(self, td: TensorDictBase, amp: torch.Tensor, ppo_step) -> tuple[dict, torch.Tensor, list]:
        """``num_epochs`` × minibatches of ``ppo_step(minibatch, stats)``, a discriminator step after
        each (when ``style_on``); the policy AMP stacks then join the replay. Returns (stats, policy
        AMP rows, expert AMP rows the discriminator saw)."""
        flat = td.select(*self._ppo_keys).reshape(-1)  # (B*T) steps, each with the group's agents
        amp_policy = amp.reshape(-1, amp.shape[-1])  # every agent's transitions
        n = flat.shape[0]
        n_mb = max(1, math.ceil(n / self.cfg.ppo_minibatch))
        size = math.ceil(n / n_mb)  # the sizes of torch.chunk(n_mb): the same minibatches as perm.chunk
        stats: dict[str, list[float]] = {}
        expert_seen = []
        for _ in range(self.cfg.num_epochs):
            shuffled = flat[torch.randperm(n, device=self.device)]  # one gather an epoch; minibatches are views
            for start in range(0, n, size):
                ppo_step(shuffled[start:start + size], stats)
                if self.style_on:
                    expert_seen.append(self._disc_step(amp_policy, stats))
        if self.style_on:
            self._store_replay(amp_policy.detach())
        return stats, amp_policy, expert_seen

    def _store_replay(self, amp_policy: torch.Tensor) -> None:
        """Policy AMP rows into the replay: all until it is full, then each with probability
        ``amp_replay_keep_prob``, at most ``replay_size`` of them (the released code's rule)."""
        keep = replay_keep_mask(amp_policy.shape[0], len(self.replay) >= self.cfg.replay_size,
                                self.cfg.amp_replay_keep_prob, amp_policy.device)
        if keep is not None:
            amp_policy = amp_policy[keep]
        if amp_policy.shape[0] > self.cfg.replay_size:
            amp_policy = amp_policy[torch.randperm(amp_policy.shape[0], device=amp_policy.device)[:self.cfg.replay_size]]
        if amp_policy.shape[0]:
            self.replay.extend(amp_policy)

    def _check_batch(self, td: TensorDictBase) -> None:
        for key in ((GROUP, "observation"), ("next", GROUP, "observation"), ("next", GROUP, "reward"),
                    AMP_STACK_KEY, (GROUP, "action")):
            check_finite("collected " + "/".join(key), td.get(key))

    def _ppo_step(self, mb: TensorDictBase, stats: dict[str, list[float]]) -> None:
        out, extra = self._ppo_loss(mb)
        self._optimise(*self._ppo_total(out, extra, self.actor_trains), out, stats)

    @staticmethod
    def _ppo_total(out: TensorDictBase, extra: dict[str, torch.Tensor],
                   train_actor: bool) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        """(loss, the actor's extra terms in it): the critic's alone during the warm-up (the actor's
        grads stay None, so Adam leaves it untouched), else PPO's objective, critic and entropy
        terms and the weighted extra terms (action bounds, lift prior)."""
        loss = out["loss_critic"]
        if not train_actor:
            return loss, {}
        loss = loss + out["loss_objective"] + (out["loss_entropy"] if "loss_entropy" in out else 0.0)
        return loss + sum(extra.values(), torch.zeros((), device=loss.device)), extra

    def _ppo_loss(self, mb: TensorDictBase) -> tuple[TensorDictBase, dict[str, torch.Tensor]]:
        """TorchRL's PPO loss terms on ``mb`` and the weighted extra terms on the Gaussian means the
        actor produced inside it: ``loss_bounds`` (off for coefficient 0 or a tanh-normal actor,
        whose actions are bounded by construction), ``loss_lift_prior``, ``loss_put_prior`` and
        ``loss_anchor`` (each off for coefficient 0)."""
        coeff = self.cfg.bounds_loss_coeff if self.cfg.net.distribution == "normal" else 0.0
        with self._autocast(), self.policy.recording_means() as means:
            out = self.loss(mb)
        extra = {}
        if coeff > 0:
            extra["loss_bounds"] = coeff * action_bounds_loss(means[-1])
        if self.lift_prior is not None:
            extra["loss_lift_prior"] = self.cfg.lift_prior_coeff * lift_prior_loss(
                means[-1], mb.get(PRIOR_ACTION_KEY), mb.get(PRIOR_MASK_KEY))
        if self.put_prior is not None:
            extra["loss_put_prior"] = self.cfg.put_prior_coeff * lift_prior_loss(
                means[-1], mb.get(PUT_ACTION_KEY), mb.get(PUT_MASK_KEY))
        if self.anchor is not None:
            extra["loss_anchor"] = self.cfg.anchor_coeff * lift_prior_loss(
                means[-1], mb.get(ANCHOR_ACTION_KEY), mb.get(ANCHOR_MASK_KEY))
        return out, extra

    def _optimise(self, loss: torch.Tensor, extra: dict[str, torch.Tensor], out: TensorDictBase,
                  stats: dict[str, list[float]]) -> None:
        """One checked Adam step of actor and critic on ``loss``; logs the PPO loss terms of ``out``
        and the extra terms (already in ``loss``) as ``ppo/<name>``."""
        check_finite("PPO loss", loss.detach())
        self.optim.zero_grad(set_to_none=True)
        loss.backward()
        params = [p for g in self.optim.param_groups for p in g["params"]]
        gnorm = torch.nn.utils.clip_grad_norm_(params, self.cfg.max_grad_norm, foreach=True)
        check_finite("PPO gradient norm", gnorm)
        self.optim.step()
        for k in ("loss_objective", "loss_critic", "kl_approx", "clip_fraction", "explained_variance", "entropy"):
            if k in out:
                stats.setdefault("ppo/" + k, []).append(float(out[k].detach().float().mean()))
        stats.setdefault("ppo/grad_norm", []).append(float(gnorm))
        for k, v in extra.items():
            stats.setdefault("ppo/" + k, []).append(float(v.detach()))

    def _disc_step(self, amp_policy: torch.Tensor, stats: dict[str, list[float]]) -> torch.Tensor:
        cfg, mb = self.cfg, self.cfg.amp_minibatch
        n_replay = mb // 2 if len(self.replay) >= mb // 2 else 0
        cur = amp_policy[torch.randint(amp_policy.shape[0], (mb - n_replay,), device=self.device)]
        policy = torch.cat((cur, self.replay.sample(n_replay))) if n_replay else cur
        expert = torch.as_tensor(self.motion.sample_amp_obs(mb, self.np_rng, num_steps=cfg.amp_obs_steps),
                                 dtype=torch.float32, device=self.device)
        with self._autocast():
            out = discriminator_loss(self.disc, expert, policy, cfg.disc_grad_penalty, cfg.disc_logit_reg,
                                     cfg.disc_weight_decay)
        check_finite("discriminator loss", out.loss.detach())
        self.disc_optim.zero_grad(set_to_none=True)
        out.loss.backward()
        gnorm = torch.nn.utils.clip_grad_norm_(self.disc.parameters(), self.cfg.max_grad_norm * 10, foreach=True)
        check_finite("discriminator gradient norm", gnorm)
        self.disc_optim.step()
        for k in ("loss", "grad_penalty", "acc_motion", "acc_policy", "logit_motion", "logit_policy"):
            stats.setdefault("disc/" + k, []).append(float(getattr(out, k).detach()))
        return expert

    def _metrics(self, td: TensorDictBase, stats: dict[str, list[float]], dt: float, t_collect: float) -> dict:
        m = {k: float(np.mean(v)) for k, v in stats.items()}
        for k in TERM_KEYS + ("reward_task",):
            m["reward/" + k.removeprefix("reward_")] = float(td.get(INFO + (k,)).mean())
        m["reward/style"] = float(td.get(("next", GROUP, "style_reward")).mean())
        m["reward/total"] = float(td.get(("next", GROUP, "reward")).mean())
        done = td.get(("next", "done"))[..., 0]
        ended = int(done.sum())
        m["episodes/ended"] = ended
        success = td.get(INFO + ("success",))[..., 0] > 0
        reason = td.get(INFO + ("termination_reason",))[..., 0]
        dist = td.get(INFO + ("distance_to_target",))[..., 0]
        m["episodes/success_rate"] = float(success[done].float().mean()) if ended else math.nan
        m["episodes/fall_rate"] = float((reason[done] == REASONS.index("fall")).float().mean()) if ended else math.nan
        # the training option lean_termination's ends (CarryConfig): resting on the box before a grip
        m["episodes/lean_rate"] = float((reason[done] == REASONS.index("lean")).float().mean()) if ended else math.nan
        m["episodes/final_distance"] = float(dist[done].mean()) if ended else math.nan
        m.update(stage_metrics_of(td, done))
        m["time/fps"] = self.cfg.frames_per_iteration / dt
        m["time/collect_fps"] = self.cfg.frames_per_iteration / max(t_collect, 1e-9)
        m["time/iteration_s"] = dt
        # the env's own cost on the states this policy visits (physics depends on them: a policy
        # that holds the box costs ~1.5x the contacts of random actions), and its share of the wall
        env_s = self._env_seconds
        m["time/env_fps"] = self.cfg.frames_per_iteration / max(env_s, 1e-9)
        m["time/env_fraction"] = env_s / dt
        return m

    # ------------------------------------------------------------------ the loop
    def train(self, max_iterations: Optional[int] = None, progress: bool = True, save_final: bool = True) -> None:
        """Iterate until ``total_frames`` (or ``max_iterations`` more iterations), logging and checkpointing."""
        cfg = self.cfg
        bar = ProgressBar(cfg.total_frames, self.frames, enabled=progress)  # quiets torchrl's INFO lines
        done_iters = 0
        try:
            if self.best_eval is None and self._evaluates_after(0):
                # the starting actor is scored too (iteration 0, or a resume whose evaluation settings
                # changed): best.pt is then never worse than what the run started from (session 27's
                # fine-tunes lost 25-33 points of holding success in their first 10 minutes)
                m0 = self.periodic_eval()
                if self.logger is not None:
                    self.logger.log(self.iteration_count, self.frames, m0)
            while self.frames < cfg.total_frames and (max_iterations is None or done_iters < max_iterations):
                m = self.iteration()
                done_iters += 1
                if self._evaluates_after(self.iteration_count):
                    m.update(self.periodic_eval())
                if self.logger is not None:
                    self.logger.log(self.iteration_count, self.frames, m)
                bar.update(min(cfg.frames_per_iteration, cfg.total_frames - bar.n), m)
                if self._checkpoints_after(self.iteration_count):
                    self.save()
        finally:
            bar.close()
            if self.logger is not None:
                self.logger.flush()
        if save_final and self.checkpoint_path is not None and not self._checkpoints_after(self.iteration_count):
            self.save()

    def _evaluates_after(self, iteration: int) -> bool:
        every = getattr(self.cfg, "eval_every", 0)  # AMP only: MAPPO's config has no evaluation
        return every > 0 and iteration % every == 0

    def periodic_eval(self) -> dict[str, float]:
        """Score the actor on the config's fixed evaluation episodes (``PeriodicEvaluator``) and,
        when it beats every earlier score, keep this state as ``best.pt``. Returns ``eval/*`` metrics."""
        cfg = self.cfg
        if self._evaluator is None:
            self._evaluator = PeriodicEvaluator(cfg.env_id, cfg.env_kwargs, cfg.eval_start, cfg.eval_episodes,
                                                cfg.eval_max_episode_steps, cfg.eval_seed, self.device)
        scores = self._evaluator(self.actor)
        if is_better(scores, self.best_eval, cfg.eval_rank, cfg.eval_score):
            self.best_eval = {**scores, "iteration": self.iteration_count, "frames": self.frames,
                              "settings": self._eval_settings()}
            if self.out_dir is not None:
                self.save(self.out_dir / BEST_NAME)
                (self.out_dir / "best.json").write_text(json.dumps(self.best_eval, indent=1))
        starts = eval_starts(cfg.eval_start)
        first = "" if len(starts) == 1 else f"{starts[0]}:"
        return {**{f"eval/{k}": v for k, v in scores.items()}, "eval/best_success": self.best_eval[first + "success"]}

    @staticmethod
    def _settings(get: Callable[[str], Any]) -> dict[str, Any]:
        """The evaluation settings (``EVAL_SETTINGS``) read through ``get``, tuples as lists (as a checkpoint holds them)."""
        return {k: list(v) if isinstance(v, tuple) else v for k, v in ((k, get(k)) for k in EVAL_SETTINGS)}

    def _eval_settings(self) -> dict[str, Any]:
        return {**self._settings(lambda k: getattr(self.cfg, k, None)), "eval_env": eval_env_of(self.cfg.env_kwargs)}

    def _stored_settings(self, ckpt: dict[str, Any]) -> dict[str, Any]:
        # checkpoints before eval_rank kept no settings beside their best score: the saved config's
        config = ckpt.get("config", {})
        return {**self._settings({**SETTING_DEFAULTS, **config}.get),
                "eval_env": eval_env_of(config.get("env_kwargs", {}))}

    # ------------------------------------------------------------------ checkpoints
    def save(self, path: Optional[Path] = None) -> Path:
        # the world state is read between collections; a batch collected ahead is not in the
        # checkpoint (a resumed run collects a fresh one from the saved state)
        self._finish_ahead()
        return save_checkpoint(path or self.checkpoint_path, self.state_dict())

    def state_dict(self) -> dict[str, Any]:
        """Everything to continue exactly; tensors and plain Python only (``weights_only`` loads)."""
        return {
            "format": CHECKPOINT_FORMAT, "kind": self.KIND, "config": self.cfg.to_dict(),
            "obs_dim": int(self.env.core.obs_dim), "act_dim": NUM_DOF, "num_agents": int(self.env.core.A),
            "iteration": self.iteration_count, "frames": self.frames,
            "models": {"policy": self.policy.state_dict(), "value": self.value.state_dict(),
                       "discriminator": self.disc.state_dict()},
            "optim": {"ppo": self.optim.state_dict(), "discriminator": self.disc_optim.state_dict()},
            "replay": self.replay.state_dict(),
            "rng": rng_state({"motion": self.np_rng}),
            "env_state": self.collector.env_state(),
            "collector": self.collector.state_dict(),
            "curriculum": {} if self.curriculum is None else self.curriculum.state_dict(),
            "best_eval": dict(self.best_eval or {}),
            **({} if self.anchor is None else {"anchor": self.anchor.state_dict()}),
        }

    def load_state_dict(self, ckpt: dict[str, Any]) -> None:
        if ckpt.get("format") != CHECKPOINT_FORMAT or ckpt.get("kind") != self.KIND:
            raise ValueError(f"not a {self.KIND} checkpoint (format={ckpt.get('format')!r}, kind={ckpt.get('kind')!r})")
        self.policy.load_state_dict(ckpt["models"]["policy"])
        self.value.load_state_dict(ckpt["models"]["value"])
        self.disc.load_state_dict(ckpt["models"]["discriminator"])
        self.optim.load_state_dict(ckpt["optim"]["ppo"])
        self.disc_optim.load_state_dict(ckpt["optim"]["discriminator"])
        # Adam's saved state carries the rate it had: a resume with --set lr=... changes it here
        for opt, lr in ((self.optim, self.cfg.lr), (self.disc_optim, getattr(self.cfg, "disc_lr", None) or self.cfg.lr)):
            for group in opt.param_groups:
                group["lr"] = lr
        self.replay.load_state_dict(ckpt["replay"])
        self.collector.load_env_state(ckpt["env_state"])
        self.collector.load_state_dict(ckpt["collector"])
        set_rng_state(ckpt["rng"], {"motion": self.np_rng})
        self.iteration_count, self.frames = int(ckpt["iteration"]), int(ckpt["frames"])
        best = dict(ckpt["best_eval"]) if ckpt.get("best_eval") else None
        # a best score measured under other settings (a resume with --set eval_start=...) is not
        # comparable: the run scores afresh from its resumed state
        # (and one measured on another evaluation env, a resume with --env-set stand_offset=...; saved
        # before the env was kept beside the score: the checkpoint's own env)
        stored = {**self._stored_settings(ckpt), **best.get("settings", {})} if best is not None else None
        self.best_eval = best if stored == self._eval_settings() else None
        if self.curriculum is not None and ckpt.get("curriculum"):
            self.curriculum.load_state_dict(ckpt["curriculum"])
            # a resume with --set curriculum.approach_scale_start=... (or target_scale_start) restarts
            # that distance there: the stored one would otherwise win and the setting do nothing
            before = ckpt.get("config", {}).get("curriculum", {})
            self.curriculum.restart_changed(before)
            self._apply_curriculum()
        if self.cfg.anchor_coeff > 0:  # the run's first actor if the checkpoint kept it, else the resumed one
            self.anchor = ActionAnchor(self.policy, self.cfg.anchor_starts)
            if "anchor" in ckpt:
                self.anchor.load_state_dict(ckpt["anchor"])


__all__ = ["AmpTrainer", "NonFiniteError", "CHECKPOINT_FORMAT"]

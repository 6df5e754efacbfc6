"""Typed AMP training configuration with presets (``paper``, ``cpu``, ``tiny``).

Everything is plain data (numbers, strings, tuples, dicts), so a config is stored in the
checkpoint as ``asdict(cfg)`` and rebuilt with ``AmpConfig.from_dict``.
"""

from __future__ import annotations

import ast
import math
from dataclasses import asdict, dataclass, field, fields, replace
from typing import Any, Optional, Sequence

from coohoi_envs.config import START_TYPES

from ..common.device import check_device_name
from ..common.networks import NetConfig
from ..common.periodic_eval import DEFAULT_RANK, check_rank, eval_starts
from ..common.periodic_eval import SCORES as EVAL_SCORES
from .curriculum import CurriculumConfig
from .lift_prior import PHASES as LIFT_PRIOR_PHASES
from .anchor import anchor_codes
from .lift_prior import LIFT_ROWS as LIFT_PRIOR_ROWS
from .lift_prior import TABLE_STARTS as LIFT_PRIOR_TABLE_STARTS


ADAM_IMPLS = ("fused", "foreach", "single")
# what runs stored before these fields existed did: no bounds loss, every sample into the replay,
# torch's CPU-default Adam
PRE_FIELD_VALUES = {"bounds_loss_coeff": 0.0, "amp_replay_keep_prob": 1.0, "adam_impl": "single"}
COLLECTORS = ("local", "ray")


@dataclass
class AmpConfig:
    """PPO + adversarial motion prior for the single-agent carry skill (paper appendix, SPEC §4–§5)."""

    # environment
    env_id: str = "CooHOI-Carry-v0"
    env_kwargs: dict = field(default_factory=dict)  # CarryConfig overrides (mass, init, distances, ...)
    num_envs: int = 4096
    device: str = "auto"  # networks, replay and env outputs: "auto" (CUDA when present) | "cpu" | "cuda[:i]"
    seed: int = 0
    # run length and bookkeeping
    total_frames: int = 4096 * 32 * 15000  # env steps (one per world per control step)
    checkpoint_every: int = 50  # iterations between checkpoints (and at the end)
    # PPO (paper table)
    horizon: int = 32
    num_epochs: int = 6
    ppo_minibatch: int = 16384
    lr: float = 2e-5
    gamma: float = 0.99
    lmbda: float = 0.95
    clip_epsilon: float = 0.2
    entropy_coeff: float = 0.0
    critic_coeff: float = 5.0
    loss_critic_type: str = "l2"
    max_grad_norm: float = 1.0
    # released AMP/ASE code: coefficient of the loss on Gaussian action means outside [-1, 1]
    # (sum over action dims of the squared excess, batch mean); 0 switches it off
    bounds_loss_coeff: float = 10.0
    # the fixed-σ actor's exploration log σ from this run (or resume) on, over net.log_std_init and
    # net.leg_log_std, which a resume cannot change; None: the net's. A σ schedule by hand: resume
    # with a lower one. Session 29: under AMP's σ 0.055 carry_put gets within 0.3 m of the stand
    # point from 72 % of default starts but never stands still there, its deterministic mean 36 %
    exploration_log_std: Optional[float] = None
    # the shoulders' and elbows' fixed log σ, over exploration_log_std (None: as the other joints).
    # Session 35: R35E's walks that end upright at the pick-up clip's spot keep their hands 0.95 m
    # from the grips and never move them, while from the clip's first frame (hands over the box)
    # the same actor grips 87 %; at σ 0.025 raising the arms is hardly explored, and a larger σ on
    # every joint stops the walk short (session 29)
    exploration_arm_log_std: Optional[float] = None
    # the arms' log σ on the rows where a walk ends at the box (amp/reach_explore.py: root within
    # reach_explore_radius m of the stand point, box on the floor, hands off their grip points);
    # None: off. Session 36: exploration_arm_log_std=-2.3 on every row broke the squeeze
    reach_explore_log_std: Optional[float] = None
    reach_explore_radius: float = 0.6
    # behaviour-cloning prior for the lift from the floor (amp/lift_prior.py): weight of the loss
    # pulling the actor's means on grip-start steps t < lift_prior_steps towards the pick-up clip's
    # lift; 0 switches it off (not in the released code). lift_prior_phase picks the clip frame:
    # "state" the one nearest the current joint pose + lift_prior_lookahead, "forward" the same but
    # from the grip frame on once the hands hold the grip, "staged" "forward" with open hands kept
    # to the reach-in (up to the grip frame), "time" ⌊t · speed⌋
    lift_prior_coeff: float = 0.0
    lift_prior_phase: str = "state"
    lift_prior_lookahead: int = 4
    lift_prior_speed: float = 1.0
    lift_prior_steps: int = 60
    # where the prior's clip table begins (lift_prior.TABLE_STARTS): "grip" the grip frame, "reach"
    # the pick-up clip's first frame, for grip starts along the reach-in (env grip_phase)
    lift_prior_from: str = "grip"
    # which rows the prior covers (lift_prior.ROWS): "grip_start" grip-start steps t < lift_prior_steps;
    # "grip_or_reached" also default, walking and walk_end starts from reaching the stand point until the lift;
    # "grip_or_at_box" those and walk_end starts from their first step until the lift; "grip_or_near_stand"
    # those and walks whose root is within 0.3 m (SPEC §6's reach radius) of the stand point
    lift_prior_rows: str = "grip_start"
    # the same clip read backwards as a put-down prior (LiftPrior.put_down): weight of the loss
    # pulling the means, on steps whose handle is within put_prior_radius (m, xy) of its place at
    # the target, towards the lift frame nearest the current pose put_prior_lookback frames back
    # towards the grip frame; 0 switches it off. The radius is SPEC §6's success radius: set down
    # farther out (within near_radius, 0.5 m) the box misses it
    put_prior_coeff: float = 0.0
    put_prior_lookback: int = 2
    put_prior_radius: float = 0.2
    # the action anchor (amp/anchor.py): weight of the loss pulling the means of the rows whose start
    # is one of anchor_starts (START_TYPES joined by '+', or "all") towards a frozen copy of the actor as
    # the run began (its init or the checkpoint it first resumed), except the lift prior's rows; 0: off
    anchor_coeff: float = 0.0
    anchor_starts: str = "holding"
    # m: walk rows (default, walking, walk_end starts, before the lift holds) whose root is within this
    # of its stand point (xy, from the observation) are not anchored either: the walk's last stretch
    # is the task reward's to shape (r_stance), while the anchor keeps the approach. 0: off. Why:
    # sessions 32-34's walk-end levers (stand offset, r_stance) hardly moved where walks end, and the
    # anchor (20, on every row but the prior's) holds the walk's end to the run's first actor
    anchor_free_radius: float = 0.0
    normalize_advantage: bool = True
    normalize_value: bool = True
    # AMP (paper appendix; ASE defaults where the paper is silent)
    motion_set: str = ""  # "" = the bundled coohoi_envs.motions.DEFAULT_MOTION_SET
    amp_obs_steps: int = 2
    amp_minibatch: int = 4096
    disc_lr: Optional[float] = None  # None = lr
    disc_grad_penalty: float = 5.0
    disc_logit_reg: float = 0.01
    disc_weight_decay: float = 1e-4
    style_reward_scale: float = 2.0
    task_reward_weight: float = 0.5
    style_reward_weight: float = 0.5
    replay_size: int = 200_000  # policy AMP samples kept for the discriminator
    # once the replay is full, each new policy AMP sample enters it with this probability
    # (released AMP/ASE code: 0.01); before that every sample enters
    amp_replay_keep_prob: float = 0.01
    # where the actor (and discriminator) start: a shipped policy (coohoi_baselines.pretrained name
    # or file: the actor only), an AMP/MAPPO run or checkpoint, or "none" (fresh networks)
    init: str = "none"
    critic_warmup_iters: int = 0  # critic-only updates before the actor (and its obs normaliser) train
    # every eval_every iterations (0: never) the actor's mean plays eval_episodes episodes of
    # eval_max_episode_steps control steps from eval_start starts, always seed eval_seed, on SPEC's
    # env (training-only aids off); the checkpoint scoring best under eval_rank is kept as best.pt
    # beside checkpoint.pt, and the scores go to metrics.csv as eval/<stage>
    # (common/periodic_eval.py: a run's success swings between checkpoints)
    eval_every: int = 0
    eval_episodes: int = 128
    eval_start: str = "holding"
    eval_max_episode_steps: int = 600
    # not one of coohoi evaluate's seeds (1000, 1001, ...): the episodes that pick best.pt would
    # otherwise be among those that report it, and the pick's luck would count as skill
    eval_seed: int = 100
    # what best.pt keeps: stages compared in order, "-" = fewer is better. From default or grip
    # starts no policy succeeds yet, so "success" alone ties at 0 and the pick would be by falls;
    # there e.g. ("lifted", "reached", "-fell") picks the policy that got furthest
    eval_rank: tuple = DEFAULT_RANK
    # several start types (eval_start="default+grip+holding", each eval_episodes episodes): rank
    # entries name start:stage, and "sum" ranks by their signed sum ("order": compared in order)
    eval_score: str = "order"
    # networks and numerics
    net: NetConfig = field(default_factory=NetConfig)
    # start-mix curriculum over holding / stand-point / default starts (amp/curriculum.py)
    curriculum: CurriculumConfig = field(default_factory=CurriculumConfig)
    # bfloat16 autocast for the critic and the discriminator (the actor always runs in float32, so
    # the PPO ratio is unchanged); the cpu preset turns it on where the CPU has bf16 units
    bf16: bool = False
    # Adam's implementation: "fused" (one kernel over all parameters), "foreach" (one op per step
    # kind over the parameter list) or "single" (a loop of small ops per tensor, torch's CPU default)
    adam_impl: str = "fused"
    # torch intra-op threads for the updates (0 = torch's default, all cores). Collection always
    # runs torch on one thread (its threads fought the physics'); for the updates the idle 2-core
    # machine measured 2 threads 20 % faster than 1 (docs/benchmarks.md)
    torch_threads: int = 0
    # mujoco.batch threads of the in-process env (0: the env's default, min(2, usable cores)). With
    # collect_ahead the update's torch thread runs beside them; a thread more than the cores gives
    # the physics a larger share of them (docs/benchmarks.md, issue 15)
    env_threads: int = 0
    # 0/1: collect in this process from one batched env; W >= 2: W worker processes through
    # TorchRL's MultiSyncCollector, each with num_envs / W worlds (common/multi_collect.py)
    collector_workers: int = 0
    # "local": this machine (in-process, or collector_workers processes); "ray": collector_workers
    # (>= 1) TorchRL RayCollector actors with ray_collector_cpus physics threads each, on the Ray
    # cluster at ray_address (None: a local cluster started here; "auto": the running one)
    collector: str = "local"
    ray_address: Optional[str] = None
    ray_collector_cpus: int = 1
    # in-process collection only: collect the next batch in a background thread, with a copy of the
    # policy as it was before this update, while this batch's update runs (PPO one update behind,
    # as in asynchronous PPO; the stored log-probs are the collecting policy's, so the ratio is
    # right). The updates then run torch on one thread beside the physics; not bit-reproducible
    # (the two threads draw from torch's one generator in either order)
    collect_ahead: bool = False

    def __post_init__(self) -> None:
        if isinstance(self.net, dict):
            self.net = NetConfig(**self.net)
        if isinstance(self.curriculum, dict):
            # a stored curriculum from before widen_success widened at carry_success
            stored = {"widen_success": self.curriculum.get("carry_success", 0.5), **self.curriculum}
            self.curriculum = CurriculumConfig(**stored)
        positive = ("num_envs", "horizon", "num_epochs", "ppo_minibatch", "amp_minibatch", "replay_size",
                    "checkpoint_every", "total_frames")
        for name in positive:
            v = getattr(self, name)
            if not isinstance(v, int) or v < 1:
                raise ValueError(f"{name} must be a positive int, got {v!r}")
        if self.amp_obs_steps < 2:
            raise ValueError(f"amp_obs_steps must be >= 2, got {self.amp_obs_steps}")
        for name in ("lr", "gamma", "lmbda", "clip_epsilon"):
            if not 0 < getattr(self, name) <= 1:
                raise ValueError(f"{name} must be in (0, 1], got {getattr(self, name)!r}")
        check_device_name(self.device)  # availability is checked where the trainer starts
        if not isinstance(self.collector_workers, int) or self.collector_workers < 0:
            raise ValueError(f"collector_workers must be an int >= 0, got {self.collector_workers!r}")
        if self.collector_workers > 1 and self.num_envs % self.collector_workers:
            raise ValueError(f"num_envs={self.num_envs} must be divisible by collector_workers="
                             f"{self.collector_workers}")
        if self.curriculum.enabled and (self.collector_workers > 1 or self.collector != "local"):
            raise ValueError("curriculum.enabled needs in-process collection (collector 'local', collector_workers "
                             f"0 or 1): the start mix is set on this process's env, got collector={self.collector!r}, "
                             f"collector_workers={self.collector_workers}")
        if self.collector not in COLLECTORS:
            raise ValueError(f"collector={self.collector!r}; choose one of {COLLECTORS}")
        if self.collector == "ray" and self.collector_workers < 1:
            raise ValueError(f"collector='ray' needs collector_workers >= 1 (the Ray actors), got {self.collector_workers}")
        if self.collector == "ray" and self.num_envs % self.collector_workers:
            raise ValueError(f"num_envs={self.num_envs} must be divisible by collector_workers="
                             f"{self.collector_workers} (the Ray actors)")
        for name in ("normalize_advantage", "normalize_value", "bf16", "collect_ahead"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"{name} must be true or false, got {getattr(self, name)!r}")
        if self.collect_ahead and (self.collector_workers > 1 or self.collector != "local"):
            raise ValueError("collect_ahead needs in-process collection (collector 'local', collector_workers 0 or "
                             f"1), got collector={self.collector!r}, collector_workers={self.collector_workers}")
        if not isinstance(self.ray_collector_cpus, int) or self.ray_collector_cpus < 1:
            raise ValueError(f"ray_collector_cpus must be a positive int, got {self.ray_collector_cpus!r}")
        if not isinstance(self.critic_warmup_iters, int) or self.critic_warmup_iters < 0:
            raise ValueError(f"critic_warmup_iters must be an int >= 0, got {self.critic_warmup_iters!r}")
        for name in ("eval_every", "eval_episodes", "eval_max_episode_steps", "eval_seed"):
            v, lo = getattr(self, name), 0 if name in ("eval_every", "eval_seed") else 1
            if not isinstance(v, int) or isinstance(v, bool) or v < lo:
                raise ValueError(f"{name} must be an int >= {lo}, got {v!r}")
        starts = eval_starts(self.eval_start)
        self.eval_rank = check_rank(self.eval_rank, starts)
        if self.eval_score not in EVAL_SCORES:
            raise ValueError(f"eval_score={self.eval_score!r}; choose one of {sorted(EVAL_SCORES)}")
        self.init = str(self.init) if self.init else "none"
        for name in ("torch_threads", "env_threads"):
            v = getattr(self, name)
            if not isinstance(v, int) or isinstance(v, bool) or v < 0:
                raise ValueError(f"{name} must be an int >= 0, got {v!r}")
        if not isinstance(self.reach_explore_radius, (int, float)) or not 0 < self.reach_explore_radius <= 5:
            raise ValueError(f"reach_explore_radius must be in (0, 5] m, got {self.reach_explore_radius!r}")
        for name in ("exploration_log_std", "exploration_arm_log_std", "reach_explore_log_std"):
            v = getattr(self, name)
            if v is None:
                continue
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not (math.isfinite(v) and -10 <= v <= 1):
                raise ValueError(f"{name} must be None or a number in [-10, 1] (log σ; AMP's -2.9), got {v!r}")
            if self.net.learn_log_std:
                raise ValueError(f"{name}={v!r} sets a fixed σ: it needs net.learn_log_std=False")
        if not isinstance(self.bounds_loss_coeff, (int, float)) or self.bounds_loss_coeff < 0:
            raise ValueError(f"bounds_loss_coeff must be a number >= 0, got {self.bounds_loss_coeff!r}")
        if not isinstance(self.lift_prior_coeff, (int, float)) or self.lift_prior_coeff < 0:
            raise ValueError(f"lift_prior_coeff must be a number >= 0, got {self.lift_prior_coeff!r}")
        if not isinstance(self.lift_prior_speed, (int, float)) or not self.lift_prior_speed > 0:
            raise ValueError(f"lift_prior_speed must be a number > 0 (clip frames a step), got {self.lift_prior_speed!r}")
        if self.lift_prior_phase not in LIFT_PRIOR_PHASES:
            raise ValueError(f"lift_prior_phase must be one of {sorted(LIFT_PRIOR_PHASES)}, got {self.lift_prior_phase!r}")
        if not isinstance(self.lift_prior_lookahead, int) or self.lift_prior_lookahead < 0:
            raise ValueError(f"lift_prior_lookahead must be an int >= 0 (clip frames), got {self.lift_prior_lookahead!r}")
        if self.lift_prior_from not in LIFT_PRIOR_TABLE_STARTS:
            raise ValueError(f"lift_prior_from must be one of {LIFT_PRIOR_TABLE_STARTS}, got {self.lift_prior_from!r}")
        if self.lift_prior_rows not in LIFT_PRIOR_ROWS:
            raise ValueError(f"lift_prior_rows must be one of {sorted(LIFT_PRIOR_ROWS)}, got {self.lift_prior_rows!r}")
        if not isinstance(self.lift_prior_steps, int) or self.lift_prior_steps < 1:
            raise ValueError(f"lift_prior_steps must be an int >= 1, got {self.lift_prior_steps!r}")
        if not isinstance(self.put_prior_coeff, (int, float)) or not (self.put_prior_coeff >= 0 and math.isfinite(self.put_prior_coeff)):
            raise ValueError(f"put_prior_coeff must be a finite number >= 0, got {self.put_prior_coeff!r}")
        if not isinstance(self.put_prior_radius, (int, float)) or not (math.isfinite(self.put_prior_radius) and self.put_prior_radius > 0):
            raise ValueError(f"put_prior_radius must be a finite number > 0 (m), got {self.put_prior_radius!r}")
        if not isinstance(self.put_prior_lookback, int) or self.put_prior_lookback < 0:
            raise ValueError(f"put_prior_lookback must be an int >= 0 (clip frames), got {self.put_prior_lookback!r}")
        if not isinstance(self.anchor_coeff, (int, float)) or not (self.anchor_coeff >= 0 and math.isfinite(self.anchor_coeff)):
            raise ValueError(f"anchor_coeff must be a finite number >= 0, got {self.anchor_coeff!r}")
        anchor_codes(self.anchor_starts)  # raises naming a bad start type
        r = self.anchor_free_radius
        if isinstance(r, bool) or not isinstance(r, (int, float)) or not (math.isfinite(r) and r >= 0):
            raise ValueError(f"anchor_free_radius must be a finite number of metres >= 0 (0: off), got {r!r}")
        if not isinstance(self.amp_replay_keep_prob, (int, float)) or not 0 <= self.amp_replay_keep_prob <= 1:
            raise ValueError(f"amp_replay_keep_prob must be in [0, 1], got {self.amp_replay_keep_prob!r}")
        if self.adam_impl not in ADAM_IMPLS:
            raise ValueError(f"adam_impl={self.adam_impl!r}; choose one of {ADAM_IMPLS}")
        if self.loss_critic_type not in ("l1", "l2", "smooth_l1"):
            raise ValueError(f"loss_critic_type={self.loss_critic_type!r}")
        self.env_kwargs = dict(self.env_kwargs)

    @property
    def from_scratch(self) -> bool:
        """Whether the networks start fresh (``init`` "none")."""
        return self.init.lower() == "none"

    @property
    def frames_per_iteration(self) -> int:
        return self.num_envs * self.horizon

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "AmpConfig":
        """The config stored by ``to_dict``; fields that a checkpoint predates take the value that
        reproduces what it ran with (``PRE_FIELD_VALUES``), not today's default."""
        known = {f.name for f in fields(cls)}
        d = {**{k: v for k, v in PRE_FIELD_VALUES.items() if k not in d}, **d}
        return cls(**{k: v for k, v in d.items() if k in known})


# network fields that must equal the initialising checkpoint's, so its actor loads unchanged
ACTOR_NET_FIELDS = ("actor_hidden", "activation", "distribution", "log_std_init", "leg_log_std", "learn_log_std", "obs_clip",
                    "disc_hidden")


def adopt_checkpoint_config(cfg: AmpConfig, src: dict[str, Any]) -> AmpConfig:
    """``cfg`` with the actor/discriminator architecture and ``amp_obs_steps`` of the checkpoint config ``src``.

    The actor and the discriminator are loaded unchanged, so their shapes come from the
    checkpoint, whatever the preset says; the critic (new) keeps the preset's ``critic_hidden``.
    """
    src_net = src.get("net", {})
    net = replace(cfg.net, **{k: (tuple(v) if isinstance(v, list) else v)
                              for k, v in src_net.items() if k in ACTOR_NET_FIELDS})
    return replace(cfg, net=net, amp_obs_steps=int(src.get("amp_obs_steps", cfg.amp_obs_steps)))


def fast_bf16() -> bool:
    """Whether this machine runs bfloat16 matrix products natively (a CUDA GPU, or AVX512-BF16/AMX)."""
    import torch

    if torch.cuda.is_available():
        return True
    cpu = getattr(torch, "cpu", None)
    return bool(getattr(cpu, "_is_avx512_bf16_supported", lambda: False)()
                or getattr(cpu, "_is_amx_tile_supported", lambda: False)())


def _cpu() -> AmpConfig:
    # [256,256] actor, [256,128] critic/discriminator: updates 0.34 s per 2048 frames on one core
    # against 0.71 s for [512,256] (docs/benchmarks.md), so training keeps pace with the physics
    net = NetConfig(actor_hidden=(256, 256), critic_hidden=(256, 128), disc_hidden=(256, 128))
    return AmpConfig(num_envs=64, horizon=32, num_epochs=2, ppo_minibatch=1024, amp_minibatch=512, lr=1e-4,
                     replay_size=32768, total_frames=2_000_000, checkpoint_every=25, net=net, bf16=fast_bf16())


def _tiny() -> AmpConfig:
    net = NetConfig(actor_hidden=(32,), critic_hidden=(32,), disc_hidden=(32,))
    return AmpConfig(num_envs=4, horizon=8, num_epochs=2, ppo_minibatch=16, amp_minibatch=16, lr=1e-3,
                     replay_size=256, total_frames=4 * 8 * 3, checkpoint_every=1, net=net)


def _cpu_curriculum() -> AmpConfig:
    """The cpu preset on issue 14's easy aligned task, with the start-mix curriculum (holding →
    stand point → default starts), 10-s episodes (a 1–3 m carry needs a few seconds) and the task
    reward only: at equal frames and minutes (1.95 M, 31 min on one core) it learnt every
    holding-start stage faster than AMP 0.5 / 0.5 (success 0.17 vs 0.01, falls 0.23 vs 0.48;
    docs/benchmarks.md, session 6). The style reward: ``--set task_reward_weight=0.5 style_reward_weight=0.5``."""
    from coohoi_envs.config import PRESETS as ENV_PRESETS

    # r_face at 0.3 and r_carry_speed at 0.4 (SPEC §5 has 0.2 and none): carrying then pays 0.79
    # a step against 0.44 for holding still (carry_incentive.py); SPEC's weights pay holding still
    # nearly as much, and session 14's runs with them learnt to hold, not carry (docs/benchmarks.md)
    env = dict(ENV_PRESETS["easy_aligned"], max_episode_steps=300, face_weight=0.3, carry_speed_weight=0.4)
    base = _cpu()
    # the first policy's legs stand (session 6: from default starts every policy fell within 1.1 s,
    # where holding the standing pose stays up), and a quarter of the first starts are default starts,
    # a step or two from the stand point at first (session 7's never walked the 0.35–2.5 m)
    net = replace(base.net, init_action="standing_legs")
    # grip starts (hands on the resting box's grip points, the pick-up clip's last frame before the
    # lift) and lift starts (its frames during the lift, box 0–0.7 m up) between them and the holding
    # starts: in sessions 8–9 neither stand-point nor grip starts ever produced a lift, so the lift
    # is learnt backwards from the box in the air. 500 episodes per widening step: 1000
    # default-start episodes of 10 s at a quarter of the starts took ~10 min a step. Approach steps
    # of 0.1: session 9's walk fell apart when its 0.2 → 0.4 step came (falls 0.41 → 0.82–0.89)
    # holding starts' targets at their full 1-3 m from the first iteration: at 0.2 of it a carry of
    # one fixed length (~0.75 m, whatever the target) passed, and the carry curriculum rarely moved
    # widen the walk at a smoothed reached rate of 0.3 (not 0.5): session 17's 2-hour run with it
    # halved the falls from default starts (47.9 → 19.9 %); and the state-indexed lift prior on grip
    # starts: with both, session 18's run is the first to lift the box from the floor by SPEC §6
    # (4.7 % of grip starts; docs/benchmarks.md). The run with neither: --set lift_prior_coeff=0
    # curriculum.widen_reached=0.5
    curriculum = CurriculumConfig(
        enabled=True, target_scale_start=1.0, approach_scale_start=0.2, approach_scale_step=0.1, widen_min_episodes=500,
        widen_reached=0.3,
        mix_start={"holding": 0.25, "lift": 0.2, "grip": 0.15, "stand_point": 0.1, "default": 0.3},
        mix_carried={"holding": 0.15, "lift": 0.2, "grip": 0.15, "stand_point": 0.15, "default": 0.35},
        mix_lifted={"holding": 0.1, "lift": 0.1, "grip": 0.1, "stand_point": 0.15, "default": 0.55})
    # score the policy every 500 iterations (1 M frames, ~9 min) from 128 holding starts of SPEC's
    # 20 s and keep the best as best.pt: session 26's holding success swung 0-37 % between
    # checkpoints 10 minutes apart (docs/benchmarks.md)
    return replace(base, env_kwargs=env, curriculum=curriculum, net=net, total_frames=20_000_000,
                   task_reward_weight=1.0, style_reward_weight=0.0, lift_prior_coeff=1.0, eval_every=500)


PRESETS = {"paper": AmpConfig, "cpu": _cpu, "cpu-curriculum": _cpu_curriculum, "tiny": _tiny}


def preset(name: str, presets: Optional[dict] = None, **overrides: Any) -> AmpConfig:
    """A preset's config with field overrides (``net`` / ``curriculum`` may be a dict of the nested
    config's fields to change; ``env_kwargs`` is merged into the preset's).

    ``presets``: the name → factory table (default: the AMP presets; MAPPO passes its own).
    """
    presets = PRESETS if presets is None else presets
    if name not in presets:
        raise ValueError(f"preset={name!r}; choose one of {sorted(presets)}")
    return apply_overrides(presets[name](), **overrides)


def apply_overrides(cfg: Any, **overrides: Any) -> Any:
    """``cfg`` (an AMP or MAPPO config) with field overrides: ``net`` / ``curriculum`` a dict of the
    nested config's fields to change, ``env_kwargs`` merged into the config's (a preset's or a
    resumed run's task is changed, not replaced)."""
    for sub in ("net", "curriculum"):  # nested dataclasses take a dict of the fields to change
        part = overrides.pop(sub, None)
        if part:
            cfg = replace(cfg, **{sub: replace(getattr(cfg, sub), **part)})
    if "env_kwargs" in overrides:
        cfg = replace(cfg, env_kwargs={**cfg.env_kwargs, **overrides.pop("env_kwargs")})
    return replace(cfg, **overrides)


def parse_assignments(items: Sequence[str]) -> dict[str, Any]:
    """``["lr=3e-4", "net.actor_hidden=64,64", "init=mixed"]`` → nested dict of Python values."""
    out: dict[str, Any] = {}
    for item in items:
        if "=" not in item:
            raise ValueError(f"expected KEY=VALUE, got {item!r}")
        key, raw = item.split("=", 1)
        if raw.lower() in ("true", "false"):  # as users type booleans on a command line
            value = raw.lower() == "true"
        else:
            try:
                value = ast.literal_eval(raw)
            except (ValueError, SyntaxError):
                value = raw  # a bare string
        parts = key.split(".")
        d = out
        for p in parts[:-1]:
            d = d.setdefault(p, {})
        d[parts[-1]] = value
    return out

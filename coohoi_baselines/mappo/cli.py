"""``coohoi train mappo``: cooperative carrying with a shared actor and a centralised critic."""

from __future__ import annotations

import argparse
from typing import Any

from ..amp.cli import run_training
from .config import PRESETS, MappoConfig, parse_assignments, preset


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("mappo", help="MAPPO (+ AMP style reward), cooperative carry, from a single-agent skill")
    p.add_argument("--num-agents", type=int, default=None, help="humanoids per world (default 2)")
    p.add_argument("--object", default=None, help="object category (default long_box)")
    p.add_argument("--init", default=None, metavar="RUN_OR_CHECKPOINT|none",
                   help="AMP run/checkpoint whose actor and discriminator start the training; 'none' = from scratch")
    p.add_argument("--preset", default="cpu", choices=sorted(PRESETS), help="config preset (default cpu)")
    p.add_argument("--num-envs", type=int, default=None, help="parallel worlds (preset's by default)")
    p.add_argument("--total-frames", type=int, default=None, help="world-steps to train for (N agent-steps each)")
    p.add_argument("--out", required=True, help="run directory (checkpoint.pt, metrics.csv, tb/, config.json)")
    p.add_argument("--seed", type=int, default=None)
    p.add_argument("--device", default=None, help="auto | cpu | cuda (default: the preset's, auto = CUDA when present)")
    p.add_argument("--checkpoint-every", type=int, default=None, help="iterations between checkpoints")
    p.add_argument("--workers", type=int, default=None,
                   help="collector worker processes (TorchRL MultiSyncCollector); default: collect in-process")
    p.add_argument("--critic-warmup", type=int, default=None, metavar="ITERS",
                   help="critic-only iterations before the actor trains (preset's by default)")
    p.add_argument("--no-stand-point", action="store_true", help="ablation: stand-point observation zeroed")
    p.add_argument("--no-dynamics-obs", action="store_true",
                   help="ablation: object velocity/angular velocity observation zeroed (see docs/baselines.md)")
    p.add_argument("--no-reverse-walk", action="store_true",
                   help="ablation: no backward clips for the discriminator, forward-only face reward")
    p.add_argument("--resume", action="store_true", help="continue from <out>/checkpoint.pt (its config)")
    p.add_argument("--set", nargs="*", default=[], metavar="FIELD=VALUE",
                   help="MappoConfig overrides, e.g. lr=3e-5 num_epochs=4 net.critic_hidden=256,128")
    p.add_argument("--env-set", nargs="*", default=[], metavar="FIELD=VALUE",
                   help="CarryConfig overrides, e.g. mass=15,25 target_distance=2,5")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def config_from_args(args: argparse.Namespace) -> MappoConfig:
    """The run's config: the preset, ``--set``/``--env-set`` and the named flags (flags win)."""
    overrides: dict[str, Any] = parse_assignments(args.set)
    env_kwargs = dict(overrides.pop("env_kwargs", {}))
    env_kwargs.update(parse_assignments(args.env_set))
    named = (("num_agents", args.num_agents), ("object", args.object), ("init", args.init),
             ("num_envs", args.num_envs), ("total_frames", args.total_frames), ("seed", args.seed),
             ("device", args.device), ("checkpoint_every", args.checkpoint_every),
             ("critic_warmup_iters", args.critic_warmup), ("collector_workers", args.workers))
    for field, value in named:
        if value is not None:
            overrides[field] = value
    for flag in ("no_stand_point", "no_dynamics_obs", "no_reverse_walk"):
        if getattr(args, flag):
            overrides[flag] = True
    overrides["env_kwargs"] = env_kwargs
    return preset(args.preset, **overrides)


def run(args: argparse.Namespace) -> int:
    from .trainer import MappoTrainer

    return run_training(args, MappoConfig, MappoTrainer, _new_config)


def _new_config(args: argparse.Namespace) -> MappoConfig:
    if args.init is None:
        print("note: no --init given: training from scratch (the paper's baseline); pass --init RUN for CooHOI")
    return config_from_args(args)

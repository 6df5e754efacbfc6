"""``coohoi train mappo``: cooperative carrying with a shared actor and a centralised critic."""

from __future__ import annotations

import argparse

from coohoi_envs.cli import positive_int
from coohoi_envs.objects import OBJECT_CATEGORIES

from ..amp.cli import add_training_arguments, run_training, training_overrides
from .config import PRESETS, MappoConfig, preset


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("mappo", help="MAPPO (+ AMP style reward), cooperative carry, from a single-agent skill")
    p.add_argument("--num-agents", type=positive_int, default=None, help="humanoids per world (default 2)")
    p.add_argument("--object", default=None, choices=sorted(OBJECT_CATEGORIES), help="object category (default long_box)")
    add_training_arguments(p, PRESETS, frames="world-steps to train for (N agent-steps each)",
                           set_example="lr=3e-5 num_epochs=4 net.critic_hidden=256,128",
                           env_set_example="mass=15,25 target_distance=2,5")
    p.add_argument("--no-stand-point", action="store_true", help="ablation: stand-point observation zeroed")
    p.add_argument("--no-dynamics-obs", action="store_true",
                   help="ablation: each agent observes the whole object's bounding box instead of its handle's "
                        "(whole_object_obs, docs/baselines.md)")
    p.add_argument("--no-reverse-walk", action="store_true",
                   help="ablation: no backward clips for the discriminator, forward-only face reward")
    p.set_defaults(func=run)


def config_from_args(args: argparse.Namespace) -> MappoConfig:
    """The run's config: the preset, ``--set``/``--env-set`` and the named flags (flags win)."""
    overrides = training_overrides(args, MappoConfig, num_agents=args.num_agents, object=args.object)
    for flag in ("no_stand_point", "no_dynamics_obs", "no_reverse_walk"):
        if getattr(args, flag):
            overrides[flag] = True
    return preset(args.preset, **overrides)


def run(args: argparse.Namespace) -> int:
    from .trainer import MappoTrainer

    return run_training(args, MappoConfig, MappoTrainer, _new_config)


def _new_config(args: argparse.Namespace) -> MappoConfig:
    if args.init is None:
        print("note: no --init given: training from scratch (the paper's baseline); pass --init RUN for CooHOI")
    return config_from_args(args)

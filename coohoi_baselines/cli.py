"""``coohoi train ALGO ...`` and ``coohoi evaluate RUN_OR_CHECKPOINT ...``.

Trainers register as ``TRAIN_COMMANDS`` (name → "module:function" adding a sub-subparser) and
checkpoint kinds as ``EVALUATORS`` (checkpoint ``"kind"`` → "module:function"), so the MAPPO
trainer adds ``"mappo"`` to each without touching the AMP code.
"""

from __future__ import annotations

import argparse
import importlib
from typing import Any, Callable

from coohoi_envs.cli import UsageError, nonnegative_float, positive_float, positive_int, register, user_input

TRAIN_COMMANDS: dict[str, str] = {
    "amp": "coohoi_baselines.amp.cli:add_parser",
    "mappo": "coohoi_baselines.mappo.cli:add_parser",
}
EVALUATORS: dict[str, str] = {
    "amp": "coohoi_baselines.amp.evaluate:evaluate_amp",
    "mappo": "coohoi_baselines.mappo.evaluate:evaluate_mappo",
}


def _load(spec: str) -> Callable[..., Any]:
    module, func = spec.split(":")
    return getattr(importlib.import_module(module), func)


def add_train_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("train", help="train a baseline (amp, mappo)")
    sub = p.add_subparsers(dest="algo", metavar="ALGO")
    sub.required = True
    for name, spec in TRAIN_COMMANDS.items():
        register(sub, name, spec)  # a trainer whose extra is missing says which to install


def add_evaluate_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("evaluate", help="evaluate a run or checkpoint; prints the paper-format table")
    p.add_argument("run", metavar="RUN_OR_CHECKPOINT", nargs="?", default=None,
                   help="run directory (its checkpoint.pt) or checkpoint file")
    p.add_argument("--pretrained", default=None, metavar="NAME",
                   help="evaluate a shipped policy (coohoi_baselines.pretrained) or a policy file instead of a run")
    p.add_argument("--episodes", type=positive_int, default=1024, help="episodes per seed (default 1024)")
    p.add_argument("--seeds", type=positive_int, default=4,
                   help="evaluation seeds (default 4): episode seeds 1000, 1001, ...")
    p.add_argument("--obs-noise", type=nonnegative_float, nargs="+", default=[0.0], metavar="LEVEL",
                   help="observation-noise levels; level L = Gaussian std L*--noise-unit m on the task features")
    p.add_argument("--noise-unit", type=positive_float, default=0.01, help="metres of noise std per level (default 0.01)")
    p.add_argument("--env-set", nargs="*", default=[], metavar="FIELD=VALUE",
                   help="CarryConfig overrides for evaluation, e.g. mass=10,10 target_distance=1,20")
    p.add_argument("--num-agents", type=positive_int, nargs="+", default=None, metavar="N",
                   help="cooperative runs: agent counts to evaluate the shared actor with, e.g. 2 4 "
                        "(default: the run's own)")
    p.add_argument("--device", default="auto", help="auto (CUDA when present) | cpu | cuda")
    p.add_argument("--video", default=None, metavar="OUT.mp4",
                   help="also render two episodes of world 0 (all its agents)")
    p.add_argument("--out", default=None, help="table path stem (default <run>/eval → eval.csv, eval.md)")
    p.add_argument("--stochastic", action="store_true",
                   help="sample the policy's actions as in training (rows marked so; default: deterministic means)")
    p.add_argument("--no-reference", action="store_true",
                   help="skip the reference controllers (random actions, hold the start pose) on the same seeds")
    p.set_defaults(func=_run_evaluate)


def _run_evaluate_pretrained(args: argparse.Namespace) -> int:
    from pathlib import Path

    from . import pretrained
    from .amp.cli import check_env_overrides
    from .amp.config import parse_assignments
    from .amp.evaluate import evaluate_pretrained
    from .common.evaluation import markdown_table

    with user_input("--pretrained"):
        policy = pretrained.load(args.pretrained)
    with user_input("--env-set"):
        env_overrides = parse_assignments(args.env_set)
    check_env_overrides(env_overrides)
    stem = Path(args.out) if args.out else Path(f"eval_{policy.name or 'pretrained'}")
    rows = evaluate_pretrained(args.pretrained, stem, episodes=args.episodes, seeds=args.seeds,
                               obs_noise=args.obs_noise, noise_unit=args.noise_unit, env_overrides=env_overrides,
                               device=args.device, video=Path(args.video) if args.video else None,
                               reference=not args.no_reference, stochastic=args.stochastic)
    print(markdown_table(rows))
    return 0


def _run_evaluate(args: argparse.Namespace) -> int:
    from pathlib import Path

    from .amp.cli import check_env_overrides
    from .amp.config import parse_assignments
    from .common.checkpoint import load_checkpoint, resolve_checkpoint
    from .common.device import resolve_device
    from .common.evaluation import markdown_table

    if (args.run is None) == (args.pretrained is None):
        raise UsageError("give RUN_OR_CHECKPOINT or --pretrained NAME (one of them)")
    if args.pretrained is not None:
        return _run_evaluate_pretrained(args)
    try:
        path = resolve_checkpoint(args.run)
    except FileNotFoundError:
        raise UsageError(f"RUN_OR_CHECKPOINT {args.run}: no checkpoint there; pass the --out folder of a "
                         "coohoi train run (it holds checkpoint.pt) or a checkpoint .pt file") from None
    with user_input("--device"):
        resolve_device(args.device)
    with user_input("--env-set"):
        env_overrides = parse_assignments(args.env_set)
    check_env_overrides(env_overrides)
    with user_input("RUN_OR_CHECKPOINT"):
        kind = load_checkpoint(path).get("kind")
    if kind not in EVALUATORS:
        raise UsageError(f"RUN_OR_CHECKPOINT {args.run}: checkpoint kind {kind!r} has no evaluator "
                         f"(known: {sorted(EVALUATORS)})")
    extra = {}
    if getattr(args, "num_agents", None):
        if kind == "amp" and args.num_agents != [1]:
            raise UsageError("--num-agents applies to cooperative (mappo) runs; drop it for this amp run")
        if kind != "amp":
            extra["num_agents"] = args.num_agents
    rows = _load(EVALUATORS[kind])(
        path, episodes=args.episodes, seeds=args.seeds, obs_noise=args.obs_noise, noise_unit=args.noise_unit,
        env_overrides=env_overrides, device=args.device,
        video=Path(args.video) if args.video else None, out_stem=Path(args.out) if args.out else None,
        reference=not args.no_reference, stochastic=args.stochastic, **extra,
    )
    print(markdown_table(rows))
    return 0

"""``coohoi train ALGO ...`` and ``coohoi evaluate RUN_OR_CHECKPOINT ...``.

Trainers register as ``TRAIN_COMMANDS`` (name → "module:function" adding a sub-subparser) and
checkpoint kinds as ``EVALUATORS`` (checkpoint ``"kind"`` → "module:function"), so the MAPPO
trainer adds ``"mappo"`` to each without touching the AMP code.
"""

from __future__ import annotations

import argparse
import sys
import importlib
from typing import Any, Callable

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
        try:
            _load(spec)(sub)
        except ImportError as err:  # one trainer missing must not take the others down
            q = sub.add_parser(name, help=f"(unavailable: {err})")
            q.set_defaults(func=lambda args, e=err: sys.exit(f"coohoi train {args.algo}: {e}"))


def add_evaluate_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("evaluate", help="evaluate a run or checkpoint; prints the paper-format table")
    p.add_argument("run", metavar="RUN_OR_CHECKPOINT", help="run directory (its checkpoint.pt) or checkpoint file")
    p.add_argument("--episodes", type=int, default=1024, help="episodes per seed (default 1024)")
    p.add_argument("--seeds", type=int, default=4, help="evaluation seeds (default 4)")
    p.add_argument("--obs-noise", type=float, nargs="+", default=[0.0], metavar="LEVEL",
                   help="observation-noise levels; level L = Gaussian std L*--noise-unit m on the task features")
    p.add_argument("--noise-unit", type=float, default=0.01, help="metres of noise std per level (default 0.01)")
    p.add_argument("--env-set", nargs="*", default=[], metavar="FIELD=VALUE",
                   help="CarryConfig overrides for evaluation, e.g. mass=10,10 target_distance=1,20")
    p.add_argument("--num-agents", type=int, nargs="+", default=None, metavar="N",
                   help="cooperative runs: agent counts to evaluate the shared actor with, e.g. 2 4 "
                        "(default: the run's own)")
    p.add_argument("--device", default="auto", help="auto (CUDA when present) | cpu | cuda")
    p.add_argument("--video", default=None, metavar="OUT.mp4",
                   help="also render two episodes of world 0 (all its agents)")
    p.add_argument("--out", default=None, help="table path stem (default <run>/eval → eval.csv, eval.md)")
    p.set_defaults(func=_run_evaluate)


def _run_evaluate(args: argparse.Namespace) -> int:
    from pathlib import Path

    from .amp.config import parse_assignments
    from .common.checkpoint import load_checkpoint
    from .common.evaluation import markdown_table

    kind = load_checkpoint(args.run).get("kind")
    if kind not in EVALUATORS:
        raise SystemExit(f"coohoi evaluate: checkpoint kind {kind!r} has no evaluator (known: {sorted(EVALUATORS)})")
    extra = {}
    if getattr(args, "num_agents", None):
        if kind == "amp" and args.num_agents != [1]:
            raise SystemExit("coohoi evaluate: --num-agents applies to cooperative (mappo) runs")
        if kind != "amp":
            extra["num_agents"] = args.num_agents
    rows = _load(EVALUATORS[kind])(
        args.run, episodes=args.episodes, seeds=args.seeds, obs_noise=args.obs_noise, noise_unit=args.noise_unit,
        env_overrides=parse_assignments(args.env_set), device=args.device,
        video=Path(args.video) if args.video else None, out_stem=Path(args.out) if args.out else None, **extra,
    )
    print(markdown_table(rows))
    return 0

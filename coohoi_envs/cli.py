"""``coohoi``: one command line with subcommands (demo, render, motions, train, evaluate, ...).

Each subcommand lives in its own module and registers itself with ``add_parser(subparsers)``;
this file only lists them, so adding a command never touches the others.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from typing import Callable, Optional, Sequence

# command → "module:function" that adds its parser (imported lazily: torch stays out of env commands)
COMMANDS: dict[str, str] = {
    "demo": "coohoi_envs.demo:add_parser",
    "render": "coohoi_envs.render_cli:add_parser",
    "motions": "coohoi_envs.motions.cli:add_motions_subparser",
    "train": "coohoi_baselines.cli:add_train_parser",
    "evaluate": "coohoi_baselines.cli:add_evaluate_parser",
    "reproduce": "coohoi_baselines.reproduce:add_parser",
}


def _loader(spec: str) -> Callable[[argparse._SubParsersAction], None]:
    module, func = spec.split(":")
    return getattr(importlib.import_module(module), func)


def build_parser(commands: Optional[dict[str, str]] = None) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="coohoi", description="coohoi: cooperative humanoid–object interaction on MuJoCo")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name, spec in (commands or COMMANDS).items():
        try:
            _loader(spec)(sub)
        except ImportError as err:  # an optional extra is missing: say so when the command is used
            p = sub.add_parser(name, help=f"(unavailable: {err})")
            p.set_defaults(func=lambda args, e=err: sys.exit(f"coohoi {args.command}: {e}"))
    return parser


def main(argv: Optional[Sequence[str]] = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    result = args.func(args)
    return int(result or 0)


if __name__ == "__main__":
    sys.exit(main())

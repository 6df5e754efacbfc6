"""``coohoi plot RUN``: a run's training curves as a PNG, from its metrics.csv.

``coohoi train`` writes ``RUN/curves.png`` when it finishes; a run stopped before that (a timeout,
Ctrl-C, a killed machine) or still going has only its ``metrics.csv``, which this reads.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from coohoi_envs.cli import UsageError


def cmd_plot(args: argparse.Namespace) -> int:
    from .amp.cli import write_curves

    run = Path(args.run)
    if not (run / "metrics.csv").is_file():
        raise UsageError(f"RUN {run}: no metrics.csv there; pass the --out folder of a coohoi train run")
    if args.out is not None and Path(args.out).suffix.lower() != ".png":
        raise UsageError(f"--out {args.out}: the curves are a PNG; give a path ending in .png")
    out = write_curves(run, args.title or f"coohoi train: {run.name}", Path(args.out) if args.out else None)
    print(f"wrote {out}")
    return 0


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = subparsers.add_parser("plot", help="a training run's curves (rewards, success rate) from its metrics.csv → PNG")
    p.add_argument("run", metavar="RUN", help="run directory (the --out of coohoi train), finished or not")
    p.add_argument("--out", default=None, help="PNG to write (default: RUN/curves.png)")
    p.add_argument("--title", default=None, help="figure title (default: the run's folder name)")
    p.set_defaults(func=cmd_plot)
    return p

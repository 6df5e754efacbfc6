"""``coohoi export RUN --name NAME``: a trained AMP run's policy as a shipped policy-only file.

The card records what a user needs to trust and reproduce the file: the training command (the
run's ``command.txt``, written by ``coohoi train``), the commit, frames, training wall time (the
run's summed iteration times), and the evaluation tables given with ``--eval``.
"""

from __future__ import annotations

import argparse
import csv
import subprocess
from pathlib import Path
from typing import Optional

from coohoi_envs.cli import UsageError, user_input
from coohoi_envs.config import evaluation_kwargs

from . import HERE, export


def training_minutes(run: Path, up_to_iteration: Optional[int] = None) -> Optional[float]:
    """Summed iteration wall time of a run's metrics.csv, minutes (None without one); with
    ``up_to_iteration``, of its rows up to that iteration only (a snapshot copied mid-run)."""
    path = run / "metrics.csv"
    if not path.is_file():
        return None
    with open(path, newline="") as fh:
        return sum(float(r["time/iteration_s"]) for r in csv.DictReader(fh) if r.get("time/iteration_s")
                   and (up_to_iteration is None or int(r["iteration"]) <= up_to_iteration)) / 60.0


def source_commit() -> Optional[str]:
    """The package checkout's commit (short hash), or None outside a git checkout."""
    try:
        out = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=HERE, capture_output=True, text=True,
                             timeout=10)
    except (OSError, subprocess.TimeoutExpired):
        return None
    if out.returncode != 0:
        return None
    return out.stdout.strip() or None


def cmd_export(args: argparse.Namespace) -> int:
    from ..common.checkpoint import load_checkpoint, resolve_checkpoint

    run = Path(args.run)
    try:
        path = resolve_checkpoint(run)
    except FileNotFoundError:
        raise UsageError(f"RUN {run}: no checkpoint there; pass the --out folder of a coohoi train amp run") from None
    with user_input("RUN"):
        ckpt = load_checkpoint(path)
    if ckpt.get("kind") != "amp":
        raise UsageError(f"RUN {run}: a {ckpt.get('kind')!r} checkpoint; export takes single-agent AMP runs")
    run_dir = path.parent
    command = args.train_command
    if command is None and (run_dir / "command.txt").is_file():
        command = (run_dir / "command.txt").read_text().strip().splitlines()[-1]
    if not command:
        raise UsageError(f"RUN {run}: no command.txt (runs before it was written); give --command 'coohoi train ...'")
    evaluation = {}
    for e in args.eval:
        p = Path(e)
        if not p.is_file():
            raise UsageError(f"--eval {e}: no such file; pass the eval.md that coohoi evaluate wrote")
        evaluation[p.stem] = p.read_text()
    cfg = ckpt["config"]
    card = {"command": command, "commit": args.commit or source_commit(), "frames": int(ckpt["frames"]),
            "iterations": int(ckpt["iteration"]), "wall_minutes": training_minutes(run_dir, int(ckpt["iteration"])),
            "env_id": cfg["env_id"], "evaluation": evaluation, "notes": args.notes or ""}
    out = Path(args.out) if args.out else HERE / f"{args.name}.pt"
    export(ckpt, out, args.name, evaluation_kwargs(cfg["env_kwargs"]), card)  # the config it is evaluated on
    print(f"wrote {out} ({out.stat().st_size / 1e3:.0f} kB): {card['frames']} frames, "
          f"{float('nan') if card['wall_minutes'] is None else card['wall_minutes']:.0f} min, {len(evaluation)} evaluation table(s)")
    return 0


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = subparsers.add_parser("export", help="a trained AMP run's policy as a policy-only file (coohoi_baselines.pretrained)")
    p.add_argument("run", metavar="RUN", help="run directory (its checkpoint.pt) or checkpoint file")
    p.add_argument("--name", required=True, help="policy name: pretrained.load(NAME), coohoi demo --policy NAME")
    p.add_argument("--out", default=None, help="file to write (default: inside the package, <name>.pt)")
    p.add_argument("--eval", nargs="*", default=[], metavar="EVAL.md", help="evaluation tables for the card")
    p.add_argument("--command", dest="train_command", default=None, help="training command for the card (default: RUN/command.txt)")
    p.add_argument("--commit", default=None, help="commit for the card (default: this checkout's)")
    p.add_argument("--notes", default=None, help="a line for the card (what the policy does and does not)")
    p.set_defaults(func=cmd_export)
    return p

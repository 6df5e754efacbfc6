"""Stage metrics (SPEC §6) of a training run's checkpoint snapshots against wall-clock minutes.

Each snapshot (``snap_<M>min.pt``, copied from a run's checkpoint every few minutes) is evaluated
with deterministic actions from each start type separately on the run's own task config (its
training-only aids off, as ``coohoi evaluate`` scores it), and the curve is printed as a table,
with the reference controllers' rows on the same episodes, and drawn to a PNG.

    python benchmarks/learning_curve.py runs/A --episodes 128 --starts default holding stand_point [--max-episode-steps 600]
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from coohoi_baselines.amp.config import AmpConfig  # noqa: E402
from coohoi_baselines.amp.evaluate import load_policy  # noqa: E402
from coohoi_baselines.common.checkpoint import load_checkpoint  # noqa: E402
from coohoi_baselines.common.evaluation import REFERENCE_CONTROLLERS  # noqa: E402
from coohoi_baselines.common.periodic_eval import PeriodicEvaluator  # noqa: E402
from coohoi_envs.terms.stage_metrics import STAGES  # noqa: E402

STAGE_COLS = STAGES


def evaluate(actor_or_ctrl, evaluator: PeriodicEvaluator, reference=None) -> dict:
    """Stage metrics on ``evaluator``'s episodes: SPEC's env, as `coohoi evaluate` scores it (the
    run's training-only aids, drop termination and near targets, off), so a snapshot is scored on
    the task and not on what it trained with; ``reference``: a reference controller's class."""
    actor = reference(evaluator.env, seed=evaluator.seed) if reference is not None else actor_or_ctrl
    return evaluator(actor)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("run", type=Path, help="run directory holding snap_<M>min.pt files")
    p.add_argument("--episodes", type=int, default=128)
    p.add_argument("--seed", type=int, default=1000)
    p.add_argument("--starts", nargs="+", default=["default", "holding"])
    p.add_argument("--every", type=int, default=1, help="evaluate every k-th snapshot")
    p.add_argument("--png", type=Path, default=None)
    p.add_argument("--max-episode-steps", type=int, default=None,
                   help="episode length in control steps (SPEC's 20-s evaluation: 600); default: the run's")
    p.add_argument("--no-reference", action="store_true", help="skip the reference controllers' rows")
    p.add_argument("--append", action="store_true",
                   help="keep RUN/learning_curve.json's rows and evaluate only the snapshots it lacks (a run still training)")
    args = p.parse_args(argv)
    if args.max_episode_steps is not None and args.max_episode_steps < 1:
        p.error(f"--max-episode-steps {args.max_episode_steps} must be >= 1")
    snaps = sorted(args.run.glob("snap_*min.pt"), key=lambda q: int(re.findall(r"\d+", q.stem)[0]))
    snaps = snaps[:: args.every]
    if not snaps:
        raise SystemExit(f"no snap_<M>min.pt in {args.run}")
    first = snaps[0]
    results: dict = {"curve": [], "reference": {}}
    stored = args.run / "learning_curve.json"
    if args.append and stored.exists():
        results = json.loads(stored.read_text())
        # rows (and reference rows) lacking one of --starts are redone, not kept beside their redo
        results["curve"] = [r for r in results["curve"] if all(s in r for s in args.starts)]
        if not all(s in ref for ref in results["reference"].values() for s in args.starts):
            results["reference"] = {}
        done = {r["minutes"] for r in results["curve"]}
        snaps = [q for q in snaps if int(re.findall(r"\d+", q.stem)[0]) not in done]
    # one evaluator per start, on the run's task (every snapshot of a run shares its config)
    cfg = AmpConfig.from_dict(load_checkpoint(first, map_location="cpu")["config"])
    evaluators = {s: PeriodicEvaluator(cfg.env_id, cfg.env_kwargs, s, args.episodes, args.max_episode_steps, args.seed)
                  for s in args.starts}
    for snap in snaps:
        ckpt = load_checkpoint(snap, map_location="cpu")
        _, actor = load_policy(ckpt, "cpu")
        minutes = int(re.findall(r"\d+", snap.stem)[0])
        row = {"minutes": minutes, "frames": int(ckpt["frames"])}
        for start in args.starts:
            row[start] = evaluate(actor, evaluators[start])
        results["curve"].append(row)
        print(json.dumps(row), flush=True)
        if args.append:  # each row kept as it comes: a killed pass loses one snapshot at most
            stored.write_text(json.dumps(results, indent=1))
    results["curve"].sort(key=lambda r: r["minutes"])
    for ctrl in () if args.no_reference or results["reference"] else REFERENCE_CONTROLLERS:
        results["reference"][ctrl.name] = {s: evaluate(None, evaluators[s], ctrl) for s in args.starts}
    print("| minutes | frames | " + " | ".join(f"{s} {c}" for s in args.starts for c in STAGE_COLS) + " |")
    for row in results["curve"]:
        print(f"| {row['minutes']} | {row['frames']} | "
              + " | ".join(f"{row[s][c]:.1f}" for s in args.starts for c in STAGE_COLS) + " |")
    for name, ref in results["reference"].items():
        print(f"| {name} | – | " + " | ".join(f"{ref[s][c]:.1f}" for s in args.starts for c in STAGE_COLS) + " |")
    (args.run / "learning_curve.json").write_text(json.dumps(results, indent=1))
    if args.png is not None:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, axes = plt.subplots(1, len(args.starts), figsize=(5 * len(args.starts), 3.6), squeeze=False)
        t = [r["minutes"] for r in results["curve"]]
        for ax, s in zip(axes[0], args.starts):
            for c in STAGE_COLS:
                ax.plot(t, [r[s][c] for r in results["curve"]], marker="o", label=c)
            ax.set_title(f"from {s} starts (deterministic)")
            ax.set_xlabel("wall-clock minutes")
            ax.set_ylabel("% of episodes")
            ax.set_ylim(-2, 102)
        axes[0][0].legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(args.png, dpi=110)
        print(f"wrote {args.png}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

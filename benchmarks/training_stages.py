"""Training-time stage rates of a run, in blocks of iterations, from its metrics.csv.

Each row averages the per-iteration stage rates (SPEC §6) of the episodes that ended in its block,
per start type, weighted by how many ended (an iteration's rate over 3 episodes weighs less than
one over 30); minutes are the summed iteration times. Stochastic actions: the rates the trainer
saw, not an evaluation (``coohoi evaluate`` for that).

    python benchmarks/training_stages.py runs/carry --blocks 8 [--png stages.png] [--compare runs/other ...]

``--png``: the stage rates per start type against training minutes, one panel per start type,
in blocks (``--blocks``) of the run and of each ``--compare`` run (dashed, same colours).
"""

from __future__ import annotations

import argparse
import csv
import math
from pathlib import Path

STARTS = ("holding", "lift", "grip", "stand_point", "default")  # those with no ended episode are left out
STAGES = ("fell", "reached", "gripped", "lifted", "halfway", "success")
EXTRA = ("curriculum/holding_target_scale", "curriculum/approach_scale", "curriculum/default", "disc/acc_policy",
         "reward/style", "reward/task")


def _f(x: str) -> float:
    try:
        return float(x)
    except (TypeError, ValueError):
        return math.nan


def block_rows(rows: list[dict], blocks: int) -> list[dict]:
    """One dict per block: iterations, frames, minutes, ``<start>/<stage>`` weighted rates, extras."""
    out, minutes = [], 0.0
    size = max(1, math.ceil(len(rows) / blocks))
    for b in range(0, len(rows), size):
        part = rows[b:b + size]
        minutes += sum(_f(r.get("time/iteration_s")) for r in part) / 60.0
        row = {"iterations": f"{b + 1}–{b + len(part)}", "frames": _f(part[-1]["frames"]), "minutes": minutes}
        for s in STARTS:
            n = [_f(r.get(f"episodes/ended_{s}", "0")) for r in part]
            row[f"{s}/episodes"] = sum(x for x in n if x == x)
            for st in STAGES:
                pairs = [(w, _f(r.get(f"stages/{s}/{st}"))) for w, r in zip(n, part)]
                pairs = [(w, v) for w, v in pairs if w == w and w > 0 and v == v]
                tot = sum(w for w, _ in pairs)
                row[f"{s}/{st}"] = sum(w * v for w, v in pairs) / tot if tot else math.nan
        for k in EXTRA:
            vals = [_f(r.get(k)) for r in part]
            vals = [v for v in vals if v == v]
            row[k] = sum(vals) / len(vals) if vals else math.nan
        out.append(row)
    return out


def present(*tables: list[dict]) -> tuple[str, ...]:
    """The start types that ended at least one episode in any of ``tables``."""
    return tuple(s for s in STARTS if any(r[f"{s}/episodes"] > 0 for t in tables for r in t))


def markdown(table: list[dict]) -> str:
    starts = present(table)
    cols = (["iterations", "frames", "minutes"] + [f"{s}/{st}" for s in starts for st in STAGES]
            + [f"{s}/episodes" for s in starts] + list(EXTRA))
    head = ["iterations", "frames (M)", "min"] + [f"{s[:5]}: {st}" for s in starts for st in STAGES] + \
           [f"{s[:5]}: eps" for s in starts] + ["target scale", "approach scale", "mix: default", "disc. acc. (policy)", "r_S", "r_G"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in table:
        cells = []
        for c in cols:
            v = r[c]
            if c == "iterations":
                cells.append(v)
            elif c == "frames":
                cells.append(f"{v / 1e6:.2f}")
            elif c == "minutes":
                cells.append(f"{v:.0f}")
            elif c.endswith("/episodes"):
                cells.append(f"{v:.0f}")
            else:
                cells.append("–" if v != v else f"{v:.2f}")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def plot(runs: dict[str, list[dict]], path: Path) -> None:
    """One panel per start type: each stage's rate against minutes, a line style per run."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    starts = present(*runs.values())
    fig, axes = plt.subplots(1, len(starts), figsize=(5 * len(starts), 3.6), sharey=True, squeeze=False)
    axes = axes[0]
    styles = ("-", "--", ":", "-.")
    for ax, start in zip(axes, starts):
        for (name, table), ls in zip(runs.items(), styles):
            t = [r["minutes"] for r in table]
            for k, st in enumerate(STAGES):
                ax.plot(t, [r[f"{start}/{st}"] for r in table], ls, color=f"C{k}", label=f"{st} ({name})")
        ax.set_title(f"{start} starts")
        ax.set_xlabel("training minutes")
        ax.set_ylim(-0.02, 1.02)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("share of ended episodes")
    axes[-1].legend(fontsize=7, loc="center left", bbox_to_anchor=(1.0, 0.5))
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def _read(run: Path) -> list[dict]:
    path = run if run.suffix == ".csv" else run / "metrics.csv"
    if not path.exists():
        raise SystemExit(f"no metrics.csv at {path}: pass a run directory of `coohoi train`")
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    if not rows:
        raise SystemExit(f"{path} has no iterations yet")
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("run", type=Path, help="run directory (its metrics.csv), or the csv itself")
    ap.add_argument("--blocks", type=int, default=8)
    ap.add_argument("--png", type=Path, default=None, help="also plot the stage rates against minutes")
    ap.add_argument("--compare", type=Path, nargs="*", default=[], help="more runs for the plot")
    args = ap.parse_args()
    if args.blocks < 1:
        raise SystemExit(f"--blocks must be >= 1, got {args.blocks}")
    table = block_rows(_read(args.run), args.blocks)
    print(markdown(table))
    if args.png:
        runs = {args.run.name if args.run.name != "train" else args.run.parent.name: table}
        for other in args.compare:
            runs[other.name if other.name != "train" else other.parent.name] = block_rows(_read(other), args.blocks)
        plot(runs, args.png)
        print(f"wrote {args.png}")


if __name__ == "__main__":
    main()

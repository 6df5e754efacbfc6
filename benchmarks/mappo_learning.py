"""MAPPO learning evidence (issue 7, part 7): initialised from the single-agent skill vs from scratch.

Two MAPPO runs on the two-agent long box with the same config, seed and number of frames; the
only difference is ``init`` (the paper: "the only difference ... is whether a pre-trained weight
is loaded"). Logs held reward per agent, carry reward, task reward and success rate, and saves
``docs/images/mappo_learning.png`` plus ``<out>/summary.json``.

    python benchmarks/mappo_learning.py --init runs/amp_learning_6min --iterations 60 --out runs/mappo_learning
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np
import torch

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from coohoi_baselines.common.logger import read_metrics  # noqa: E402
from coohoi_baselines.mappo.config import preset  # noqa: E402
from coohoi_baselines.mappo.trainer import MappoTrainer  # noqa: E402

PANELS = (("agent0/reward/held", "held reward, agent 0"), ("agent1/reward/held", "held reward, agent 1"),
          ("reward/carry", "carry reward"), ("reward/task", "task reward r_G"),
          ("reward/style", "style reward r_S"), ("episodes/success_rate", "success rate (ended episodes)"))


def easy_env() -> dict:
    """An easier two-agent config than COOP_DEFAULTS (15-40 kg, 2-20 m), so a short run can show something."""
    return {"mass": (15.0, 20.0), "agent_distance": (2.0, 3.0), "target_distance": (2.0, 3.0),
            "max_episode_steps": 300, "init": "mixed"}


def train(init: str, out: Path, iterations: int, seed: int, warmup: int) -> dict:
    cfg = preset("cpu", init=init, seed=seed, critic_warmup_iters=warmup, total_frames=10**12,
                 checkpoint_every=10**9, env_kwargs=easy_env())
    tr = MappoTrainer(cfg, out, tensorboard=False)
    t0 = time.perf_counter()
    tr.train(max_iterations=iterations, progress=True, save_final=True)
    tr.close()
    return {"seconds": time.perf_counter() - t0, "frames": tr.frames, "iterations": tr.iteration_count,
            "world_steps_per_s": tr.frames / (time.perf_counter() - t0)}


def window(m: dict, key: str, frac: float, last: bool) -> float:
    v = np.asarray(m.get(key, [math.nan]), dtype=float)
    k = max(1, int(len(v) * frac))
    v = v[-k:] if last else v[:k]
    v = v[np.isfinite(v)]
    return float(v.mean()) if v.size else math.nan


def plot(runs: dict[str, Path], path: Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 3, figsize=(12, 6))
    for label, d in runs.items():
        m = read_metrics(d / "metrics.csv")
        for ax, (key, name) in zip(axes.flat, PANELS):
            ax.plot(m["frames"], m[key], label=label)
            ax.set_title(name, fontsize=9)
            ax.set_xlabel("world-steps (2 agent-steps each)", fontsize=8)
    axes.flat[0].legend(fontsize=8)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--init", default="runs/amp_learning_6min", help="AMP run directory or checkpoint")
    ap.add_argument("--iterations", type=int, default=60, help="iterations per run (2048 world-steps each)")
    ap.add_argument("--warmup", type=int, default=5, help="critic warm-up iterations (both runs)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default="runs/mappo_learning")
    ap.add_argument("--figure", default=str(ROOT / "docs" / "images" / "mappo_learning.png"))
    args = ap.parse_args()
    torch.set_num_threads(1)
    out = Path(args.out)
    runs = {"init from single agent": out / "init", "from scratch": out / "scratch"}
    timing = {}
    for (label, d), init in zip(runs.items(), (args.init, "none")):
        print(f"== {label}: init={init}")
        timing[label] = train(init, d, args.iterations, args.seed, args.warmup)
    summary = {"init_checkpoint": args.init, "iterations": args.iterations, "warmup": args.warmup,
               "env": {k: list(v) if isinstance(v, tuple) else v for k, v in easy_env().items()}, "runs": {}}
    for label, d in runs.items():
        m = read_metrics(d / "metrics.csv")
        summary["runs"][label] = {
            **timing[label],
            "first_10pct": {k: window(m, k, 0.1, False) for k, _ in PANELS},
            "last_10pct": {k: window(m, k, 0.1, True) for k, _ in PANELS},
            "last_25pct_fall_rate": window(m, "episodes/fall_rate", 0.25, True),
            "last_25pct_success_rate": window(m, "episodes/success_rate", 0.25, True),
        }
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    plot(runs, Path(args.figure), f"MAPPO, 2 agents, long box (easy config), {args.iterations} iterations each")
    print(json.dumps(summary, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())

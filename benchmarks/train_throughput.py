"""Training throughput of the AMP trainer (cpu preset): in-process vs worker-process collection.

For each collection mode, a few warm-up iterations and then ``--iterations`` timed ones of the
``cpu`` preset on the easy config of ``amp_learning.py``; prints frames/s of training, of
collection, of the env's own time (in-process) and the env's share of the wall.

    python benchmarks/train_throughput.py --workers 0 2 --iterations 10
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks.amp_learning import easy_env_kwargs  # noqa: E402
from coohoi_baselines.amp.config import preset  # noqa: E402
from coohoi_baselines.amp.trainer import AmpTrainer  # noqa: E402


def measure(workers: int, num_envs: int, iterations: int, warmup: int, seed: int) -> dict:
    cfg = preset("cpu", num_envs=num_envs, seed=seed, env_kwargs=easy_env_kwargs(), collector_workers=workers)
    tr = AmpTrainer(cfg, None)
    try:
        for _ in range(warmup):
            tr.iteration()
        rows = []
        t0 = time.perf_counter()
        for _ in range(iterations):
            rows.append(tr.iteration())
        wall = time.perf_counter() - t0
    finally:
        tr.close()
    frames = iterations * cfg.frames_per_iteration
    collect_s = sum(cfg.frames_per_iteration / m["time/collect_fps"] for m in rows)
    env_s = sum(cfg.frames_per_iteration / m["time/env_fps"] for m in rows)
    return {"train_fps": frames / wall, "collect_fps": frames / collect_s, "env_fps": frames / env_s,
            "env_fraction": env_s / wall, "update_s_per_iter": (wall - collect_s) / iterations,
            "fall_rate": float(np.nanmean([m["episodes/fall_rate"] for m in rows]))}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, nargs="+", default=[0, 2], help="collector_workers values (0: in-process)")
    ap.add_argument("--num-envs", type=int, default=64)
    ap.add_argument("--iterations", type=int, default=10)
    ap.add_argument("--warmup", type=int, default=3)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    print(f"# {os.cpu_count()} CPUs ({len(os.sched_getaffinity(0))} usable), cpu preset, {args.num_envs} worlds, "
          f"{args.iterations} timed iterations after {args.warmup}")
    print(f"{'workers':>7} {'train f/s':>10} {'collect f/s':>12} {'env f/s':>9} {'env share':>10} {'update s/it':>12}")
    for w in args.workers:
        r = measure(w, args.num_envs, args.iterations, args.warmup, args.seed)
        print(f"{w:>7} {r['train_fps']:>10.0f} {r['collect_fps']:>12.0f} {r['env_fps']:>9.0f} "
              f"{r['env_fraction']:>10.2f} {r['update_s_per_iter']:>12.3f}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())

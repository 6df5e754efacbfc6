"""How far a policy's walk gets from default starts: closest approach to the stand point, by start distance.

Deterministic actions of a policy (a shipped name or a policy file) from default starts on the
policy's own env config, ``--worlds`` worlds stepped together for one episode each. Per world: the
root's start distance to the stand point (SPEC §5's x_s), its closest approach before the episode
ended, whether it fell or kicked the object (SPEC §6's two terminations), its root's height at
its last live step (≈ 0.9 m standing; a squat shows below 0.6 m), and its root's median speed
over its steps farther than 0.5 m from the stand point (is it walking there at all?). Printed:
the closest approach's median and the share within 0.3 m (SPEC §6's "reached" radius, without its
0.5 s below 0.2 m/s) and 0.5 m, by fifths of the start distance, and the live worlds' median
distance every second. A walk that stops a fixed distance short, whatever the start distance,
shows as a flat closest-approach column.

    python benchmarks/approach_trace.py [--policy carry_easy] [--worlds 64] [--seed 5000]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from coohoi_baselines import pretrained  # noqa: E402
from coohoi_envs.config import CarryConfig  # noqa: E402
from coohoi_envs.core import REASONS, CarryCore  # noqa: E402

REACHED_RADIUS = 0.3  # SPEC §6


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--policy", default="carry_easy", help="shipped policy name or policy file")
    ap.add_argument("--worlds", type=int, default=64)
    ap.add_argument("--seed", type=int, default=5000)
    args = ap.parse_args(argv)
    if args.worlds < 5:
        ap.error(f"--worlds {args.worlds}: at least 5 (the table splits them into fifths)")
    try:
        pol = pretrained.load(args.policy)
    except (ValueError, OSError) as err:
        ap.error(f"--policy {args.policy!r}: {err}")
    torch.set_num_threads(1)
    cfg = CarryConfig(**dict(pol.env_kwargs, start_mix={"default": 1.0}))
    core = CarryCore(cfg, num_worlds=args.worlds, seed=args.seed)
    core.reset()
    res = core.compute(rewards=False)
    W = args.worlds
    start = res.stand_distance[:, 0].copy()
    best, done, fell, kicked = start.copy(), np.zeros(W, bool), np.zeros(W, bool), np.zeros(W, bool)
    root = core.idx.body[0][0]
    height = core._xpos[:, root, 2].copy()  # the root's height at each world's last live step
    per_second, speeds = [], [[] for _ in range(W)]  # root speed of each world's steps beyond 0.5 m
    for t in range(cfg.max_episode_steps):
        with torch.no_grad():
            actions = pol(torch.as_tensor(res.obs[:, 0], dtype=torch.float32)).numpy()
        res = core.step(actions[:, None])  # ended worlds reset; their later steps are not counted
        live = ~done
        best = np.where(live, np.minimum(best, res.stand_distance[:, 0]), best)
        fell |= live & (res.reason == REASONS.index("fall"))
        kicked |= live & (res.reason == REASONS.index("kick"))
        height = np.where(live, core._xpos[:, root, 2], height)
        for w in np.flatnonzero(live & (res.stand_distance[:, 0] > 0.5)):
            speeds[w].append(res.root_speed[w, 0])
        done |= live & (res.terminated | res.truncated)
        if (t + 1) % 30 == 0 and (~done).any():
            per_second.append(f"{(t + 1) // 30} s {np.median(res.stand_distance[~done, 0]):.2f}")
    print(f"# {args.policy}: {W} default starts (seed {args.seed}), deterministic, its env config")
    print("| start distance to the stand point m | worlds | closest approach, median m | within 0.3 m % | "
          "within 0.5 m % | fell % | kicked % | root height at the end, median m | root speed beyond 0.5 m, median m/s |")
    print("|---|---|---|---|---|---|---|---|---|")
    far_speed = lambda m: np.nanmedian(np.concatenate([speeds[w] for w in np.flatnonzero(m)] + [[np.nan]]))  # noqa: E731
    edges = np.quantile(start, np.linspace(0, 1, 6))
    fifth = np.clip(np.searchsorted(edges, start, side="right") - 1, 0, 4)  # the largest start lands in the last
    for k in range(5):
        m = fifth == k
        print(f"| {edges[k]:.2f}–{edges[k + 1]:.2f} | {m.sum()} | {np.median(best[m]):.2f} | "
              f"{100 * np.mean(best[m] <= REACHED_RADIUS):.0f} | {100 * np.mean(best[m] <= 0.5):.0f} | "
              f"{100 * np.mean(fell[m]):.0f} | {100 * np.mean(kicked[m]):.0f} | {np.median(height[m]):.2f} | "
              f"{far_speed(m):.2f} |")
    print(f"| all | {W} | {np.median(best):.2f} | {100 * np.mean(best <= REACHED_RADIUS):.0f} | "
          f"{100 * np.mean(best <= 0.5):.0f} | {100 * np.mean(fell):.0f} | {100 * np.mean(kicked):.0f} | "
          f"{np.median(height):.2f} | {far_speed(np.ones(W, bool)):.2f} |")
    print("live worlds' median distance to the stand point: " + ", ".join(per_second))
    return 0


if __name__ == "__main__":
    sys.exit(main())

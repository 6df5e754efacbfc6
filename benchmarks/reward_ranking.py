"""SPEC §5's reward on canonical synthetic kinematic episodes of the easy config.

Prints, per episode type, the mean per-step r_G, the mean discounted return (γ = 0.99, 300
steps = 10 s) and each term's per-step mean, as a markdown table (docs/env.md).

    PYTHONPATH=$PWD python benchmarks/reward_ranking.py [--draws 1000] [--seed 0]
"""

from __future__ import annotations

import argparse

from coohoi_envs.scripted.reward_episodes import ranking_table

TERMS = ("reward_walk", "reward_held", "reward_lift", "reward_carry", "reward_face")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--draws", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--gamma", type=float, default=0.99)
    args = ap.parse_args()
    if args.draws < 1 or not 0.0 < args.gamma <= 1.0:
        ap.error(f"--draws must be >= 1 and --gamma in (0, 1], got {args.draws}, {args.gamma}")
    rows = ranking_table(args.draws, args.seed, args.gamma)
    print(f"{args.draws} draws, seed {args.seed}, gamma {args.gamma}")
    print("| episode | mean r_G | return | vs. before | " + " | ".join(t[7:] for t in TERMS) + " |")
    print("|---|---|---|---|" + "---|" * len(TERMS))
    prev = None
    for r in rows:
        gain = "" if prev is None else f"{100 * (r['mean_r_G'] / prev - 1):+.0f} %"
        print(f"| {r['episode']} | {r['mean_r_G']:.3f} | {r['return']:.1f} | {gain} | "
              + " | ".join(f"{r[t]:.3f}" for t in TERMS) + " |")
        prev = r["mean_r_G"]


if __name__ == "__main__":
    main()

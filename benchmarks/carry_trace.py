"""Where a policy carries the box from holding starts, against where the target is.

Deterministic actions of a policy (a shipped name or a policy file) from holding starts on the
policy's own env config, the target at ``--target-scale`` of its drawn distance (the carry
curriculum's knob). Per episode, in the agent's frame at the start (forward = root → box): the
target's offset from the box, the box's displacement by the end, the end xy error, the box
centre's end height above the target's and whether the agent fell. The summary says whether
the carried distance follows the target's (their correlation) or is one fixed length.

    python benchmarks/carry_trace.py [--policy carry_easy] [--target-scale 0.2] [--episodes 24]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import coohoi_envs  # noqa: E402,F401  (registers the env ids)
from coohoi_baselines import pretrained  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--policy", default="carry_easy", help="shipped policy name or policy file")
    ap.add_argument("--target-scale", type=float, default=1.0, help="holding_target_scale (0, 1]")
    ap.add_argument("--episodes", type=int, default=24)
    ap.add_argument("--seed", type=int, default=2000, help="first episode's seed")
    args = ap.parse_args(argv)
    torch.set_num_threads(1)
    pol = pretrained.load(args.policy)
    kw = dict(pol.env_kwargs, start_mix={"holding": 1.0}, holding_target_scale=args.target_scale)
    env = gym.make("CooHOI-Carry-v0", **kw)
    core = env.unwrapped.core
    obj, root = core.idx.object_body, core.idx.body[0, 0]
    rows = []
    for ep in range(args.episodes):
        obs, _ = env.reset(seed=args.seed + ep)
        box0, target = core._xpos[0, obj].copy(), core.target_pos[0].copy()
        fwd = (box0 - core._xpos[0, root])[:2]
        fwd /= np.linalg.norm(fwd)
        left = np.array([-fwd[1], fwd[0]])
        fell, info = False, {}
        for _ in range(kw.get("max_episode_steps", 300)):
            act = pol(torch.as_tensor(obs[None], dtype=torch.float32)).numpy()[0]
            obs, _, term, trunc, info = env.step(act)
            if term or trunc:
                fell = bool(term)
                break
        box1 = core._xpos[0, obj]
        rel, moved = (target - box0)[:2], (box1 - box0)[:2]
        rows.append((rel @ fwd, rel @ left, moved @ fwd, moved @ left, np.linalg.norm((target - box1)[:2]),
                     box1[2] - target[2], fell, bool(info.get("success", False))))
        print(f"episode {ep:2d}: target {rows[-1][0]:5.2f} m ahead {rows[-1][1]:5.2f} left of the box; box moved "
              f"{rows[-1][2]:5.2f} ahead {rows[-1][3]:5.2f} left; end xy error {rows[-1][4]:.2f} m, centre "
              f"{rows[-1][5]:+.2f} m above the target's; fell {int(fell)} success {int(rows[-1][7])}", flush=True)
    r = np.asarray(rows, dtype=float)
    corr = np.corrcoef(r[:, 0], r[:, 2])[0, 1] if r[:, 0].std() > 0 and r[:, 2].std() > 0 else float("nan")
    print(f"# {args.policy}, holding starts at target scale {args.target_scale}, {len(r)} episodes: target "
          f"{r[:, 0].mean():.2f} m ahead on average (sd {r[:, 0].std():.2f}); box carried {r[:, 2].mean():.2f} m "
          f"ahead (sd {r[:, 2].std():.2f}), correlation with the target's distance {corr:.2f}; end xy error "
          f"{r[:, 4].mean():.2f} m; fell {100 * r[:, 6].mean():.1f} %, success {100 * r[:, 7].mean():.1f} %")
    return 0


if __name__ == "__main__":
    sys.exit(main())

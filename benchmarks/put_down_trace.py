"""Where a policy sets the box down: put-down success by the start's box height and target distance.

A put-down start (docs/env.md) is a lift start's pose, the box held somewhere between the floor and
the carry's height, with the target moved to within ``near_radius`` of it. Holding the start pose
lets the box slide down onto that target from low starts; a policy that learnt the put-down has to
lower it from the carry's height too. ``--worlds`` worlds of each policy's own env config (SPEC's
env: ``evaluation_kwargs``) step one episode each from put-down starts under deterministic actions;
the worlds are binned by the start's box bottom height and its xy distance from the target place.
Printed per bin: the episodes in it and the share that succeeded; per policy: success, falls and the
box bottom's mean height over the live steps (a policy that holds the box up reads ≈ 0.6 m).
The two reference controllers (random actions, hold the start pose) run on the same episodes.

    python benchmarks/put_down_trace.py --policy carry_hold runs/x/policy.pt [--worlds 128]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from coohoi_baselines import pretrained  # noqa: E402
from coohoi_envs.config import CarryConfig, evaluation_kwargs  # noqa: E402
from coohoi_envs.core import REASONS, CarryCore  # noqa: E402
from coohoi_envs.scripted.episodes import episode_steps, hold_start_pose  # noqa: E402
from coohoi_envs.terms.stage_metrics import STAGES  # noqa: E402

HEIGHT_BINS = (0.0, 0.2, 0.4, 0.8)  # m, the start's box bottom; the carry holds it at 0.4–0.8
DISTANCE_BINS = (0.0, 0.2, 0.5)  # m, xy from the target place; 0.2 is SPEC's success radius


def trace(act, env_kwargs: dict, worlds: int, seed: int) -> dict:
    """One put-down episode per world under ``act`` (obs (B, D) → actions (B, 28), or None: hold)."""
    cfg = CarryConfig(**dict(evaluation_kwargs(env_kwargs), start_mix={"put_down": 1.0}))
    core = CarryCore(cfg, num_worlds=worlds, seed=seed)
    core.reset()
    res = core.compute(rewards=False)
    start_bottom = res.bottom.copy()
    obj = core._xpos[:, core.idx.object_body]
    start_dist = np.linalg.norm(obj[:, :2] - core.target_pos[:, :2], axis=1)
    # hold the start pose: PD targets at the start's joint angles (the evaluation's reference)
    controller = hold_start_pose() if act is None else (lambda obs, core: act(obs))
    fell, success = (np.zeros(worlds, bool) for _ in range(2))
    bottom_sum, live_steps = 0.0, 0
    for s in episode_steps(core, controller, cfg.max_episode_steps):
        res, live = s.result, s.live
        bottom_sum += float(res.bottom[live].sum())
        live_steps += int(live.sum())
        fell |= live & (res.reason == REASONS.index("fall"))
        success |= live & core.stage_flags[:, STAGES.index("success")]
        if s.done.all():
            break
    return {"start_bottom": start_bottom, "start_dist": start_dist, "success": success, "fell": fell,
            "mean_bottom": bottom_sum / max(live_steps, 1)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--policy", nargs="+", default=["carry_hold"], help="shipped policy names or policy files")
    ap.add_argument("--worlds", type=int, default=128)
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--no-reference", action="store_true", help="skip random actions and hold-the-start-pose")
    args = ap.parse_args(argv)
    if args.worlds < 1:
        ap.error(f"--worlds {args.worlds} must be >= 1")
    torch.set_num_threads(1)
    rows = []
    kwargs = None
    for name in args.policy:
        try:
            pol = pretrained.load(name)
        except (ValueError, OSError) as err:
            ap.error(f"--policy {name!r}: {err}")
        kwargs = kwargs or pol.env_kwargs

        def act(obs, pol=pol):
            with torch.no_grad():
                return pol(torch.as_tensor(obs, dtype=torch.float32)).numpy()

        rows.append((name, trace(act, pol.env_kwargs, args.worlds, args.seed)))
    if not args.no_reference:
        rng = np.random.default_rng(args.seed)
        rows.append(("random actions", trace(lambda o: rng.uniform(-1, 1, (len(o), 28)).astype(np.float32),
                                             kwargs, args.worlds, args.seed)))
        rows.append(("hold the start pose", trace(None, kwargs, args.worlds, args.seed)))
    bins = [(h0, h1, d0, d1) for h0, h1 in zip(HEIGHT_BINS, HEIGHT_BINS[1:])
            for d0, d1 in zip(DISTANCE_BINS, DISTANCE_BINS[1:])]
    r0 = rows[0][1]
    heads = []
    for h0, h1, d0, d1 in bins:
        n = int(np.sum((r0["start_bottom"] >= h0) & (r0["start_bottom"] < h1)
                       & (r0["start_dist"] >= d0) & (r0["start_dist"] < d1)))
        heads.append(f"bottom {h0:.1f}–{h1:.1f} m, target {d0:.1f}–{d1:.1f} m ({n})")
    print("| policy | " + " | ".join(heads) + " | success % | fell % | box bottom, mean over live steps m |")
    print("|---|" + "---|" * (len(bins) + 3))
    for name, r in rows:
        cells = []
        for h0, h1, d0, d1 in bins:
            m = ((r["start_bottom"] >= h0) & (r["start_bottom"] < h1)
                 & (r["start_dist"] >= d0) & (r["start_dist"] < d1))
            cells.append(f"{r['success'][m].mean():.2f}" if m.any() else "–")
        print(f"| {name} | " + " | ".join(cells) + f" | {100 * r['success'].mean():.1f} | "
              f"{100 * r['fell'].mean():.1f} | {r['mean_bottom']:.2f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""What a policy does from its own walks' ends moved part of the way to the reach-in's first frame.

``CarryConfig.walk_end_blend`` (lo, hi) trains from walk-end replays moved a share drawn from
U(lo, hi) of the way to the pick-up clip's upright first frame at the clip's spot (share 0: the
walk's end as recorded, 1: the clip's first frame there). This measures, per fixed share, what a
policy does from such starts: first ``--worlds`` default starts run one episode each
(deterministic actions, SPEC's env: no lean termination, so the ring holds the walks SPEC's
evaluation sees) and their walk ends fill the core's ring; then, for each share in ``--shares``,
as many walk_end starts at that share (``--env-set`` applies to these, e.g. the training env's
``lean_termination=True``) run one episode each, under the policy and under the reference
controller that holds the start pose (the same starts), and the table gives the shares that grip,
lift, fall or end early (any termination but success), the median episode length and the mean
task reward r_G of the start state itself (what the env pays for standing there). Where the
grip falls away along the shares is how far the blend's reverse curriculum reaches; where the
start pose held still falls, the start itself is unstable.

    python benchmarks/walk_end_blend.py --policy RUN.pt [--worlds 128] [--shares 0 0.25 0.5 0.75 1]
        [--steps 300] [--seed 7] [--env-set lean_termination=True ...]
"""

from __future__ import annotations

import argparse
import copy
import sys
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from coohoi_baselines import pretrained  # noqa: E402
from coohoi_baselines.amp.config import parse_assignments  # noqa: E402
from coohoi_envs.config import CarryConfig  # noqa: E402
from coohoi_envs.core import CarryCore  # noqa: E402
from coohoi_envs.humanoid import action_map  # noqa: E402
from coohoi_envs.terms.stage_metrics import STAGES  # noqa: E402


def run_episodes(core: CarryCore, pol, steps: int) -> dict[str, np.ndarray]:
    """One episode per world from the core's reset (deterministic actions, at most ``steps``; ``pol``
    None: hold the start pose, PD targets at the start's joint angles): per world its stage flags
    at the episode's end, whether it terminated early, its length, and r_G at the start state."""
    W = core.B
    core.reset()
    res = core.compute()
    start_reward = res.reward[:, 0].copy()
    hold = action_map().actions(core.dof_pos()).astype(np.float32)[:, 0]
    done = np.zeros(W, bool)
    flags = np.zeros((W, len(STAGES)), bool)
    early = np.zeros(W, bool)
    length = np.full(W, steps)
    for t in range(steps):
        if pol is None:
            actions = hold
        else:
            with torch.no_grad():
                actions = pol(torch.as_tensor(res.obs[:, 0], dtype=torch.float32)).numpy()
        res = core.step(actions[:, None])
        live = ~done
        flags[live] = core.stage_flags[live]
        ended = live & (res.terminated | res.truncated)
        early |= ended & res.terminated & ~res.success
        length[ended] = t + 1
        done |= ended
        if done.all():
            break
    return {"flags": flags, "early": early, "length": length, "start_reward": start_reward}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--policy", default="carry_put", help="a shipped policy name or an exported .pt")
    ap.add_argument("--worlds", type=int, default=128)
    ap.add_argument("--shares", type=float, nargs="+", default=[0.0, 0.25, 0.5, 0.75, 1.0])
    ap.add_argument("--steps", type=int, default=300, help="control steps per walk-end episode (30 per second)")
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--env-set", nargs="*", default=[], metavar="FIELD=VALUE",
                    help="CarryConfig overrides for the walk-end episodes")
    args = ap.parse_args(argv)
    if args.worlds < 1:
        ap.error(f"--worlds {args.worlds}: at least 1")
    if args.steps < 1:
        ap.error(f"--steps {args.steps}: at least 1")
    if any(not 0.0 <= s <= 1.0 for s in args.shares):
        ap.error(f"--shares {args.shares}: each in [0, 1]")
    try:
        pol = pretrained.load(args.policy)
        base = {**dict(pol.env_kwargs), **parse_assignments(args.env_set)}
        fill_cfg = CarryConfig(**{**dict(pol.env_kwargs), "start_mix": {"default": 1.0}})
        cfgs = [CarryConfig(**{**base, "start_mix": {"walk_end": 1.0}, "walk_end_blend": (s, s)}) for s in args.shares]
    except (ValueError, OSError, TypeError) as err:
        ap.error(str(err))
    torch.set_num_threads(1)

    filler = CarryCore(fill_cfg, num_worlds=args.worlds, seed=args.seed)
    run_episodes(filler, pol, fill_cfg.max_episode_steps)
    ring = filler.walk_ends
    print(f"{args.policy}: {ring.size} walk ends from {args.worlds} default starts (SPEC's env); "
          f"walk_end starts {args.worlds} per share, {args.steps} steps, seed {args.seed}"
          + (f", {' '.join(args.env_set)}" if args.env_set else ""))
    if ring.size == 0:
        print("no walk reached its stand point: nothing to blend")
        return 1
    col = {s: STAGES.index(s) for s in ("gripped", "lifted", "fell")}
    print("  share  controller  gripped %  lifted %  fell %  ended early %  median steps  start r_G")
    for share, cfg in zip(args.shares, cfgs):
        for name, controller in (("policy", pol), ("hold", None)):  # the same starts (seed) for both
            core = CarryCore(cfg, num_worlds=args.worlds, seed=args.seed + 1)
            core.walk_ends = copy.deepcopy(ring)  # the same recorded walk ends every time (walk_end episodes add theirs)
            out = run_episodes(core, controller, args.steps)
            f = out["flags"]
            print(f"  {share:5.2f}  {name:10s}  {100 * f[:, col['gripped']].mean():9.1f}  {100 * f[:, col['lifted']].mean():8.1f}"
                  f"  {100 * f[:, col['fell']].mean():6.1f}  {100 * out['early'].mean():13.1f}  {np.median(out['length']):12.0f}"
                  f"  {out['start_reward'].mean():9.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

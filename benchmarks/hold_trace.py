"""How long a policy keeps the box up: the share of episodes with the box lifted, second by second.

SPEC §6's "lifted" stage is sticky: a policy that holds the box up for 1 s and then sets it down
where it stands scores as one that carries it. This diagnostic follows the box instead. For each
start type (default: holding, lift and grip starts), ``--worlds`` worlds of the policy's own env
config (SPEC's env: ``evaluation_kwargs``, training-only fields such as ``drop_termination`` off)
step one episode each under deterministic actions.
Printed per start type, at each whole second: the share of worlds whose box is lifted now (SPEC §5's
b >= 0.05 m; a world whose episode ended counts as not lifted), the live worlds' median root height,
and at the end the shares that fell, that were lifted for SPEC's 1 s, and that set the box down
away from its target after it (``terminations.dropped``).

    python benchmarks/hold_trace.py [--policy carry_easy] [--starts holding lift grip] [--seconds 5]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from coohoi_baselines import pretrained  # noqa: E402
from coohoi_envs.config import START_TYPES, CarryConfig, evaluation_kwargs  # noqa: E402
from coohoi_envs.core import REASONS, CarryCore  # noqa: E402
from coohoi_envs.scripted.episodes import episode_steps, policy_controller  # noqa: E402
from coohoi_envs.terms.stage_metrics import STAGES  # noqa: E402
from coohoi_envs.terms.terminations import dropped  # noqa: E402


def trace(policy, start: str, worlds: int, seconds: int, seed: int) -> dict:
    """One episode per world from ``start`` starts; the box's course (see the module docstring)."""
    cfg = CarryConfig(**dict(evaluation_kwargs(policy.env_kwargs), start_mix={start: 1.0}))
    core = CarryCore(cfg, num_worlds=worlds, seed=seed)
    core.reset()
    per_second = round(1.0 / core.dt)
    fell, was_lifted, drop = (np.zeros(worlds, bool) for _ in range(3))
    up, root = [], []
    lifted_stage = STAGES.index("lifted")
    for s in episode_steps(core, policy_controller(policy), seconds * per_second):
        res, live = s.result, s.live
        now_up = res.bottom >= cfg.lift_threshold
        fell |= live & (res.reason == REASONS.index("fall"))
        was_lifted |= live & core.stage_flags[:, lifted_stage]
        obj = core._xpos[:, core.idx.object_body]
        drop |= live & dropped(was_lifted, now_up, obj, core.target_pos, cfg.near_radius)
        if (s.t + 1) % per_second == 0:
            up.append(float(np.mean(~s.done & now_up)))
            root.append(float(np.median(core._xpos[~s.done, core.idx.body[0, 0], 2])) if (~s.done).any() else float("nan"))
    return {"up": up, "root": root, "fell": float(fell.mean()), "lifted": float(was_lifted.mean()),
            "dropped": float(drop.mean())}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--policy", nargs="+", default=["carry_easy"], help="shipped policy names or policy files")
    ap.add_argument("--starts", nargs="+", default=["holding", "lift", "grip"])
    ap.add_argument("--worlds", type=int, default=128)
    ap.add_argument("--seconds", type=int, default=5)
    ap.add_argument("--seed", type=int, default=4000)
    args = ap.parse_args(argv)
    bad = [s for s in args.starts if s not in START_TYPES]
    if bad:
        ap.error(f"--starts {bad}: choose from {START_TYPES}")
    if args.worlds < 1 or args.seconds < 1:
        ap.error(f"--worlds {args.worlds} and --seconds {args.seconds} must be >= 1")
    torch.set_num_threads(1)
    secs = " | ".join(f"up at {s} s %" for s in range(1, args.seconds + 1))
    print(f"| policy | start | {secs} | fell % | lifted ≥ 1 s % | set down away from the target % | root m, median at each second |")
    print("|---|---|" + "---|" * (args.seconds + 4))
    for name in args.policy:
        try:
            pol = pretrained.load(name)
        except (ValueError, OSError) as err:
            ap.error(f"--policy {name!r}: {err}")
        for start in args.starts:
            r = trace(pol, start, args.worlds, args.seconds, args.seed)
            cells = " | ".join(f"{100 * u:.0f}" for u in r["up"])
            print(f"| {name} | {start} | {cells} | {100 * r['fell']:.1f} | {100 * r['lifted']:.1f} | "
                  f"{100 * r['dropped']:.1f} | {', '.join(f'{z:.2f}' for z in r['root'])} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())

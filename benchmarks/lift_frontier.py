"""Where along the lift a policy takes over: lift starts bucketed by the box's height at the start.

Lift starts (SPEC's env, the policy's own config; ``evaluation_kwargs``, so the whole lift) begin
at a pick-up clip frame drawn uniformly between the grip frame (box on the floor) and the top of
the lift. SPEC §6's ``lifted`` pools them: a policy that keeps up a box it was handed high and drops
every low one scores half. This diagnostic splits them by the box bottom's height b0 at the start
and prints, per bucket: worlds, % lifted for SPEC's 1 s, % with the box still up (b >= 5 cm) at the
end, the mean highest bottom gained over b0, and % fallen; for each policy (deterministic) and for
the reference that holds the start pose, on the same episodes. The lowest bucket at which a policy
keeps the box up is its lift frontier (``CarryConfig.lift_phase`` puts practice below it).

    python benchmarks/lift_frontier.py [--policy carry_put ...] [--worlds 256] [--seconds 5]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Callable

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from coohoi_baselines import pretrained  # noqa: E402
from coohoi_envs.config import CarryConfig, evaluation_kwargs  # noqa: E402
from coohoi_envs.core import REASONS, CarryCore  # noqa: E402
from coohoi_envs.humanoid import action_map  # noqa: E402
from coohoi_envs.terms.stage_metrics import STAGES  # noqa: E402

EDGES = (0.0, 0.01, 0.05, 0.15, 0.30, 0.50, 1.00)  # m, box bottom at the start


def play(env_kwargs: dict, act, start: str, worlds: int, steps: int, seed: int) -> dict[str, np.ndarray]:
    """One episode per world from ``start`` starts under ``act(obs (B, D) float32, core) -> (B, 28)``."""
    cfg = CarryConfig(**dict(evaluation_kwargs(env_kwargs), start_mix={start: 1.0}))
    core = CarryCore(cfg, num_worlds=worlds, seed=seed)
    core.reset()
    res = core.compute(rewards=False)
    b0 = res.bottom.copy()
    done, fell, lifted = (np.zeros(worlds, bool) for _ in range(3))
    top = b0.copy()
    for _ in range(min(steps, cfg.max_episode_steps)):
        res = core.step(act(np.asarray(res.obs[:, 0], np.float32), core)[:, None])
        live = ~done
        fell |= live & (res.reason == REASONS.index("fall"))
        lifted |= live & core.stage_flags[:, STAGES.index("lifted")]
        top = np.where(live, np.maximum(top, res.bottom), top)
        done |= live & (res.terminated | res.truncated)
    up = ~done & (res.bottom >= cfg.lift_threshold)
    return {"b0": b0, "lifted": lifted, "up": up, "gain": top - b0, "fell": fell}


def hold_pose() -> Callable:
    """The reference: PD targets at the start's joint angles (a fresh core's first call fixes them)."""
    amap, held = action_map(), {}

    def act(obs, core):
        if "targets" not in held:
            held["targets"] = amap.actions(core.dof_pos()).astype(np.float32).reshape(core.B, -1)
        return held["targets"]
    return act


def rows(name: str, out: dict[str, np.ndarray]) -> list[str]:
    lines = []
    for lo, hi in zip(EDGES[:-1], EDGES[1:]):
        m = (out["b0"] >= lo) & (out["b0"] < hi) if lo > 0 else out["b0"] < hi
        if m.any():
            lines.append(f"| {name} | {lo:.2f}-{hi:.2f} | {int(m.sum())} | {100 * out['lifted'][m].mean():.1f} | "
                         f"{100 * out['up'][m].mean():.1f} | {out['gain'][m].mean():.3f} | {100 * out['fell'][m].mean():.1f} |")
    return lines


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--policy", nargs="+", default=["carry_put"], help="shipped policy names or policy files")
    ap.add_argument("--start", choices=("lift", "put_down"), default="lift")
    ap.add_argument("--worlds", type=int, default=256)
    ap.add_argument("--seconds", type=float, default=5.0)
    ap.add_argument("--seed", type=int, default=7000)
    args = ap.parse_args(argv)
    if args.worlds < 1 or not args.seconds > 0:
        ap.error(f"--worlds {args.worlds} / --seconds {args.seconds}: both must be > 0")
    torch.set_num_threads(1)
    policies = [(p, pretrained.load(p)) for p in args.policy]
    env_kwargs = policies[0][1].env_kwargs
    steps = int(round(args.seconds * 30))
    print(f"# {args.start} starts, {args.worlds} worlds (seed {args.seed}), {args.seconds:g} s, "
          f"{policies[0][0]}'s env config (evaluation: the whole lift)")
    print("| controller | box bottom at the start m | worlds | lifted 1 s % | up at the end % | highest gain m | fell % |")
    print("|---|---|---|---|---|---|---|")
    for line in rows("hold the start pose", play(env_kwargs, hold_pose(), args.start, args.worlds, steps, args.seed)):
        print(line)
    for name, pol in policies:
        def act(obs, core, pol=pol):
            with torch.no_grad():
                return pol(torch.from_numpy(obs)).numpy()
        for line in rows(name, play(pol.env_kwargs, act, args.start, args.worlds, steps, args.seed)):
            print(line)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

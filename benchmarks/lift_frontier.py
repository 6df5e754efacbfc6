"""Where along the pick-up a policy takes over: lift starts bucketed by the box's height at the
start, grip starts by how far into the reach-in they begin.

Lift starts (SPEC's env, the policy's own config; ``evaluation_kwargs``, so the whole lift) begin
at a pick-up clip frame drawn uniformly between the grip frame (box on the floor) and the top of
the lift. SPEC §6's ``lifted`` pools them: a policy that keeps up a box it was handed high and drops
every low one scores half. This diagnostic splits them by the box bottom's height b0 at the start
and prints, per bucket: worlds, % gripped (SPEC §6), % lifted for SPEC's 1 s, % with the box still
up (b >= 5 cm) at the end, the mean highest bottom gained over b0, and % fallen; for each policy
(deterministic) and for the reference that holds the start pose, on the same episodes. The lowest
bucket at which a policy keeps the box up is its lift frontier (``CarryConfig.lift_phase`` puts
practice below it). ``--start grip``: grip starts, one set of worlds per share of the pick-up clip's
reach-in (``CarryConfig.grip_phase``: 0 standing at the box, 1 the grip frame, SPEC's grip start),
the same columns: the latest share from which a policy no longer grips is its grip frontier.

    python benchmarks/lift_frontier.py [--policy carry_put ...] [--start lift|put_down|grip] [--worlds 256] [--seconds 5]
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
from coohoi_envs.scripted.episodes import Controller, episode_steps, hold_start_pose, policy_controller  # noqa: E402
from coohoi_envs.terms.stage_metrics import STAGES  # noqa: E402

EDGES = (0.0, 0.01, 0.05, 0.15, 0.30, 0.50, 1.00)  # m, box bottom at the start
# shares of the reach-in (grip_phase) per grip-start bucket; the last is SPEC's grip frame itself
GRIP_BUCKETS = ((0.0, 0.25), (0.25, 0.5), (0.5, 0.75), (0.75, 0.9), (0.9, 0.99), (1.0, 1.0))


def play(env_kwargs: dict, act: Controller, start: str, worlds: int, steps: int, seed: int,
         **env) -> dict[str, np.ndarray]:
    """One episode per world from ``start`` starts under ``act``; ``env``: fields set over SPEC's env
    (``grip_phase`` for the reach-in buckets)."""
    cfg = CarryConfig(**dict(evaluation_kwargs(env_kwargs), start_mix={start: 1.0}, **env))
    core = CarryCore(cfg, num_worlds=worlds, seed=seed)
    core.reset()
    b0 = core.compute(rewards=False).bottom.copy()
    fell, lifted, gripped = (np.zeros(worlds, bool) for _ in range(3))
    top, done, res = b0.copy(), np.zeros(worlds, bool), None
    for s in episode_steps(core, act, steps):
        res, live, done = s.result, s.live, s.done
        fell |= live & (res.reason == REASONS.index("fall"))
        lifted |= live & core.stage_flags[:, STAGES.index("lifted")]
        gripped |= live & core.stage_flags[:, STAGES.index("gripped")]
        top = np.where(live, np.maximum(top, res.bottom), top)
    up = ~done & (res.bottom >= cfg.lift_threshold) if res is not None else np.zeros(worlds, bool)
    return {"b0": b0, "gripped": gripped, "lifted": lifted, "up": up, "gain": top - b0, "fell": fell}


def _row(name: str, bucket: str, out: dict[str, np.ndarray], m: np.ndarray) -> str:
    return (f"| {name} | {bucket} | {int(m.sum())} | {100 * out['gripped'][m].mean():.1f} | "
            f"{100 * out['lifted'][m].mean():.1f} | {100 * out['up'][m].mean():.1f} | {out['gain'][m].mean():.3f} | "
            f"{100 * out['fell'][m].mean():.1f} |")


def rows(name: str, out: dict[str, np.ndarray]) -> list[str]:
    """Table rows of one ``play`` of lift (or put-down) starts, one per box-height bucket with worlds."""
    lines = []
    for lo, hi in zip(EDGES[:-1], EDGES[1:]):
        m = (out["b0"] >= lo) & (out["b0"] < hi) if lo > 0 else out["b0"] < hi
        if m.any():
            lines.append(_row(name, f"b0 {lo:.2f}-{hi:.2f} m", out, m))
    return lines


def grip_rows(name: str, env_kwargs: dict, act_for, worlds: int, steps: int, seed: int) -> list[str]:
    """Table rows of grip starts, ``worlds`` per GRIP_BUCKETS share; ``act_for()`` a fresh controller."""
    lines = []
    for phase in GRIP_BUCKETS:
        out = play(env_kwargs, act_for(), "grip", worlds, steps, seed, grip_phase=phase)
        label = "grip frame" if phase == (1.0, 1.0) else f"reach-in {phase[0]:.2f}-{phase[1]:.2f}"
        lines.append(_row(name, label, out, np.ones(worlds, bool)))
    return lines


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--policy", nargs="+", default=["carry_put"], help="shipped policy names or policy files")
    ap.add_argument("--start", choices=("lift", "put_down", "grip"), default="lift")
    ap.add_argument("--worlds", type=int, default=256)
    ap.add_argument("--seconds", type=float, default=5.0)
    ap.add_argument("--seed", type=int, default=7000)
    args = ap.parse_args(argv)
    if args.worlds < 1 or not args.seconds > 0:
        ap.error(f"--worlds {args.worlds} / --seconds {args.seconds}: both must be > 0")
    torch.set_num_threads(1)
    try:
        policies = pretrained.load_all(args.policy)
    except ValueError as err:
        ap.error(f"--policy {err}")
    env_kwargs = policies[0][1].env_kwargs
    steps = int(round(args.seconds * 30))
    per = " per reach-in share" if args.start == "grip" else ""
    print(f"# {args.start} starts, {args.worlds} worlds{per} (seed {args.seed}), {args.seconds:g} s, "
          f"{policies[0][0]}'s env config (evaluation's: the whole lift)")
    print("| controller | start | worlds | gripped % | lifted 1 s % | up at the end % | highest gain m | fell % |")
    print("|---|---|---|---|---|---|---|---|")
    controllers = [("hold the start pose", env_kwargs, hold_start_pose)]
    controllers += [(name, pol.env_kwargs, lambda pol=pol: policy_controller(pol)) for name, pol in policies]
    for name, kwargs, act_for in controllers:
        if args.start == "grip":
            lines = grip_rows(name, kwargs, act_for, args.worlds, steps, args.seed)
        else:
            lines = rows(name, play(kwargs, act_for(), args.start, args.worlds, steps, args.seed))
        print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

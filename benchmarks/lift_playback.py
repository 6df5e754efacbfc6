"""Does the pick-up clip's lift, played open loop as PD targets, lift the box from grip starts?

A diagnostic for the lift from the floor (grip starts lifted 0 % in every trained policy): N
worlds start from ``grip`` starts (the pick-up clip's grip frame, box on the floor) on the easy
aligned layout, and their PD targets follow the clip's joint angles from the grip frame to the
top of the lift (``lift_frames``) at ``--speed`` clip frames per control step, then hold the last
frame. ``--speed 0`` holds the start pose (the "hold the start pose" reference). Printed per speed:
the box bottom's highest point (mean over worlds, before any fall), % of worlds whose bottom rose
above 5 cm (SPEC §5's lifted) and above 10 cm, % that fell, and % still holding the box lifted at
the end. If open-loop targets lift, the clip is a usable prior for a learnt lift (e.g. behaviour
cloning of its targets); if they topple the humanoid, the lift needs closed-loop balance.
``--lookaheads`` adds rows for the state-indexed rule of the lift prior's "state" phase (target:
the clip frame nearest the current joint pose, L frames on; a negative L reads the lift backwards,
the put-down prior's rule), ``--start holding`` or ``put_down`` plays the same rows from those
starts instead of grip starts (the box in the hands; "down at the end" and "success" say whether
a rule sets it down, and onto its target), ``--policy`` rows for trained policies (shipped names or policy files, deterministic) on the
same starts, scored the same way. ``--trace K`` adds, under each row, the course of the lift every
K steps: the bottom's mean height and % above 5 cm, the root's height, the hands' mean depth below the box's top
face and their squeeze (how far the hand spheres sink into the faces they press, along the axis
the hands are apart on; ≤ 0 is no squeeze), in the box's own frame, over the worlds not fallen.

    PYTHONPATH=$PWD python benchmarks/lift_playback.py --worlds 64 --speeds 0 0.5 1 [--lookaheads 3 4 5] [--policy FILE ...]
    PYTHONPATH=$PWD python benchmarks/lift_playback.py --start holding --speeds 0 --lookaheads 0 -2 -4 -8
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from coohoi_baselines import pretrained  # noqa: E402
from coohoi_baselines.amp.lift_prior import LiftPrior  # noqa: E402
from coohoi_envs.config import PRESETS, CarryConfig  # noqa: E402
from coohoi_envs.core import REASONS, CarryCore  # noqa: E402
from coohoi_envs.humanoid import BODY_NAMES, action_map  # noqa: E402
from coohoi_envs.starts.builders import LIFTED_BOTTOM, bottom_height, hand_radius, lift_frames  # noqa: E402


def hands_on_box(core) -> tuple[np.ndarray, np.ndarray]:
    """(B,) mean depth of the two hands below the box's top face, and (B,) mean squeeze depth: hand
    radius + the box's half extent − |hand offset| along the box axis (x or y) the hands are apart on."""
    v, sc = core.variant, core.scale[:, None]
    half, centre = core.pool.half_extents[v] * sc, core._bbox_center[v] * sc
    mat = core._xmat[:, core.idx.object_body].reshape(-1, 3, 3)
    origin = core._xpos[:, core.idx.object_body] + np.einsum("bij,bj->bi", mat, centre)
    hands = core.idx.body[0, [BODY_NAMES.index("right_hand"), BODY_NAMES.index("left_hand")]]
    local = np.einsum("bji,bkj->bki", mat, core._xpos[:, hands] - origin[:, None])  # (B, 2, 3) box frame
    axis = np.abs(local[:, 0, :2] - local[:, 1, :2]).argmax(axis=1)  # the axis the hands are apart on
    along = np.take_along_axis(np.abs(local[..., :2]), axis[:, None, None].repeat(2, 1), axis=2)[..., 0]
    squeeze = hand_radius() + np.take_along_axis(half[:, :2], axis[:, None], axis=1) - along
    return (half[:, 2:3] - local[..., 2]).mean(axis=1), squeeze.mean(axis=1)


START_CHOICES = ("grip", "holding", "put_down")


def playback(speed: float, worlds: int, steps: int, seed: int, policy=None, lookahead: int | None = None,
             noise: float = 0.0, trace: int = 0, start: str = "grip") -> dict:
    """Play the clip's lift at ``speed`` frames a step (or ``policy``, or the nearest frame + ``lookahead``)
    from ``start`` starts; figures over ``worlds``."""
    env_kwargs = policy.env_kwargs if policy is not None else PRESETS["easy_aligned"]
    core = CarryCore(CarryConfig(**dict(env_kwargs, start_mix={start: 1.0}, termination_grace_steps=0,
                                        max_episode_steps=max(steps + 1, 2))), num_worlds=worlds, seed=seed)
    core.reset()
    res = core.compute(rewards=False)
    grip, top = lift_frames(core.motions)
    clip_targets = core.motions.qpos[grip: top + 1, 7:]  # the library's qpos: free root, then the 28 hinges
    prior = LiftPrior.from_env_kwargs(env_kwargs, phase="state", lookahead=lookahead) if lookahead is not None else None
    amap = action_map()
    start_pose = core._qpos[:, core.idx.dof_qpos[0]].copy()
    noise_rng = np.random.default_rng(seed)
    fell = np.zeros(worlds, bool)
    best = bottom_height(core)
    course = []
    for t in range(steps):
        if policy is not None:
            with torch.no_grad():
                actions = policy(torch.as_tensor(res.obs[:, 0], dtype=torch.float32)).numpy()
        elif prior is not None:  # the lift prior's own "state" targets (whatever its mask says)
            actions = prior.targets(torch.as_tensor(core.start_type, dtype=torch.float32), torch.full((worlds,), float(t)),
                                    torch.as_tensor(res.amp_obs[:, 0], dtype=torch.float32))[0].double().numpy()
        elif speed == 0:
            actions = amap.actions(start_pose)
        else:
            actions = amap.actions(np.broadcast_to(clip_targets[min(int(t * speed), top - grip)], start_pose.shape))
            if noise > 0:
                actions = actions + noise_rng.normal(0.0, noise, actions.shape)
        res = core.step(actions[:, None])
        fell |= res.reason == REASONS.index("fall")
        b = bottom_height(core)
        best = np.where(fell, best, np.maximum(best, b))
        if trace and (t + 1) % trace == 0 and not fell.all():
            below_top, squeeze = hands_on_box(core)
            up = ~fell
            root_z = core._xpos[:, core.idx.body[0, 0], 2]
            course.append((t + 1, float(b[up].mean()), float(np.mean(b[up] >= LIFTED_BOTTOM)), float(root_z[up].mean()),
                           float(below_top[up].mean()), float(squeeze[up].mean())))
    end_lifted = (~fell) & (bottom_height(core) >= LIFTED_BOTTOM)
    success = (~fell) & (res.distance < core.cfg.success_radius)
    return {"max_bottom": float(best.mean()), "lifted": float(np.mean(best >= LIFTED_BOTTOM)),
            "above_10cm": float(np.mean(best >= 0.10)), "fell": float(fell.mean()),
            "held_at_end": float(end_lifted.mean()), "down_at_end": float(np.mean((~fell) & ~end_lifted)),
            "success": float(success.mean()), "frames": top - grip, "course": course}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--worlds", type=int, default=64)
    ap.add_argument("--steps", type=int, default=150, help="control steps per world (5 s at 30 Hz)")
    ap.add_argument("--speeds", type=float, nargs="+", default=[0.0, 0.5, 1.0],
                    help="clip frames per control step (0 = hold the start pose)")
    ap.add_argument("--seed", type=int, default=3000)
    ap.add_argument("--start", choices=START_CHOICES, default="grip",
                    help="start type of every world (grip: box on the floor; holding, put_down: box in the hands)")
    ap.add_argument("--noise", type=float, default=0.0,
                    help="Gaussian noise std (action units) added to every clip-speed row's actions each step")
    ap.add_argument("--lookaheads", type=int, nargs="*", default=[],
                    help="rows for the nearest clip frame + L as targets (the lift prior's 'state' phase; "
                         "negative: L frames back, the put-down prior's)")
    ap.add_argument("--trace", type=int, default=0, metavar="K",
                    help="also print each row's course every K steps (bottom, hands below the top face, squeeze)")
    ap.add_argument("--policy", nargs="*", default=[], metavar="NAME_OR_FILE",
                    help="trained policies to score on the same starts (pretrained names or policy files)")
    args = ap.parse_args(argv)
    if any(s < 0 for s in args.speeds):
        ap.error(f"--speeds {args.speeds}: speeds are clip frames per step, >= 0")
    if args.noise < 0:
        ap.error(f"--noise {args.noise}: a standard deviation, >= 0")
    if args.trace < 0:
        ap.error(f"--trace {args.trace}: a step interval, >= 0 (0: no course)")
    try:
        policies = pretrained.load_all(args.policy)
    except ValueError as err:
        ap.error(f"--policy {err}")

    def row(label: str, r: dict) -> None:
        print(f"| {label} | {r['max_bottom']:.3f} | {100 * r['lifted']:.1f} | {100 * r['above_10cm']:.1f} | "
              f"{100 * r['fell']:.1f} | {100 * r['held_at_end']:.1f} | {100 * r['down_at_end']:.1f} | "
              f"{100 * r['success']:.1f} |", flush=True)
        if r["course"]:
            print("|   course: " + "; ".join(f"t{t} b {bm:.3f} m, {100 * up:.0f} % up, root {rz:.2f} m, hands {dt:.2f} m "
                                            f"below the top, squeeze {1e3 * sq:.0f} mm"
                                            for t, bm, up, rz, dt, sq in r["course"]) + " | | | | | | | |")

    print(f"{args.worlds} {args.start} starts, {args.steps} control steps")
    print("| targets | max bottom height m (mean) | lifted ≥ 5 cm % | ≥ 10 cm % | fell % | lifted at the end % | "
          "up, box down at the end % | success at the end % |")
    print("|---|---|---|---|---|---|---|---|")
    for s in args.speeds:
        r = playback(s, args.worlds, args.steps, args.seed, noise=args.noise, trace=args.trace, start=args.start)
        label = "hold the start pose" if s == 0 else f"clip lift ({r['frames']} frames) at ×{s:g} speed"
        row(label + (f", noise σ {args.noise:g}" if s > 0 and args.noise > 0 else ""), r)
    for L in args.lookaheads:
        row(f"nearest clip frame {L:+d}", playback(0.0, args.worlds, args.steps, args.seed, lookahead=L, trace=args.trace,
                                                  start=args.start))
    for name, pol in policies:
        row(f"policy {name} (deterministic)", playback(0.0, args.worlds, args.steps, args.seed, policy=pol, trace=args.trace,
                                                       start=args.start))
    return 0


if __name__ == "__main__":
    sys.exit(main())

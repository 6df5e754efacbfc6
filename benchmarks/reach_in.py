"""Does a policy reach in? Grip starts at fixed points of the pick-up clip's reach-in, stage by stage.

A grip start (``start_mix={"grip": 1}``) puts the humanoid in a pick-up clip frame at the box;
``grip_phase=(p, p)`` picks the frame: p = 0 the reach-in's first frame (standing upright at the
box, hands over it: where a walk would end), p = 1 the grip frame (crouched, hands squeezed into
the faces). Training draws p uniformly from ``grip_phase`` (0, 1), so a grip-start success rate
mixes starts that need the whole reach-in with starts that need none. This prints, per p, the
shares of episodes (deterministic actions, the policy's own env config, one episode a world) that
grip, lift (SPEC §6's stages, counted before the episode ends) and end early (a fall; with
the config's training-only terminations off, as in any evaluation):

    python benchmarks/reach_in.py [--policy carry_put] [--worlds 64] [--seed 5] [--steps 240] [--phases 0,0.25,0.5,0.75,1]
                                  [--jitter 0.1,20] [--offset -0.03,0.055,-15]

``--jitter`` moves the starts as ``CarryConfig.grip_jitter`` does (random, up to M metres and DEG
degrees, times 1 - p); ``--offset`` then moves every one by the same amount, e.g. to where
``walk_end_stance.py`` says a policy's walks end.

Session 33: ``carry_put`` v7 grips from 0 % of p = 0 starts and 100 % of p = 1 starts, so its
"grip-start" skill is the squeeze and lift, not the reach-in a walk's end needs; R33C grips from
97 % of p = 0 starts but 3 % of those moved 5.5 cm left and turned 15 degrees clockwise, where its
walks end.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from coohoi_baselines import pretrained  # noqa: E402
from coohoi_envs.config import CarryConfig, check_grip_jitter, check_grip_phase  # noqa: E402
from coohoi_envs.core import CarryCore  # noqa: E402
from coohoi_envs.rotations import quat_from_yaw, quat_mul  # noqa: E402
from coohoi_envs.starts.walk_end import from_face_frame, world_faces  # noqa: E402
from coohoi_envs.terms.stage_metrics import STAGES  # noqa: E402


def move_roots(core: CarryCore, closer: float, left: float, degrees: float) -> None:
    """Move every world's humanoid ``closer`` m towards its handle and ``left`` m to its left
    (the handle face's frame) and turn it ``degrees`` (counter-clockwise) about its root."""
    r = core.idx.root_qpos[0]
    _, heading = world_faces(core, np.arange(core.B))
    core._qpos[:, r:r + 2] += from_face_frame(np.tile([closer, left], (core.B, 1)), heading)
    core._qpos[:, r + 3:r + 7] = quat_mul(quat_from_yaw(np.full(core.B, np.radians(degrees))), core._qpos[:, r + 3:r + 7])
    core.batch.forward()


def reach_in_stages(policy, phase: float, worlds: int, seed: int, steps: int,
                    jitter: tuple[float, float] = (0.0, 0.0),
                    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> dict[str, float]:
    """Shares (%) of ``worlds`` grip starts at reach-in phase ``phase`` (roots moved by up to
    ``jitter``, CarryConfig.grip_jitter, then by ``offset``: ``move_roots``' closer, left, degrees)
    that grip, lift and end early."""
    cfg = CarryConfig(**{**dict(policy.env_kwargs), "start_mix": {"grip": 1.0}, "grip_phase": (phase, phase),
                         "grip_jitter": jitter, "max_episode_steps": steps})
    core = CarryCore(cfg, num_worlds=worlds, seed=seed)
    core.reset()
    if any(offset):
        move_roots(core, *offset)
    res = core.compute(rewards=False)
    seen = {k: np.zeros(worlds, bool) for k in ("gripped", "lifted", "ended")}
    done = np.zeros(worlds, bool)
    for _ in range(steps):
        with torch.no_grad():
            action = policy(torch.as_tensor(res.obs[:, 0], dtype=torch.float32)).numpy()
        res = core.step(action[:, None])
        for k in ("gripped", "lifted"):  # the flags of the episode that ran this step (before any reset)
            seen[k] |= ~done & core.stage_flags[:, STAGES.index(k)]
        seen["ended"] |= ~done & res.terminated
        done |= res.terminated | res.truncated
        if done.all():
            break
    return {k: 100.0 * float(v.mean()) for k, v in seen.items()}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--policy", default="carry_put", help="shipped policy name or policy file")
    ap.add_argument("--worlds", type=int, default=64)
    ap.add_argument("--seed", type=int, default=5)
    ap.add_argument("--steps", type=int, default=240, help="episode length, control steps (30 Hz)")
    ap.add_argument("--phases", default="0,0.25,0.5,0.75,1", help="reach-in phases p in [0, 1], comma-separated")
    ap.add_argument("--jitter", default="0,0", metavar="M,DEG",
                    help="move each start's root by up to M metres along/beside its heading and DEG degrees "
                         "of heading, times 1 - p (CarryConfig.grip_jitter): where a walk's end would be")
    ap.add_argument("--offset", default="0,0,0", metavar="CLOSER,LEFT,DEG",
                    help="then move every start's root CLOSER m towards the handle, LEFT m to its left and turn "
                         "it DEG degrees counter-clockwise (e.g. where walk_end_stance.py says the walks end)")
    args = ap.parse_args(argv)
    if args.worlds < 1 or args.steps < 1:
        ap.error(f"--worlds {args.worlds} --steps {args.steps}: each at least 1")
    try:
        phases = [float(p) for p in args.phases.split(",")]
        for p in phases:
            check_grip_phase((p, p))
        jitter = check_grip_jitter(tuple(float(v) for v in args.jitter.split(",")))
        offset = tuple(float(v) for v in args.offset.split(","))
        if len(offset) != 3 or not all(np.isfinite(offset)):
            raise ValueError(f"--offset {args.offset!r} must be three finite numbers CLOSER,LEFT,DEG, e.g. -0.03,0.055,-15")
        policy = pretrained.load(args.policy)
    except (ValueError, OSError, TypeError) as err:
        ap.error(f"{err}")
    torch.set_num_threads(1)
    print(f"{args.policy}: grip starts at reach-in phase p (0 upright at the box, 1 the grip frame), "
          f"{args.worlds} worlds, {args.steps} steps, seed {args.seed}, jitter {jitter[0]:g} m, {jitter[1]:g} deg, "
          f"offset {offset[0]:g} m closer, {offset[1]:g} m left, {offset[2]:g} deg")
    print("  p      gripped %  lifted %  ended early %")
    for p in phases:
        r = reach_in_stages(policy, p, args.worlds, args.seed, args.steps, jitter, offset)
        print(f"  {p:4.2f}   {r['gripped']:9.1f}  {r['lifted']:8.1f}  {r['ended']:13.1f}", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

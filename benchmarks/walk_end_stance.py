"""Where a policy's walks end against where the pick-up clip stands to grip, and what the hands do then.

Every clip-made start at the box (``stand_point``, ``grip``, the reach-in of ``grip_phase``) puts
the root where the pick-up clip has it, a fixed distance behind the handle's outer face; a walk
ends wherever SPEC §6's "reached" first holds (root within 0.3 m of the stand point, slow, 0.5 s).
This prints both, in the handle's face frame (metres behind the outer face, along the line through
the held point):

1. the clip: the root's distance behind the face at the reach-in's first frame, the pre-grasp and
   the grip frame, and the env's stand point (``CarryConfig.stand_offset``);
2. a policy's walks from default starts (deterministic actions, ``--worlds`` worlds, one episode
   each, the policy's own env config; ``--env-set`` changes fields of it, e.g.
   ``stand_offset=0.35``): at the step "reached" first holds, the root's distance behind the face
   and beside the line and its heading off the handle's (from the core's walk-end buffer), its
   height, the farther hand's distance from its grip point, and which bodies other than the hands
   and forearms press into the box (the humanoid leaning on it: SPEC §6's fall counts floor
   contacts only); then over the rest of the episode the closest that hand gets, and the shares
   that grip and lift (SPEC §6) or fall after reaching.

    python benchmarks/walk_end_stance.py [--policy carry_put] [--worlds 128] [--seed 7] [--env-set stand_offset=0.35]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from coohoi_baselines import pretrained  # noqa: E402
from coohoi_baselines.amp.config import parse_assignments  # noqa: E402
from coohoi_envs.config import CarryConfig  # noqa: E402
from coohoi_envs.core import CarryCore  # noqa: E402
from coohoi_envs.motions import library_of  # noqa: E402
from coohoi_envs.rotations import yaw_of  # noqa: E402
from coohoi_envs.scene import LEAN_BODIES, OBJECT_CONTACT_BODIES  # noqa: E402
from coohoi_envs.starts.builders import clip_frame_at_box, grip_frame, pre_grasp_frame, reach_frames  # noqa: E402
from coohoi_envs.terms.stage_metrics import STAGES  # noqa: E402
from coohoi_envs.terms.terminations import LEAN_DEPTH  # noqa: E402



def clip_stance(motion_set: str) -> dict[str, float]:
    """The pick-up clip's root distance behind the box's near face (m) at its reach-in's first
    frame, its pre-grasp and its grip frame."""
    lib = library_of(motion_set)
    names = ("reach-in first frame", "pre-grasp frame", "grip frame")
    behind = clip_frame_at_box(lib, [reach_frames(lib)[0], pre_grasp_frame(lib), grip_frame(lib)])[3]
    return {n: float(v) for n, v in zip(names, behind)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--policy", default="carry_put", help="shipped policy name or policy file")
    ap.add_argument("--worlds", type=int, default=128)
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--env-set", nargs="*", default=[], metavar="FIELD=VALUE", help="CarryConfig overrides")
    args = ap.parse_args(argv)
    if args.worlds < 1:
        ap.error(f"--worlds {args.worlds}: at least 1")
    try:
        pol = pretrained.load(args.policy)
        overrides = parse_assignments(args.env_set)
        cfg = CarryConfig(**{**dict(pol.env_kwargs), **overrides, "start_mix": {"default": 1.0}})
    except (ValueError, OSError, TypeError) as err:
        ap.error(str(err))
    torch.set_num_threads(1)

    print(f"pick-up clip, root behind the near face (m); the env's stand point: {cfg.stand_offset:.2f}")
    for name, v in clip_stance(cfg.motion_set).items():
        print(f"  {name:22s} {v:.3f}")

    W = args.worlds
    core = CarryCore(cfg, num_worlds=W, seed=args.seed)
    core.reset()
    res = core.compute(rewards=False)
    col = {s: STAGES.index(s) for s in ("fell", "reached", "gripped", "lifted")}
    reached_at = np.full(W, -1)
    at_reach = {k: np.full(W, np.nan) for k in ("behind", "lateral", "yaw", "height", "hand", "body_gap")}
    body_names = OBJECT_CONTACT_BODIES  # every body but the hands and forearms, in the sensors' order
    pressed = np.zeros((W, len(body_names)), bool)
    closest = np.full(W, np.inf)
    after = {s: np.zeros(W, bool) for s in ("gripped", "lifted", "fell")}
    done = np.zeros(W, bool)
    root = core.idx.body[0][0]
    for t in range(cfg.max_episode_steps):
        with torch.no_grad():
            actions = pol(torch.as_tensor(res.obs[:, 0], dtype=torch.float32)).numpy()
        added, was = core.walk_ends.added, core.stage_flags[:, col["reached"]].copy()
        res = core.step(actions[:, None])
        flags = core.stage_flags
        # the core keeps, in world order, the state of each walk whose "reached" began this step and
        # that did not end on it (finished worlds step on here: nothing resets them)
        rose = flags[:, col["reached"]] & ~was & ~res.terminated
        if core.walk_ends.added - added != rose.sum():
            raise RuntimeError("the core's walk-end ring and this script disagree on which walks ended")
        slot = np.full(W, -1)
        slot[rose] = (added + np.arange(rose.sum())) % core.walk_ends.capacity
        new = rose & ~done & (reached_at < 0)
        if new.any():
            q = core.walk_ends.qpos[slot[new]]
            at_reach["behind"][new], at_reach["lateral"][new] = -q[:, 0], q[:, 1]
            at_reach["yaw"][new] = np.degrees(yaw_of(q[:, 3:7]))  # 0: facing the handle
            at_reach["height"][new] = core._xpos[new, root, 2]
            at_reach["hand"][new] = res.grip_distance[new, 0]
            gaps = core._sensor[new][:, core.idx.object_contact[0]]  # the object distance sensors
            at_reach["body_gap"][new] = gaps.min(axis=1)
            pressed[new] = gaps < -LEAN_DEPTH
            reached_at[new] = t
        live = ~done & (reached_at >= 0)
        closest[live] = np.minimum(closest[live], res.grip_distance[live, 0])
        for s in after:
            after[s] |= live & flags[:, col[s]]
        done |= res.terminated | res.truncated
        if done.all():
            break
    r = reached_at >= 0
    print(f"\n{args.policy}: {r.sum()} of {W} default starts reached the stand point")
    if r.any():
        q = lambda x: "median %.3f (10-90 %%: %.3f-%.3f)" % (np.median(x), *np.percentile(x, [10, 90]))  # noqa: E731
        print(f"  at reaching: root behind the face {q(at_reach['behind'][r])} m")
        print(f"               root beside the line through the held point {q(at_reach['lateral'][r])} m")
        print(f"               heading off the handle's {q(at_reach['yaw'][r])} degrees")
        print(f"               root height {q(at_reach['height'][r])} m")
        print(f"               farther hand to its grip point {q(at_reach['hand'][r])} m")
        touching = pressed[r].any(axis=1)
        print(f"               a body other than the hands and forearms pressed into the object: "
              f"{100 * touching.mean():.1f} % (leaning on it), deepest median {1000 * np.median(at_reach['body_gap'][r]):.1f} mm")
        lean = pressed[r][:, [OBJECT_CONTACT_BODIES.index(b) for b in LEAN_BODIES]].any(axis=1)
        print(f"               the pelvis, torso or head (lean_bodies' default): {100 * lean.mean():.1f} %")
        share = pressed[r].mean(axis=0)
        print("               which: " + ", ".join(f"{n} {100 * s:.0f} %" for n, s in sorted(zip(body_names, share), key=lambda x: -x[1]) if s > 0))
        print(f"  after: closest that hand gets {q(closest[r])} m; "
              + ", ".join(f"{s} {100 * after[s][r].mean():.1f} %" for s in after))
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""``coohoi demo``: the shipped carry policy, or a scripted humanoid, in ``CooHOI-Carry-v0``, to a video.

By default it runs the shipped ``carry_put`` policy from a holding start (the baselines'
``coohoi_baselines.pretrained.demo.run_policy_demo``, found by name as the CLI finds its commands:
the env package does not import the trainers' package).
With ``--policy none`` (or without the baselines extra) it runs a scripted controller, which
needs no learning: the episode starts (reference-state init) from the
standing hold at the end of the bundled pick-up clip, box squeezed between the hands; the
script holds that pose as PD targets through the environment's action space, with an ankle
feedback on the centre of mass (PD alone tips forward under the box's weight within 2 s). It
shows the env, the grasp physics and the renderer working end to end; walking and carrying to
the target is what the trainers learn. (Raising the box further by script made it slip in the
grip: the hands rose 6 cm, the box 0 — measured; so the script does not try.)
"""

from __future__ import annotations

import argparse
import importlib
from typing import Optional

import numpy as np

from .config import START_TYPES
from .cli import UsageError, positive_float, positive_int, user_input
from .humanoid import DOF_NAMES, action_map

BALANCE_GAIN = 4.0  # ankle pitch (rad) per metre of centre of mass ahead of the feet (holds 5 kg; 2 s without)
FOOT_CENTRE = 0.045  # foot box centre ahead of the ankle, m
# what `coohoi demo` shows by default: the shipped carry policy from a holding start (seed 0 sets
# the box down 0.08 m from the target at 10 s), or, with --policy none or without the baselines
# extra, the scripted hold
DEFAULT_POLICY = "carry_put"
# the policy demo lives beside the shipped policies; named, not imported (the CLI registry's way)
POLICY_DEMO = "coohoi_baselines.pretrained.demo"
POLICY_SECONDS = 10.0
SCRIPT_SECONDS = 5.0


class HoldScript:
    """PD targets: the start pose, plus ankle pitch proportional to the centre of mass offset."""

    def __init__(self, start_pose: np.ndarray) -> None:
        self.start = start_pose.copy()
        self._ankles = [DOF_NAMES.index("right_ankle_y"), DOF_NAMES.index("left_ankle_y")]
        self.amap = action_map()

    def action(self, com_ahead: float) -> np.ndarray:
        """Action for a centre of mass ``com_ahead`` metres ahead of the feet's centre."""
        q = self.start.copy()
        q[self._ankles] += BALANCE_GAIN * com_ahead
        return np.clip((q - self.amap.offset) / self.amap.scale, -1.0, 1.0).astype(np.float32)


def write_video(out: str, frames: list, fps: float) -> None:
    """Frames to ``out``: a looping GIF or an .mp4 (any frame size)."""
    import imageio

    if out.endswith(".gif"):
        imageio.mimsave(out, frames, duration=1000.0 / fps, loop=0)
    else:
        imageio.mimsave(out, frames, fps=fps, macro_block_size=1)


def write_strip(out: str, frames: list, count: int) -> None:
    """``count`` evenly spaced frames (first and last included) side by side, as one image."""
    import imageio

    picks = np.linspace(0, len(frames) - 1, num=min(count, len(frames))).round().astype(int)
    imageio.imwrite(out, np.concatenate([frames[i] for i in picks], axis=1))


def write_outputs(env, out: str, frames: list, strip: Optional[str], strip_frames: int) -> None:
    """A demo's video (and strip, if asked for) at the env's frame rate; closes the env."""
    write_video(out, frames, env.metadata["render_fps"])
    if strip:
        write_strip(strip, frames, strip_frames)
    env.close()


def run_demo(out: str, seconds: float = 5.0, width: int = 480, height: int = 360, seed: int = 0,
             mass: float = 5.0, strip: Optional[str] = None, strip_frames: int = 6) -> dict:
    """Run the scripted hold and write ``out`` (.mp4 or .gif), and ``strip_frames`` of its frames
    side by side to ``strip`` (an image) if given; returns measured figures."""
    import gymnasium as gym

    import coohoi_envs  # noqa: F401
    from .motions import DEFAULT_MOTION_SET, MotionClip, MotionLibrary, load_motion_set

    entry = next(e for e in load_motion_set(DEFAULT_MOTION_SET) if e.path.stem == "pick_up")
    hold = MotionLibrary([MotionClip.load(entry.path).segment(3.6)])  # standing, box held
    env = gym.make("CooHOI-Carry-v0", init="reference", motion_set=hold, mass=(mass, mass),
                   target_distance=(2.0, 2.0), render_mode="rgb_array", render_width=width, render_height=height)
    env.reset(seed=seed)
    core = env.unwrapped.core
    script = HoldScript(core._qpos[0, core.idx.dof_qpos[0]])
    rest = core.asset.rest_height * core.scale[0]
    com = core.batch.bind("subtree_com")
    pelvis, feet = core.idx.body[0, 0], core.idx.body[0, [11, 14]]
    frames, heights, held = [env.render()], [], []
    for k in range(int(round(seconds / core.dt))):
        R = core._xmat[0, pelvis].reshape(3, 3)
        heading = np.array([R[0, 0], R[1, 0]]) / np.hypot(R[0, 0], R[1, 0])
        ahead = float(heading @ (com[0, pelvis] - core._xpos[0, feet].mean(axis=0))[:2]) - FOOT_CENTRE
        _, _, terminated, truncated, info = env.step(script.action(ahead))
        heights.append(float(core._xpos[0, core.idx.object_body, 2] - rest))
        held.append(info["reward_held"])
        frames.append(env.render())
        if terminated or truncated:
            break
    write_outputs(env, out, frames, strip, strip_frames)
    return {"frames": len(frames), "box_height_max": max(heights), "box_height_end": heights[-1],
            "box_height_min": min(heights), "reward_held_mean": float(np.mean(held))}


def cmd_demo(args: argparse.Namespace) -> int:
    if not args.out.endswith((".mp4", ".gif")):
        raise UsageError(f"--out {args.out}: the video must end in .mp4 or .gif")
    if args.strip is not None and not args.strip.endswith((".png", ".jpg")):
        raise UsageError(f"--strip {args.strip}: the strip must end in .png or .jpg")
    strip = dict(strip=args.strip, strip_frames=args.strip_frames)
    policy = None if args.policy.lower() == "none" else args.policy
    if policy is not None:
        try:
            policy_demo = importlib.import_module(POLICY_DEMO)
        except ImportError as err:
            if policy != DEFAULT_POLICY:
                raise UsageError(f"--policy needs the baselines extra ({err}): pip install -e \".[baselines]\"") from None
            # the env package alone: the scripted demo, which needs no torch
            print(f"note: the default policy {DEFAULT_POLICY} needs the baselines extra "
                  "(pip install -e \".[baselines]\"); showing the scripted demo")
            policy = None
    if policy is not None:
        with user_input("--policy"):
            policy_demo.load(policy)
        r = policy_demo.run_policy_demo(args.out, policy, args.seconds or POLICY_SECONDS, args.width, args.height, args.seed,
                            args.start, **strip)
        print(f"wrote {args.out}: {r['frames']} frames from a {args.start} start; box {r['distance']:.2f} m from its "
              "target at the end; stages: " + (", ".join(k for k, v in r.items() if v is True) or "none"))
        return 0
    r = run_demo(args.out, args.seconds or SCRIPT_SECONDS, args.width, args.height, args.seed, args.mass, **strip)
    print(f"wrote {args.out}: {r['frames']} frames; box above its resting height "
          f"min {r['box_height_min']:.2f} / max {r['box_height_max']:.2f} / end {r['box_height_end']:.2f} m; "
          f"mean r_held {r['reward_held_mean']:.2f}")
    return 0


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = subparsers.add_parser("demo", help="the shipped carry policy (or a scripted humanoid) in CooHOI-Carry-v0 → video")
    p.add_argument("--out", default="demo.mp4", help=".mp4 or .gif")
    p.add_argument("--seconds", type=positive_float, default=None,
                   help=f"default {POLICY_SECONDS:g} with a policy (a carry takes that), {SCRIPT_SECONDS:g} scripted")
    p.add_argument("--width", type=positive_int, default=480)
    p.add_argument("--height", type=positive_int, default=360)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--mass", type=positive_float, default=5.0, help="box mass, kg")
    p.add_argument("--policy", default=DEFAULT_POLICY, metavar="NAME",
                   help=f"a shipped policy (coohoi_baselines.pretrained) or a policy file (default {DEFAULT_POLICY}: "
                        "it carries the box to the target and sets it down in 81 %% of holding starts, and lifts it "
                        "from the floor in 98 %% of grip starts); "
                        "'none': the scripted controller")
    p.add_argument("--start", default="holding", choices=tuple(t for t in START_TYPES if t != "reference"),
                   help="with --policy: how the episode starts (default holding: box in the hands)")
    p.add_argument("--strip", default=None, metavar="OUT.png",
                   help="also write --strip-frames evenly spaced frames side by side to this image")
    p.add_argument("--strip-frames", type=positive_int, default=6)
    p.set_defaults(func=cmd_demo)
    return p

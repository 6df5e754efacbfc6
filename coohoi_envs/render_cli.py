"""``coohoi render ...``: still images of environments and of the object library."""

from __future__ import annotations

import argparse

import numpy as np


def cmd_frame(args: argparse.Namespace) -> int:
    """Render the first frame of an environment id after reset."""
    import gymnasium as gym
    import imageio

    import coohoi_envs  # noqa: F401

    env = gym.make(args.env, render_mode="rgb_array", render_width=args.width, render_height=args.height)
    env.reset(seed=args.seed)
    img = env.render()
    imageio.imwrite(args.out, np.asarray(img))
    env.close()
    print(f"wrote {args.out}")
    return 0


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = subparsers.add_parser("render", help="render still images")
    sub = p.add_subparsers(dest="render_cmd", required=True)
    f = sub.add_parser("frame", help="one frame of an environment at reset")
    f.add_argument("--env", default="CooHOI-Carry-v0")
    f.add_argument("--out", required=True, help="output .png")
    f.add_argument("--seed", type=int, default=0)
    f.add_argument("--width", type=int, default=640)
    f.add_argument("--height", type=int, default=480)
    f.set_defaults(func=cmd_frame)
    from .objects.render import add_objects_parser

    add_objects_parser(sub)
    return p

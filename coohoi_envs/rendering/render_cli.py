"""``coohoi render ...``: still images of environments and of the object library."""

from __future__ import annotations

import argparse
from typing import Any, Callable

import numpy as np

from ..cli import UsageError, positive_int

COOP_IDS = ("coohoi/coop_carry_v0",)  # PettingZoo ids (parallel API)


def _gymnasium(env_id: str, **kwargs: Any):
    import gymnasium as gym

    try:
        return gym.make(env_id, **kwargs)
    except (gym.error.NameNotFound, gym.error.NamespaceNotFound, gym.error.VersionNotFound):
        return None


def _pettingzoo(env_id: str, **kwargs: Any):
    import pettingzoo
    from pettingzoo.env_registry.exceptions import PettingZooRegistryError

    try:
        return pettingzoo.make("parallel", env_id, **kwargs)
    except PettingZooRegistryError:
        return None


# the id families ``render frame`` accepts, tried in order; each maker returns None for an id it does not know
ENV_FAMILIES: dict[str, Callable[..., Any]] = {"Gymnasium": _gymnasium, "PettingZoo": _pettingzoo}


def make_render_env(env_id: str, width: int, height: int):
    """An rgb_array env for a Gymnasium id (``CooHOI-Carry-v0``) or a PettingZoo id (``coohoi/coop_carry_v0``)."""
    import coohoi_envs

    for make in ENV_FAMILIES.values():
        env = make(env_id, render_mode="rgb_array", render_width=width, render_height=height)
        if env is not None:
            return env
    known = ", ".join([*coohoi_envs.SINGLE_AGENT_IDS, *COOP_IDS])
    raise UsageError(f"--env {env_id}: not a {' or '.join(ENV_FAMILIES)} id; coohoi ids: {known}")


def cmd_frame(args: argparse.Namespace) -> int:
    """Render the first frame of an environment id after reset."""
    import imageio

    env = make_render_env(args.env, args.width, args.height)
    env.reset(seed=args.seed)
    img = env.render()
    imageio.imwrite(args.out, np.asarray(img))
    env.close()
    print(f"wrote {args.out}")
    return 0


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = subparsers.add_parser("render", help="render still images")
    sub = p.add_subparsers(dest="render_cmd", required=True)
    f = sub.add_parser("frame", help="one frame of an environment at reset (Gymnasium or PettingZoo id)")
    f.add_argument("--env", default="CooHOI-Carry-v0",
                   help="CooHOI-Carry-v0 (or -Table/-Armchair/-HighStool-v0) or coohoi/coop_carry_v0")
    f.add_argument("--out", required=True, help="output .png")
    f.add_argument("--seed", type=int, default=0)
    f.add_argument("--width", type=positive_int, default=640)
    f.add_argument("--height", type=positive_int, default=480)
    f.set_defaults(func=cmd_frame)
    from ..objects.render import add_objects_parser

    add_objects_parser(sub)
    return p

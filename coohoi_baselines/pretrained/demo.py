"""``coohoi demo --policy NAME``: a shipped policy carrying in ``CooHOI-Carry-v0``, to a video.

``coohoi_envs.demo`` (the command, and its scripted demo) finds this module by name, so the env
package needs neither torch nor this package; without them it shows the scripted demo.
"""

from __future__ import annotations

from typing import Optional

import gymnasium as gym
import numpy as np

import coohoi_envs  # noqa: F401  (registers CooHOI-Carry-v0)
from coohoi_envs.demo import write_outputs

from . import load


def run_policy_demo(out: str, name: str, seconds: float = 8.0, width: int = 480, height: int = 360, seed: int = 0,
                    start: str = "holding", strip: Optional[str] = None, strip_frames: int = 6) -> dict:
    """Run a shipped policy (``load``: a name or a policy file) on its own config from ``start``
    starts and write ``out`` (and a strip of frames, as ``run_demo``); returns the episode's stage
    flags and distance to the target."""
    policy = load(name)
    kwargs = dict(policy.env_kwargs, init="default", start_mix={start: 1.0})
    env = gym.make("CooHOI-Carry-v0", render_mode="rgb_array", render_width=width, render_height=height, **kwargs)
    obs, info = env.reset(seed=seed)
    frames = [env.render()]
    for _ in range(int(round(seconds / env.unwrapped.core.dt))):
        obs, _, terminated, truncated, info = env.step(policy(obs[None].astype(np.float32))[0])
        frames.append(env.render())
        if terminated or truncated:
            break
    write_outputs(env, out, frames, strip, strip_frames)
    stages = {k.removeprefix("stage_"): bool(v) for k, v in info.items() if k.startswith("stage_")}
    return {"frames": len(frames), "distance": float(info["distance_to_target"]), **stages}


__all__ = ["load", "run_policy_demo"]

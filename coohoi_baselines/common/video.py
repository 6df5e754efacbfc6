"""Render a few evaluation episodes of world 0 to an mp4 (or gif) with imageio."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Callable

import torch
from torchrl.envs.utils import ExplorationType, set_exploration_type


@torch.no_grad()
def record_video(env: Any, actor: Callable, path: Path, episodes: int = 2, seed: int = 0,
                 width: int = 480, height: int = 480, max_steps: int = 2000) -> Path:
    """Run ``episodes`` episodes of ``env`` (batch size 1 is enough) and write world 0's frames."""
    import imageio.v2 as imageio

    from coohoi_envs.rendering.render import WorldRenderer

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    renderer = WorldRenderer(env.core, width, height, world=0)
    fps = round(1.0 / env.core.dt)
    env.set_seed(seed)
    td = env.reset()
    done_eps, steps = 0, 0
    try:
        with imageio.get_writer(str(path), fps=fps) as writer, set_exploration_type(ExplorationType.DETERMINISTIC):
            writer.append_data(renderer.rgb())
            while done_eps < episodes and steps < max_steps:
                td = actor(td)
                td, td_next = env.step_and_maybe_reset(td)
                writer.append_data(renderer.rgb())
                done_eps += int(td.get(("next", "done"))[0].item())
                steps += 1
                td = td_next
    finally:
        renderer.close()
    return path

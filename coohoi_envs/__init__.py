"""coohoi environments: MuJoCo humanoids carrying objects, alone (Gymnasium) and together (PettingZoo).

Importing the package registers the Gymnasium ids (``CooHOI-Carry-v0`` and one per object
category); ``gymnasium.make_vec(id, num_envs=N)`` gives the batched vector env.
"""

from __future__ import annotations

import os
import sys

# Headless Linux: offscreen rendering through EGL unless the user chose a GL backend.
# (MuJoCo reads MUJOCO_GL when it is first imported, so this must precede that import.)
if sys.platform.startswith("linux") and not os.environ.get("DISPLAY") and "MUJOCO_GL" not in os.environ:
    os.environ["MUJOCO_GL"] = "egl"

import gymnasium as gym  # noqa: E402

from .config import COOP_DEFAULTS, CarryConfig  # noqa: E402
from .scene import PhysicsConfig  # noqa: E402

__version__ = "0.1.0"

# id suffix → object category, for the single-agent carry family
SINGLE_AGENT_IDS = {
    "CooHOI-Carry-v0": "box",
}


def _register() -> None:
    for env_id, category in SINGLE_AGENT_IDS.items():
        if env_id in gym.registry:
            continue
        gym.register(
            id=env_id,
            entry_point="coohoi_envs.gym_env:CarryEnv",
            vector_entry_point="coohoi_envs.gym_env:CarryVectorEnv",
            kwargs={"object": category},
            disable_env_checker=False,
        )


_register()

__all__ = ["CarryConfig", "PhysicsConfig", "COOP_DEFAULTS", "SINGLE_AGENT_IDS", "__version__"]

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

# id → default kwargs of the single-agent carry family. Furniture keeps its size within ±20 %:
# at the box's ×1.5 an armchair is wider than sphere hands can squeeze (docs/objects.md).
SINGLE_AGENT_IDS = {
    "CooHOI-Carry-v0": {"object": "box"},
    "CooHOI-Carry-Table-v0": {"object": "table", "size_scale": (0.8, 1.2)},
    "CooHOI-Carry-Armchair-v0": {"object": "armchair", "size_scale": (0.8, 1.2)},
    "CooHOI-Carry-HighStool-v0": {"object": "high_stool", "size_scale": (0.8, 1.2)},
}


def _register() -> None:
    for env_id, defaults in SINGLE_AGENT_IDS.items():
        if env_id in gym.registry:
            continue
        gym.register(
            id=env_id,
            entry_point="coohoi_envs.faces.gym_env:CarryEnv",
            vector_entry_point="coohoi_envs.faces.gym_env:CarryVectorEnv",
            kwargs=dict(defaults),
            disable_env_checker=False,
        )


_register()

# PettingZoo registry: pettingzoo.make("parallel", "coohoi/coop_carry_v0"); optional, so that a
# broken or missing pettingzoo never takes the Gymnasium ids down with it.
try:
    import pettingzoo as _pz  # noqa: E402

    if "coohoi/coop_carry_v0" not in _pz.parallel_registry:
        _pz.register("parallel", "coohoi/coop_carry_v0", entry_point="coohoi_envs.coop_carry_v0:parallel_env")
        _pz.register("aec", "coohoi/coop_carry_v0", entry_point="coohoi_envs.coop_carry_v0:env")
except ImportError:  # pragma: no cover - pettingzoo is a declared dependency
    pass

__all__ = ["CarryConfig", "PhysicsConfig", "COOP_DEFAULTS", "SINGLE_AGENT_IDS", "__version__"]

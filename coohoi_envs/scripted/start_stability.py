"""How a start type holds up by itself: PD targets frozen at the start pose (SPEC §8's measure).

Its own module above the core (it builds one), so that ``starts`` stays below it.
"""

from __future__ import annotations

import numpy as np

from ..config import START_TYPES, CarryConfig
from ..core import REASONS, CarryCore
from ..humanoid import action_map
from ..starts.builders import LIFTED_BOTTOM, bottom_height


def start_stability(start: str, worlds: int = 64, seconds: float = 1.0, seed: int = 0, action_noise: float = 0.0,
                    **config) -> dict:
    """Start ``worlds`` worlds of type ``start`` and hold the start pose with PD alone (actions =
    ``action_map().actions(initial joint angles)``) for ``seconds``; falls checked from step 0.

    ``action_noise``: a Gaussian of this std (action units, fresh each step, clipped to [-1, 1])
    added to the actions — a policy's exploration noise around the pose (AMP/ASE: 0.055).

    ``config``: CarryConfig fields (default box 2–5 kg). Returns fractions: ``up`` (no fall),
    ``lifted_at_start`` (box bottom ≥ LIFTED_BOTTOM), ``box_kept`` (of those, still lifted at the
    end; nan if none), ``start_type_share`` (worlds that kept that start type, not redone by default)
    and ``seconds_up`` (mean time to the fall, ``seconds`` for a world that stays up).
    """
    kw = dict(mass=(2.0, 5.0), termination_grace_steps=0, start_mix={start: 1.0})
    kw.update(config)
    core = CarryCore(CarryConfig(**kw), num_worlds=worlds, seed=seed)
    core.reset()
    actions = action_map().actions(core._qpos[:, core.idx.dof_qpos[0]])[:, None]
    lifted0 = bottom_height(core) >= LIFTED_BOTTOM
    fell = np.zeros(worlds, dtype=bool)
    steps = int(round(seconds / core.dt))
    up_steps = np.full(worlds, steps)
    rng = np.random.default_rng(seed + 1)
    for t in range(steps):
        a = actions if action_noise == 0 else np.clip(actions + action_noise * rng.standard_normal(actions.shape), -1, 1)
        now = core.step(a).reason == REASONS.index("fall")
        up_steps[now & ~fell] = t + 1  # steps survived, the one it fell in included
        fell |= now
    kept = lifted0 & (bottom_height(core) >= LIFTED_BOTTOM)
    return {
        "start_type_share": float(np.mean(core.start_type == START_TYPES.index(start))),
        "up": float(1.0 - fell.mean()),
        "lifted_at_start": float(lifted0.mean()),
        "box_kept": float(kept.sum() / lifted0.sum()) if lifted0.any() else float("nan"),
        "seconds_up": float(up_steps.mean() * core.dt),
    }


__all__ = ["start_stability"]

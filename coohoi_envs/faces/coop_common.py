"""Pieces shared by the cooperative faces (PettingZoo ``coop_carry_v0`` and the TorchRL env).

Kept free of PettingZoo and torch imports so either face can use it without the other.
"""

from __future__ import annotations

from typing import Any, Optional

import numpy as np

from ..config import COOP_DEFAULTS, CarryConfig
from ..core import REASONS, TERM_NAMES, CarryCore, StepResult
from ..terms.stage_metrics import INFO_KEYS as STAGE_KEYS

AGENT_PREFIX = "humanoid"  # agents are humanoid_0, humanoid_1, ...; TorchRL groups them as "humanoid"
TERM_KEYS = TERM_NAMES
# Every per-agent info key, present at every step (fixed keys and numeric values: TorchRL's
# PettingZooWrapper builds its info spec from the reset info and converts each value to a tensor).
INFO_KEYS = TERM_KEYS + ("reward_task", "success", "distance_to_target", "amp_obs", "termination_reason", "handle") \
    + STAGE_KEYS + ("start_type", "episode_step", "grip_distance")


def agent_names(num_agents: int) -> list[str]:
    """``["humanoid_0", ..., "humanoid_{N-1}"]``."""
    return [f"{AGENT_PREFIX}_{i}" for i in range(num_agents)]


def make_coop_config(num_agents: int = 2, object: Any = "long_box", config: Optional[CarryConfig] = None,
                     **config_kwargs: Any) -> CarryConfig:
    """The cooperative env's config: ``COOP_DEFAULTS`` under the caller's kwargs.

    With ``num_agents == 1`` the single-agent defaults of ``CarryConfig`` apply instead (so
    ``num_agents=1, object="box"`` is exactly ``CooHOI-Carry-v0``: 2–13 kg, scale 0.5–1.5,
    distances 1–20 m). ``config`` is an alternative to kwargs, taken as is (``num_agents`` and
    ``object`` then come from it).
    """
    if config is not None:
        if config_kwargs:
            raise ValueError(f"pass either config= or config kwargs, not both (got {sorted(config_kwargs)})")
        if not isinstance(config, CarryConfig):
            raise ValueError(f"config must be a CarryConfig, got {type(config).__name__}")
        return config
    if "max_cycles" in config_kwargs:  # PettingZoo's name for the episode limit (pettingzoo.make(max_cycles=))
        cycles = config_kwargs.pop("max_cycles")
        steps = config_kwargs.setdefault("max_episode_steps", cycles)
        if steps != cycles:
            raise ValueError(f"max_cycles={cycles} and max_episode_steps={steps} disagree")
    base = dict(COOP_DEFAULTS) if num_agents != 1 else {}
    base.update(object=object, num_agents=num_agents)
    base.update(config_kwargs)
    return CarryConfig.from_kwargs(**base)


class TerminationReason(int):
    """Why an episode ended: an int code (index into ``core.REASONS``) that prints as, and compares
    equal to, its name (``""``, ``"fall"``, ``"kick"``, ``"physics"``).

    Being an int lets tensor-converting wrappers (TorchRL's) carry it; comparing with strings keeps
    ``info["termination_reason"] == "fall"`` working as in the Gymnasium env.
    """

    def __new__(cls, code: int) -> "TerminationReason":
        if not 0 <= int(code) < len(REASONS):
            raise ValueError(f"termination code {code} outside 0..{len(REASONS) - 1}")
        return super().__new__(cls, int(code))

    @property
    def name(self) -> str:
        return REASONS[int(self)]

    def __str__(self) -> str:
        return self.name

    def __repr__(self) -> str:
        return f"TerminationReason({self.name!r})"

    def __eq__(self, other: object) -> bool:
        if isinstance(other, str):
            return self.name == other
        return int(self) == other

    def __ne__(self, other: object) -> bool:
        return not self == other

    __hash__ = int.__hash__

    def __bool__(self) -> bool:
        return int(self) != 0

    def __reduce__(self):
        return (TerminationReason, (int(self),))


def agent_info(res: StepResult, world: int, agent: int, handle: int, core: CarryCore) -> dict[str, Any]:
    """The info dict of one agent in one world; the same keys at every step (``INFO_KEYS``):
    the world's running stage flags (SPEC §6, the team's episode), start type and episode step
    (control steps since the world's reset) and ``grip_distance`` (m, the farther hand from its
    grip point) included."""
    info: dict[str, Any] = {k: float(res.terms[k][world, agent]) for k in TERM_KEYS}
    info["reward_task"] = float(res.reward[world, agent])
    info["success"] = bool(res.success[world])
    info["distance_to_target"] = float(res.distance[world])
    info["amp_obs"] = np.array(res.amp_obs[world, agent])
    info["termination_reason"] = TerminationReason(res.reason[world])
    info["handle"] = int(handle)
    info.update({k: bool(v) for k, v in zip(STAGE_KEYS, core.stage_flags[world])})
    info["start_type"] = int(core.start_type[world])
    info["episode_step"] = int(core.steps[world])
    info["grip_distance"] = float(res.grip_distance[world, agent])
    return info

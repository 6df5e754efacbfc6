"""Stage metrics of SPEC §6: per episode, which stages of the task it reached.

fell; reached (root within 0.3 m of the stand point and slower than 0.2 m/s for 0.5 s without a
break); gripped (each hand within 0.1 m of its grip point for 0.5 s); lifted (SPEC §5's
bottom-height predicate, b >= ``lift_threshold``, for >= 1 s); halfway (object–target distance
at most half its start value); success (at the end: the step's ``success``).

Computed once, in the core, from per-step state (``StepResult``'s ``bottom``, ``stand_distance``,
``root_speed``, ``grip_distance``, ``distance``, ``success`` and the fall termination), so every
face and trainer reports the same thing. ``update`` is a pure vectorised function over worlds;
a world's flags are sticky over its episode (``success`` excepted: it is the current step's),
so at the step that ends an episode they are that episode's stages.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

STAGES = ("fell", "reached", "gripped", "lifted", "halfway", "success")
INFO_KEYS = tuple(f"stage_{s}" for s in STAGES)  # the faces' info keys, beside ``start_type``


@dataclass(frozen=True)
class StageLimits:
    """Thresholds of the stages (SPEC §6), times in control steps."""

    reach_radius: float = 0.3  # m, root to stand point (xy)
    reach_speed: float = 0.2  # m/s, root speed
    reach_steps: int = 15  # 0.5 s at 30 Hz
    grip_radius: float = 0.1  # m, each hand to its grip point
    grip_steps: int = 15
    lift_threshold: float = 0.05  # m, bottom height b (config.lift_threshold)
    lift_steps: int = 30  # 1 s
    halfway: float = 0.5  # share of the start distance

    @classmethod
    def for_control(cls, dt: float, lift_threshold: float = 0.05) -> "StageLimits":
        """SPEC §6's limits at a control period of ``dt`` seconds."""
        if not (math.isfinite(dt) and dt > 0):
            raise ValueError(f"control period dt={dt!r} must be a finite number > 0")
        steps = lambda t: max(1, int(math.ceil(t / dt - 1e-9)))  # noqa: E731
        return cls(reach_steps=steps(0.5), grip_steps=steps(0.5), lift_steps=steps(1.0), lift_threshold=lift_threshold)


@dataclass
class StageState:
    """Per-world running counters and flags (B worlds, A agents)."""

    reach_run: np.ndarray  # (B, A) int: consecutive steps each agent has been at its stand point, still
    grip_run: np.ndarray  # (B, A) int: consecutive steps both its hands have been at their grip points
    agent_reached: np.ndarray  # (B, A) bool: sticky
    agent_gripped: np.ndarray  # (B, A) bool: sticky
    lift_run: np.ndarray  # (B,) int: consecutive steps the object has been lifted
    start_distance: np.ndarray  # (B,) object–target distance at the episode's start
    flags: np.ndarray  # (B, len(STAGES)) bool, in STAGES order

    @classmethod
    def zeros(cls, num_worlds: int, num_agents: int) -> "StageState":
        B, A = num_worlds, num_agents
        return cls(reach_run=np.zeros((B, A), np.int64), grip_run=np.zeros((B, A), np.int64),
                   agent_reached=np.zeros((B, A), bool), agent_gripped=np.zeros((B, A), bool),
                   lift_run=np.zeros(B, np.int64), start_distance=np.zeros(B), flags=np.zeros((B, len(STAGES)), bool))

    def reset(self, ids: np.ndarray, start_distance: np.ndarray) -> None:
        """Start new episodes in worlds ``ids`` whose object–target distance is ``start_distance``."""
        for arr in (self.reach_run, self.grip_run, self.agent_reached, self.agent_gripped, self.lift_run, self.flags):
            arr[ids] = 0
        self.start_distance[ids] = start_distance

    def as_dict(self) -> dict:
        return {k: getattr(self, k).copy() for k in self.__dataclass_fields__}


def update(state: StageState, limits: StageLimits, fell: np.ndarray, stand_distance: np.ndarray,
           root_speed: np.ndarray, grip_distance: np.ndarray, bottom: np.ndarray, distance: np.ndarray,
           success: np.ndarray) -> np.ndarray:
    """Advance every world's counters and flags by one control step, in place; returns the flags.

    ``fell`` (B,) this step ended by a fall; ``stand_distance``, ``root_speed``, ``grip_distance``
    (B, A) per agent (the farther hand for grip); ``bottom``, ``distance``, ``success`` (B,). A
    world is reached / gripped once every agent has been (not necessarily at the same time).
    """
    at_stand = (stand_distance <= limits.reach_radius) & (root_speed < limits.reach_speed)
    state.reach_run[:] = np.where(at_stand, state.reach_run + 1, 0)
    state.agent_reached |= state.reach_run >= limits.reach_steps
    at_grip = grip_distance <= limits.grip_radius
    state.grip_run[:] = np.where(at_grip, state.grip_run + 1, 0)
    state.agent_gripped |= state.grip_run >= limits.grip_steps
    state.lift_run[:] = np.where(bottom >= limits.lift_threshold, state.lift_run + 1, 0)
    f = state.flags
    f[:, 0] |= np.asarray(fell, bool)
    f[:, 1] = state.agent_reached.all(axis=1)
    f[:, 2] = state.agent_gripped.all(axis=1)
    f[:, 3] |= state.lift_run >= limits.lift_steps
    f[:, 4] |= distance <= limits.halfway * state.start_distance
    f[:, 5] = np.asarray(success, bool)
    return f

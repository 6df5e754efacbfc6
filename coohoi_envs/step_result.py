"""What one control step of the core returns (``StepResult``) and the codes and names in it.

Its own module so that the core and the numpy reference composition (``reference_terms``) share
it without importing each other.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# termination_reason codes: index into this tuple ("drop": CarryConfig.drop_termination, off by default)
REASONS = ("", "fall", "kick", "physics", "drop", "lean")
TERM_NAMES = ("reward_walk", "reward_held", "reward_lift", "reward_carry", "reward_face",
              "reward_carry_speed", "reward_put", "reward_stance")  # SPEC §9 info keys


@dataclass
class StepResult:
    """Per-world, per-agent outputs of one control step (arrays over (B, A) or (B,))."""

    obs: np.ndarray  # (B, A, D) float32
    reward: np.ndarray  # (B, A) float32, r_G (averaged over agents if shared_reward)
    terms: dict  # name → (B, A) float64, TERM_NAMES
    terminated: np.ndarray  # (B,) bool
    truncated: np.ndarray  # (B,) bool
    reason: np.ndarray  # (B,) int8 index into REASONS
    success: np.ndarray  # (B,) bool
    distance: np.ndarray  # (B,) float64
    amp_obs: np.ndarray  # (B, A, 105) float32
    # per-step state the stage metrics read (SPEC §6, ``stage_metrics``)
    bottom: np.ndarray  # (B,) height of the object's lowest bounding-box corner, m
    stand_distance: np.ndarray  # (B, A) root to its walk target (stand point), xy, m
    root_speed: np.ndarray  # (B, A) root linear speed, m/s
    grip_distance: np.ndarray  # (B, A) the farther hand's distance from its grip point, m

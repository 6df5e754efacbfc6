"""The AMP-layout humanoid (SPEC §2): names, joint groups and the action → PD-target map."""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import mujoco
import numpy as np

REPO_ROOT = Path(__file__).resolve().parents[1]
ASSET_DIR = REPO_ROOT / "assets"  # top-level assets/, installed as package data (setup.cfg)
HUMANOID_XML = ASSET_DIR / "humanoid.xml"

BODY_NAMES: tuple[str, ...] = (
    "pelvis", "torso", "head",
    "right_upper_arm", "right_lower_arm", "right_hand",
    "left_upper_arm", "left_lower_arm", "left_hand",
    "right_thigh", "right_shin", "right_foot",
    "left_thigh", "left_shin", "left_foot",
)
NUM_BODIES = len(BODY_NAMES)

# Articulated joints in qpos order after the free root; each is one hinge or an XYZ hinge triple.
# (name, body it moves, number of hinges)
JOINTS: tuple[tuple[str, str, int], ...] = (
    ("abdomen", "torso", 3),
    ("neck", "head", 3),
    ("right_shoulder", "right_upper_arm", 3),
    ("right_elbow", "right_lower_arm", 1),
    ("left_shoulder", "left_upper_arm", 3),
    ("left_elbow", "left_lower_arm", 1),
    ("right_hip", "right_thigh", 3),
    ("right_knee", "right_shin", 1),
    ("right_ankle", "right_foot", 3),
    ("left_hip", "left_thigh", 3),
    ("left_knee", "left_shin", 1),
    ("left_ankle", "left_foot", 3),
)
DOF_NAMES: tuple[str, ...] = tuple(
    n for name, _, k in JOINTS for n in ((f"{name}_x", f"{name}_y", f"{name}_z") if k == 3 else (name,))
)
NUM_DOF = len(DOF_NAMES)  # 28

# Offsets of each joint's first DoF within the 28 hinge DoF.
JOINT_DOF_START: tuple[int, ...] = tuple(np.cumsum([0] + [k for _, _, k in JOINTS[:-1]]).tolist())
THREE_HINGE_JOINTS = tuple(i for i, (_, _, k) in enumerate(JOINTS) if k == 3)  # 8 joints
ONE_HINGE_JOINTS = tuple(i for i, (_, _, k) in enumerate(JOINTS) if k == 1)  # 4 joints
JOINT_BODY_INDEX = tuple(BODY_NAMES.index(b) for _, b, _ in JOINTS)

KEY_BODIES = ("right_hand", "left_hand", "right_foot", "left_foot")  # AMP key bodies
KEY_BODY_INDEX = tuple(BODY_NAMES.index(b) for b in KEY_BODIES)
HAND_INDEX = (BODY_NAMES.index("right_hand"), BODY_NAMES.index("left_hand"))
FOOT_INDEX = (BODY_NAMES.index("right_foot"), BODY_NAMES.index("left_foot"))
HEAD_INDEX = BODY_NAMES.index("head")
# Bodies whose floor contact is a fall (SPEC §6): all but hands and feet.
FALL_CONTACT_BODIES = tuple(b for b in BODY_NAMES if b not in ("right_hand", "left_hand", "right_foot", "left_foot"))


@dataclass(frozen=True)
class ActionMap:
    """q* = offset + scale · a for a ∈ [-1, 1]^28 (SPEC §2)."""

    offset: np.ndarray  # (28,)
    scale: np.ndarray  # (28,)
    low: np.ndarray  # joint range lows (28,), radians
    high: np.ndarray

    def targets(self, action: np.ndarray) -> np.ndarray:
        return self.offset + self.scale * action

    def actions(self, targets: np.ndarray) -> np.ndarray:
        """The action whose PD targets are ``targets`` (..., 28), clipped to [-1, 1]: e.g. the
        "hold the start pose" reference controller, targets = the episode's initial joint angles."""
        return np.clip((np.asarray(targets) - self.offset) / self.scale, -1.0, 1.0)


@lru_cache(maxsize=1)
def humanoid_model() -> mujoco.MjModel:
    """The bare humanoid model (cached; do not mutate)."""
    return mujoco.MjModel.from_xml_path(str(HUMANOID_XML))


@lru_cache(maxsize=1)
def action_map() -> ActionMap:
    m = humanoid_model()
    rng = np.array([m.joint(n).range for n in DOF_NAMES], dtype=np.float64)
    low, high = rng[:, 0], rng[:, 1]
    offset = np.zeros(NUM_DOF)
    scale = np.zeros(NUM_DOF)
    for (name, _, k), start in zip(JOINTS, JOINT_DOF_START):
        sl = slice(start, start + k)
        if k == 3:
            scale[sl] = np.minimum(1.2 * np.maximum(np.abs(low[sl]), np.abs(high[sl])), np.pi)
        else:
            offset[sl] = 0.5 * (low[sl] + high[sl])
            scale[sl] = 0.7 * (high[sl] - low[sl])
    return ActionMap(offset=offset, scale=scale, low=low, high=high)


def standing_action() -> np.ndarray:
    """The action whose PD targets are the default standing pose (every hinge at 0): knees and
    elbows are 1-hinge joints whose action offset is the middle of their range (SPEC §2), so the
    zero action bends them by ≈ 80° and this one does not. Float32 (28,)."""
    return action_map().actions(np.zeros(NUM_DOF)).astype(np.float32)


@lru_cache(maxsize=1)
def standing_root_height() -> float:
    """Pelvis height at which the default pose's feet rest on the floor."""
    m = humanoid_model()
    d = mujoco.MjData(m)
    d.qpos[2] = 0.0
    mujoco.mj_forward(m, d)
    lowest = np.inf
    for foot in ("right_foot", "left_foot"):
        g = m.geom(foot)
        centre = d.geom_xpos[g.id]
        lowest = min(lowest, centre[2] - g.size[2])
    return float(-lowest + 1e-3)

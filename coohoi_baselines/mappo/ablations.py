"""The paper's ablation switches (§4.3), carried out by the environment's config.

- ``no_stand_point``: ``use_stand_point=False`` — the walk reward leads to the nearest point of
  the object's footprint instead of the handle's stand point, and the stand-point observation is 0.
- ``no_dynamics_obs``: ``whole_object_obs=True`` — each agent's handle features describe the whole
  object's bounding box instead of its own end box (the paper's "state information of the long
  object"); rewards still use the agent's handle.
- ``no_reverse_walk``: ``face_backward=False`` — the face reward counts forward walking only — and
  the discriminator's motion data lose every backward clip (tag ``reverse`` or a name containing
  ``backward``).
"""

from __future__ import annotations

from coohoi_envs.motions import DEFAULT_MOTION_SET, MotionClip, MotionLibrary
from coohoi_envs.motions.library import load_motion_set


def env_switches(no_stand_point: bool = False, no_dynamics_obs: bool = False,
                 no_reverse_walk: bool = False) -> dict[str, bool]:
    """The env config fields that carry out the ablations (``CarryConfig``, SPEC-silent, docs/env.md)."""
    return {"use_stand_point": not no_stand_point, "whole_object_obs": no_dynamics_obs,
            "face_backward": not no_reverse_walk}


def is_backward(clip: MotionClip) -> bool:
    """A backward (reverse-walk) clip: tagged ``reverse`` or named ``*backward*``."""
    name = (clip.name or "").lower()
    return "reverse" in tuple(clip.tags or ()) or "backward" in name


def motion_library(motion_set: str = "", no_reverse_walk: bool = False) -> MotionLibrary:
    """The motion set (default: the bundled mix), minus backward clips when ``no_reverse_walk``."""
    path = motion_set or DEFAULT_MOTION_SET
    if not no_reverse_walk:
        return MotionLibrary.from_file(path)
    entries = load_motion_set(path)
    clips, weights = [], []
    for e in entries:
        c = MotionClip.load(e.path)
        if not is_backward(c):
            clips.append(c), weights.append(e.weight)
    if not clips:
        raise ValueError(f"{path}: no clip left after removing the backward ones")
    return MotionLibrary(clips, weights)

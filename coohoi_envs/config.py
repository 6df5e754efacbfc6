"""Typed environment configuration with SPEC defaults, validated on construction.

Every range is a ``(low, high)`` pair; a fixed value is a range of width 0.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field, fields
from types import MappingProxyType
from typing import Any, Mapping, Optional

from .objects import OBJECT_CATEGORIES, ObjectAsset
from .scene import LEAN_BODIES, MAX_AGENTS, OBJECT_CONTACT_BODIES, PhysicsConfig

INIT_MODES = ("default", "reference", "mixed")
# how an episode started (SPEC §6 splits the stage metrics by it): codes of CarryCore.start_type
START_TYPES = ("default", "reference", "stand_point", "holding", "grip", "lift", "walking", "put_down", "walk_end")  # codes: positions (append only)
HANDLE_MODES = ("random", "facing")  # which handle an episode uses (single agent)
RENDER_MODES = (None, "rgb_array", "human")
Range = tuple[float, float]
_FULL_TURN: Range = (-math.pi, math.pi)
_NONE: Range = (0.0, 0.0)
# Task layouts: the ranges each one gives the angle fields left unset (None), and how it reads them.
# "random": absolute world angles (the paper's randomisation). "aligned": offsets from the released
# CooHOI code's layout — the agent faces the object, the object turns its handle's face to the agent,
# the target lies straight ahead of the object along agent → object, turned like the object.
LAYOUTS: Mapping[str, Mapping[str, Range]] = MappingProxyType({
    "random": MappingProxyType(dict(agent_yaw=_FULL_TURN, object_yaw=_FULL_TURN, target_yaw=_FULL_TURN,
                                    target_direction=_FULL_TURN)),
    "aligned": MappingProxyType(dict(agent_yaw=_NONE, object_yaw=_NONE, target_yaw=_NONE, target_direction=_NONE)),
})
_LAYOUT_FIELDS = ("agent_yaw", "object_yaw", "target_yaw", "target_direction")


def _check_range(name: str, value: Any, low_bound: float = -math.inf, high_bound: float = math.inf) -> None:
    try:
        lo, hi = (float(v) for v in value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a (low, high) pair of numbers, got {value!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise ValueError(f"{name} must be finite, got {value!r}")
    if lo > hi:
        raise ValueError(f"{name}: low > high in {value!r}")
    if lo < low_bound or hi > high_bound:
        raise ValueError(f"{name}={value!r} outside [{low_bound}, {high_bound}]")


@dataclass(frozen=True)
class CarryConfig:
    """Configuration of the carry environments (single agent and cooperative).

    Defaults are the paper's single-agent box task (SPEC §3, §5, §6).
    """

    object: Any = "box"  # category name, a params dataclass with .build(), or an ObjectAsset
    num_agents: int = 1
    size_scale: Range = (0.5, 1.5)
    dimension_variants: int = 1  # >1: the category's default plus draws from its ranges, one per world
    variant_seed: int = 0  # seed of those draws (the pool is fixed per env)
    mass: Range = (2.0, 13.0)  # kg
    agent_distance: Range = (1.0, 20.0)  # humanoid → object centre, m
    target_distance: Range = (1.0, 20.0)  # object → target, m
    # angles (rad); None takes the layout's range (LAYOUTS): absolute under "random", offsets from
    # the aligned geometry under "aligned"
    target_yaw: Optional[Range] = None  # target orientation (aligned: relative to the object's yaw)
    object_yaw: Optional[Range] = None
    agent_yaw: Optional[Range] = None
    target_direction: Optional[Range] = None  # direction object → target (aligned: from agent → object)
    max_episode_steps: int = 600
    # ---- task layout and episode starts (docs/env.md "Task layouts and starts")
    layout: str = "random"  # a LAYOUTS name
    handle: str = "random"  # "random": any handle; "facing": the handle whose face looks at the agent
    init: str = "default"  # "default" | "reference" | "mixed" (reference-state init)
    reference_prob: float = 0.5  # share of reference starts when init == "mixed"
    # {start type: probability} over START_TYPES, summing to 1; None: from init / reference_prob.
    # Changeable between resets with CarryCore.set_start_mix (a curriculum).
    start_mix: Optional[Mapping[str, float]] = None
    reference_velocity_scale: float = 0.5  # reference starts: clip velocities × this (1 = the clip's)
    # walking starts: a frame of one of these clips (forward walks, no object) at the default start's
    # position and heading, at the clip's own velocity: the walk learnt from inside a stride, as the
    # lift is from inside the lift (from a standing start no trained policy walked beyond ~1 m)
    walking_clips: tuple = ("walk_forward_slow", "walk_forward")
    # holding starts: the target at this fraction of its drawn offset from the box (a carry curriculum
    # starts near the box and widens; 1 = the drawn distance). Changeable with set_holding_target_scale.
    holding_target_scale: float = 1.0
    # a training aid, not SPEC: this share of holding starts puts its target at a uniform fraction in
    # [0, 1) of that (scaled) offset, drawn per episode: put-down practice beside full carries. Session
    # 21's policy carried the box to full-distance targets and held it there: with the target 0.2 of
    # the way it had halfway 0.4 %, SR 0 (it never trained a put-down it had time for)
    near_target_share: float = 0.0
    # a training aid, not SPEC: lift starts draw their clip time from this share (lo, hi) of the lift
    # (0: the grip frame, box on the floor; 1: the top) instead of all of it. Session 28: carry_put
    # keeps the box up from 84-100 % of lift starts beginning 0.15 m or more up and from 0-10 % below
    # (a third of the lift's time), so practice can be put where the lift is not yet learnt
    lift_phase: tuple = (0.0, 1.0)
    # a training aid, not SPEC: grip starts draw their pose from this share (lo, hi) of the pick-up
    # clip's reach-in (0: its first frame, standing at the box; 1: the grip frame, the default)
    # at the clip's box size. Session 28: from the grip frame carry_put lifts 84 %, from the
    # pre-grasp pose (0.37 s earlier in the clip) it closes the hands in 6-14 %, after a walk never
    grip_phase: tuple = (1.0, 1.0)
    # a training aid, not SPEC: grip starts' root moved by up to (metres, degrees) — uniform along
    # and beside the handle's line and in heading — scaled by 1 - the frame's reach-in phase (the
    # grip frame unmoved). Session 33: R32Lp grips from 56 % of grip starts upright at the box, 11 %
    # of those 5.5 cm aside; its walks end 0.12-0.47 m behind the face, 15 degrees off (10-90 %)
    grip_jitter: tuple = (0.0, 0.0)
    # a training aid, not SPEC: walk_end starts replay the humanoid states of this many recent walks'
    # ends (default and walking starts at the moment they reach the stand point), placed at a fresh
    # draw's stand point. Session 30: every policy ends its walk crouched 0.24-0.32 m short of the
    # grip, a state no clip start (stand_point, grip) covers, so the grip is never practised from it
    walk_end_capacity: int = 1024
    # a training aid, not SPEC: walk_end starts move a share drawn uniformly from (lo, hi) of the way
    # from the replayed walk end to the pick-up clip's reach-in first frame at the clip's spot (pose,
    # root; velocities scaled down): 0 the walk end, 1 the reach-in start. Session 33: R33I grips
    # from 69 % of reach-in starts where its walks end but after its own walks (crouched, 0.26 m
    # behind the face) from none, and its walk-end starts never grip in training
    walk_end_blend: tuple = (0.0, 0.0)
    # default starts: the agent's distance beyond the spawn clearance × this (an approach curriculum:
    # short walks first; 1 = the drawn distance). Single-agent.
    approach_scale: float = 1.0
    # a training aid, not SPEC: this share of default starts at near_approach_scale of their distance
    # instead (drawn per episode; single-agent). Session 36: R35E walks into the box from a step away
    # (root 0.035 m behind the face, 94 % leaning on it), and practising only such starts (R36D) cost
    # the walk from rest at the full distance (in-run default reached 46 -> 27-34 % in 20 minutes)
    near_approach_share: float = 0.0
    near_approach_scale: float = 0.05
    motion_set: Any = None  # reference starts: motion-set file, a MotionLibrary, or None (the bundled mix)
    stand_offset: float = 0.2  # stand point distance outside the handle face, m
    # SPEC §5 reward: r_G = (w·(r_walk, r_held, r_lift, r_carry) + face_weight r_face
    # + carry_speed_weight r_carry_speed) / sum of weights
    task_weights: tuple[float, float, float, float] = (0.3, 0.4, 0.2, 0.5)  # walk, held, lift, carry
    face_weight: float = 0.0  # r_face's weight (the released code's 0; reported in info either way)
    # r_carry_speed's weight: the lifted object's speed towards the target (not in SPEC §5, whose
    # carry terms barely pay carrying over holding in place; 0 = SPEC's r_G; reported either way)
    carry_speed_weight: float = 0.0
    # r_put's weight: the object lowered onto its target while near it (not in SPEC §5, where holding
    # it up near the target pays 0.93 a step against 1 for placing it; 0 = SPEC's r_G)
    put_weight: float = 0.0
    # k of r_put's exp(-k e_xy^2 - 5 b^2): at 10 a box set down 0.2 m off pays 0.67 of a centred
    # one, at 50 0.14 (session 26's policies set it down 0.2-0.5 m past the target)
    put_sharpness: float = 10.0
    # r_stance's weight: before the lift, the root at the pick-up clip's spot (stance_range m behind
    # the handle's face, on its line, facing it; rewards.stance_reward). Not in SPEC §5 (0 = SPEC's
    # r_G): its r_walk is 1 anywhere within 0.2 m of the stand point, and session 33's walks end
    # 5.6 cm aside and 15 degrees off the spot from which their reach-in grips
    stance_weight: float = 0.0
    stance_range: tuple = (0.35, 0.5)  # r_stance's spot: the clip's root behind the face, reach-in start to grip, m
    stance_sharpness: float = 50.0  # k of r_stance's exp(-k e^2): 0.05 m off pays 0.88, 0.1 m 0.61
    # r_stance's height: the root no lower than the clip's at the same distance d of the farther hand
    # from its grip point: stance_height lo for d <= stance_reach lo, hi for d >= stance_reach hi,
    # linear between (the bundled clip's (0.45, 0.84) m over (0.13, 0.6) m). (0, 0): the height is free
    stance_height: tuple = (0.0, 0.0)
    stance_reach: tuple = (0.13, 0.6)
    # r_face is 1 while the object is near its target (as r_carry_speed is). False: SPEC §5's r_face,
    # which, weighted, pays walking about with the box near the target over putting it down there
    face_done_near: bool = False
    lift_threshold: float = 0.05  # "lifted": the object's lowest corner this high above the floor, m
    lift_height: float = 0.3  # r_lift is 1 from this bottom height up, m
    # r_held = exp(-held_sharpness · mean squared hand-grip distance). SPEC §5's 5 pays 0.95 with both
    # hands 0.1 m off their grip points, so letting go of a lifted box costs almost nothing there.
    held_sharpness: float = 5.0
    near_radius: float = 0.5  # "near": object centre this close (xy) to the target's, m
    place_radius: float = 0.2
    success_radius: float = 0.2
    target_speed: float = 1.0  # v* of r_walk, m/s
    fall_head_height: float = 0.3
    # a fall also when the pelvis is below this, m (0: SPEC §6's test alone). SPEC §6 misses a sit on
    # the heels (pelvis ≈ 0.12 m, only the feet touching): session 7's policy "did not fall" by it.
    # The pick-up clip's crouch, the lowest pose a carry needs, keeps the pelvis at 0.45 m.
    fall_root_height: float = 0.3
    kick_height: float = 0.3
    kick_speed: float = 1.0
    termination_grace_steps: int = 2
    # a physics fault also when the object moves faster than this, m/s (0: off). SPEC §6's fault is
    # a MuJoCo warning or a non-finite state; session 26 found a box flung at 15-18 m/s as its
    # holder fell (the contact solver releasing a deep squeeze), which met neither. A free fall from
    # 2 m ends at 6.3 m/s, and the humanoid's actuators cannot throw a 2-5 kg box at 10 m/s
    fault_object_speed: float = 10.0
    # a training option, not SPEC §6: end the episode (reason "drop") when the object, once lifted
    # by SPEC §6's measure (>= 1 s), is back on the floor away from its target (not near). Session
    # 19: with SPEC's terms alone the 2-hour policy set the box down where it stood 1.5 s into every
    # holding and lift start (standing by the box with the hands on it still pays 0.3 of r_G's 0.42)
    drop_termination: bool = False
    # a training option, not SPEC §6: end the episode (reason "lean") when, before any grip in it and
    # with the box on the floor and the hands off their grip points, the pelvis, torso or head
    # presses into the object. Session 32: 77 % of carry_put v7's walks "reached" the stand point
    # resting on the box (SPEC's fall counts floor contacts only), from where no hand reaches a grip
    lean_termination: bool = False
    # the bodies lean_termination watches (any of scene.OBJECT_CONTACT_BODIES). Session 32: with the
    # pelvis, torso and head watched, the walks' leans moved to the upper arms
    lean_bodies: tuple[str, ...] = LEAN_BODIES
    # the start types whose episodes lean_termination ends (default: every type). Session 34: under
    # it R34A's walks from default starts "reach" the stand point in 15 of 256 episodes against 71 in
    # SPEC's env (training: 0.1-2.7 % of default and walking starts against 20-28 % without it), so
    # the walk-end ring starves and the grip after a walk is hardly practised
    lean_starts: tuple[str, ...] = START_TYPES
    observe_mass: bool = False
    # the paper's ablations (§4.3): no stand point (the walk reward leads to the nearest face and the
    # stand-point observation is 0), no dynamics observation (handle features describe the whole
    # object's box, not the agent's handle box), no reverse walk (the face reward is forward-only)
    use_stand_point: bool = True
    whole_object_obs: bool = False
    face_backward: bool = True
    obs_noise_std: float = 0.0  # Gaussian noise on the task features g
    shared_reward: bool = False  # cooperative: average r_G over agents
    render_mode: Optional[str] = None
    render_width: int = 480
    render_height: int = 480
    physics: PhysicsConfig = field(default_factory=PhysicsConfig)

    def __post_init__(self) -> None:
        obj = self.object
        if isinstance(obj, str) and obj not in OBJECT_CATEGORIES:
            raise ValueError(f"object={obj!r} is unknown; known: {sorted(OBJECT_CATEGORIES)}")
        if not isinstance(obj, (str, ObjectAsset)) and not hasattr(obj, "build"):
            raise ValueError(f"object={obj!r} must be a category name, object parameters or an ObjectAsset")
        if not isinstance(self.num_agents, int) or not 1 <= self.num_agents <= MAX_AGENTS:
            raise ValueError(f"num_agents must be an int in 1..{MAX_AGENTS}, got {self.num_agents!r}")
        _check_range("size_scale", self.size_scale, 1e-3, 100.0)
        if not isinstance(self.dimension_variants, int) or not 1 <= self.dimension_variants <= 4096:
            raise ValueError(f"dimension_variants must be an int in 1..4096, got {self.dimension_variants!r}")
        _check_range("mass", self.mass, 1e-3)
        _check_range("agent_distance", self.agent_distance, 0.0)
        _check_range("target_distance", self.target_distance, 0.0)
        if self.layout not in LAYOUTS:
            raise ValueError(f"layout={self.layout!r} is unknown; choose one of {tuple(LAYOUTS)}")
        for name in _LAYOUT_FIELDS:  # unset angles take the layout's ranges
            if getattr(self, name) is None:
                object.__setattr__(self, name, LAYOUTS[self.layout][name])
            _check_range(name, getattr(self, name))
            object.__setattr__(self, name, tuple(float(v) for v in getattr(self, name)))
        if self.handle not in HANDLE_MODES:
            raise ValueError(f"handle={self.handle!r} is unknown; choose one of {HANDLE_MODES}")
        if self.num_agents > 1 and (self.layout != "random" or self.handle != "random"):
            raise ValueError(f"layout={self.layout!r} / handle={self.handle!r} are single-agent; with "
                             f"num_agents={self.num_agents} each agent's handle is assigned: use the defaults")
        if not isinstance(self.max_episode_steps, int) or self.max_episode_steps < 1:
            raise ValueError(f"max_episode_steps must be a positive int, got {self.max_episode_steps!r}")
        if self.init not in INIT_MODES:
            raise ValueError(f"init={self.init!r} is unknown; choose one of {INIT_MODES}")
        ms = self.motion_set
        if ms is not None and not isinstance(ms, (str, os.PathLike)) and not hasattr(ms, "sample_states"):
            raise ValueError(f"motion_set={ms!r} must be a motion-set path or a MotionLibrary")
        if not 0.0 <= self.reference_prob <= 1.0:
            raise ValueError(f"reference_prob must be in [0, 1], got {self.reference_prob}")
        w = self.task_weights
        if (not isinstance(w, (tuple, list)) or len(w) != 4
                or not all(isinstance(x, (int, float)) and math.isfinite(x) and x >= 0 for x in w)):
            raise ValueError(f"task_weights must be 4 finite numbers >= 0 (walk, held, lift, carry), got {w!r}")
        if self.start_mix is not None:
            if self.init != "default":
                raise ValueError(f"give either init={self.init!r} (with reference_prob) or start_mix, not both")
            object.__setattr__(self, "start_mix", check_start_mix(self.start_mix))  # a plain dict: picklable
        v = self.reference_velocity_scale
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
            raise ValueError(f"reference_velocity_scale must be a finite number >= 0, got {v!r}")
        wc = self.walking_clips
        if not isinstance(wc, (tuple, list)) or not wc or not all(isinstance(c, str) and c for c in wc):
            raise ValueError(f"walking_clips={wc!r} must be a non-empty tuple of clip names")
        object.__setattr__(self, "walking_clips", tuple(wc))
        check_holding_target_scale(self.holding_target_scale)
        for name in ("near_target_share", "near_approach_share"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and 0 <= v <= 1):
                raise ValueError(f"{name} must be a number in [0, 1], got {v!r}")
        check_approach_scale(self.approach_scale, self.num_agents)
        _check_fraction("near_approach_scale", self.near_approach_scale)  # single-agent through its share
        v = self.near_approach_share
        if v > 0 and self.num_agents > 1:
            raise ValueError(f"near_approach_share={v!r} is single-agent (num_agents={self.num_agents}); use 0")
        object.__setattr__(self, "lift_phase", check_lift_phase(self.lift_phase))
        object.__setattr__(self, "grip_phase", check_grip_phase(self.grip_phase))
        object.__setattr__(self, "grip_jitter", check_grip_jitter(self.grip_jitter))
        object.__setattr__(self, "walk_end_blend", check_walk_end_blend(self.walk_end_blend))
        for name in ("stand_offset", "lift_threshold", "place_radius", "success_radius", "target_speed",
                     "kick_speed", "obs_noise_std", "face_weight", "carry_speed_weight", "put_weight", "put_sharpness", "near_radius", "stance_weight",
                     "fall_root_height", "fault_object_speed"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must be a finite number >= 0, got {v!r}")
        for name in ("observe_mass", "use_stand_point", "whole_object_obs", "face_backward", "face_done_near",
                     "shared_reward", "drop_termination", "lean_termination"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"{name} must be True or False, got {getattr(self, name)!r}")
        object.__setattr__(self, "lean_bodies", check_lean_bodies(self.lean_bodies))
        object.__setattr__(self, "lean_starts", check_lean_starts(self.lean_starts))
        object.__setattr__(self, "stance_range", check_stance_range(self.stance_range))
        object.__setattr__(self, "stance_height", check_metre_pair("stance_height", self.stance_height,
                                                                    "root heights", "(0.45, 0.84)"))
        object.__setattr__(self, "stance_reach", check_metre_pair("stance_reach", self.stance_reach,
                                                                   "hand distances", "(0.13, 0.6)", strict=True))
        for name in ("lift_height", "held_sharpness", "stance_sharpness"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a finite number > 0, got {v!r}")
        if not sum(w) + self.face_weight + self.carry_speed_weight + self.put_weight + self.stance_weight > 0:
            raise ValueError(f"task_weights={w!r} with face_weight={self.face_weight!r}, carry_speed_weight="
                             f"{self.carry_speed_weight!r}, put_weight={self.put_weight!r} and stance_weight="
                             f"{self.stance_weight!r}: some weight must be > 0")
        if not isinstance(self.walk_end_capacity, int) or isinstance(self.walk_end_capacity, bool) \
                or self.walk_end_capacity < 1:
            raise ValueError(f"walk_end_capacity must be an int >= 1, got {self.walk_end_capacity!r}")
        if not isinstance(self.termination_grace_steps, int) or self.termination_grace_steps < 0:
            raise ValueError(f"termination_grace_steps must be an int >= 0, got {self.termination_grace_steps!r}")
        if self.render_mode not in RENDER_MODES:
            raise ValueError(f"render_mode={self.render_mode!r} is unknown; choose one of {RENDER_MODES}")
        if not isinstance(self.physics, PhysicsConfig):
            raise ValueError(f"physics must be a PhysicsConfig, got {self.physics!r}")

    def start_probabilities(self) -> tuple[float, ...]:
        """Probability of each START_TYPES entry at a reset, from start_mix or init / reference_prob."""
        return start_probabilities(self.start_mix if self.start_mix is not None else _init_mix(self))

    @classmethod
    def from_kwargs(cls, **kwargs: Any) -> "CarryConfig":
        """Build from env kwargs, rejecting unknown names (typos must not pass silently)."""
        names = {f.name for f in fields(cls)}
        unknown = sorted(set(kwargs) - names)
        if unknown:
            raise ValueError(f"unknown config field(s) {unknown}; known: {sorted(names)}")
        if isinstance(kwargs.get("physics"), dict):
            kwargs["physics"] = PhysicsConfig(**kwargs["physics"])
        return cls(**kwargs)


COOP_DEFAULTS = dict(
    object="long_box", num_agents=2, size_scale=(0.9, 1.0), mass=(15.0, 40.0),
    agent_distance=(2.0, 20.0), target_distance=(2.0, 20.0),
)


def _init_mix(cfg: CarryConfig) -> dict[str, float]:
    """The start mix that ``init`` / ``reference_prob`` mean."""
    if cfg.init == "default":
        return {"default": 1.0}
    if cfg.init == "reference":
        return {"reference": 1.0}
    return {"default": 1.0 - cfg.reference_prob, "reference": cfg.reference_prob}


def _check_fraction(name: str, scale: Any) -> float:
    """``scale`` as a float in (0, 1], or a ValueError naming ``name``."""
    if not (isinstance(scale, (int, float)) and math.isfinite(scale) and 0 < scale <= 1):
        raise ValueError(f"{name} must be a number in (0, 1], got {scale!r}")
    return float(scale)


def _phase_pair(phase: Any) -> bool:
    return isinstance(phase, (tuple, list)) and len(phase) == 2 and all(
        isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in phase)


def check_lift_phase(phase: Any) -> tuple[float, float]:
    """``phase`` as (lo, hi) floats with 0 <= lo < hi <= 1, or a ValueError naming it."""
    if not _phase_pair(phase) or not 0 <= phase[0] < phase[1] <= 1:
        raise ValueError(f"lift_phase={phase!r} must be (lo, hi) with 0 <= lo < hi <= 1 (shares of the lift's "
                         "time, 0 the grip frame, 1 the top), e.g. (0.0, 0.4)")
    return float(phase[0]), float(phase[1])


def _check_share_pair(name: str, pair: Any, meaning: str) -> tuple[float, float]:
    """``pair`` as (lo, hi) floats with 0 <= lo <= hi <= 1, or a ValueError naming ``name`` (``meaning``
    says what 0 and 1 are)."""
    if not _phase_pair(pair) or not 0 <= pair[0] <= pair[1] <= 1:
        raise ValueError(f"{name}={pair!r} must be (lo, hi) with 0 <= lo <= hi <= 1 ({meaning}), e.g. (0.0, 1.0)")
    return float(pair[0]), float(pair[1])


def check_grip_phase(phase: Any) -> tuple[float, float]:
    """``phase`` as (lo, hi) floats with 0 <= lo <= hi <= 1, or a ValueError naming it."""
    return _check_share_pair("grip_phase", phase, "shares of the pick-up clip's reach-in, 0 standing at the box, "
                                                  "1 the grip frame")


def check_grip_jitter(jitter: Any) -> tuple[float, float]:
    """``jitter`` as (metres, degrees) floats, each finite and >= 0, or a ValueError naming it."""
    if not _phase_pair(jitter) or not all(math.isfinite(v) and v >= 0 for v in jitter) or jitter[1] > 180:
        raise ValueError(f"grip_jitter={jitter!r} must be (metres, degrees), each >= 0 (degrees <= 180), e.g. (0.1, 20.0)")
    return float(jitter[0]), float(jitter[1])


def check_walk_end_blend(blend: Any) -> tuple[float, float]:
    """``blend`` as (lo, hi) floats with 0 <= lo <= hi <= 1, or a ValueError naming it."""
    return _check_share_pair("walk_end_blend", blend, "0 the replayed walk end, 1 the reach-in's first frame")


def check_stance_range(spot: Any) -> tuple[float, float]:
    """``spot`` as (lo, hi) metres behind the handle's face, finite, 0 <= lo <= hi, or a ValueError naming it."""
    return check_metre_pair("stance_range", spot, "distances behind the handle's face", "(0.35, 0.5)")


def check_metre_pair(name: str, pair: Any, what: str, example: str, strict: bool = False) -> tuple[float, float]:
    """``pair`` as (lo, hi) metres, finite, 0 <= lo <= hi (lo < hi if ``strict``), or a ValueError naming ``name``."""
    if not _phase_pair(pair) or not all(math.isfinite(v) and v >= 0 for v in pair) or pair[0] > pair[1] \
            or (strict and pair[0] == pair[1]):
        order = "lo < hi" if strict else "lo <= hi"
        raise ValueError(f"{name}={pair!r} must be (lo, hi) {what} in metres, 0 <= {order}, e.g. {example}")
    return float(pair[0]), float(pair[1])


def _check_names(name: str, value: Any, allowed: tuple[str, ...], what: str) -> tuple[str, ...]:
    """``value`` (a name or a sequence of them) as a tuple of distinct names from ``allowed``, or a
    ValueError naming ``name``."""
    names = (value,) if isinstance(value, str) else value
    if not isinstance(names, (tuple, list)) or not names or any(n not in allowed for n in names) \
            or len(set(names)) != len(names):
        raise ValueError(f"{name} must be distinct {what} from {allowed}, got {value!r}")
    return tuple(names)


def check_lean_bodies(bodies: Any) -> tuple[str, ...]:
    """``bodies`` as a tuple of distinct names from scene.OBJECT_CONTACT_BODIES, or a ValueError naming it."""
    return _check_names("lean_bodies", bodies, OBJECT_CONTACT_BODIES, "names")


def check_lean_starts(starts: Any) -> tuple[str, ...]:
    """``starts`` as a tuple of distinct names from START_TYPES, or a ValueError naming it."""
    return _check_names("lean_starts", starts, START_TYPES, "start types")


def check_holding_target_scale(scale: Any) -> float:
    """``scale`` as a float in (0, 1], or a ValueError naming it."""
    return _check_fraction("holding_target_scale", scale)


# config fields that shape training only, with the value SPEC's env has: evaluation and exported
# policies' env_kwargs use these values (a policy is scored on the task, not on its training aids)
TRAINING_ONLY_FIELDS: Mapping[str, Any] = {"drop_termination": False, "lean_termination": False, "lean_bodies": LEAN_BODIES,
                                           "lean_starts": START_TYPES,
                                           "near_target_share": 0.0, "lift_phase": (0.0, 1.0),
                                           "grip_phase": (1.0, 1.0), "grip_jitter": (0.0, 0.0), "walk_end_capacity": 1024,
                                           "walk_end_blend": (0.0, 0.0), "near_approach_share": 0.0,
                                           "near_approach_scale": 0.05}


def evaluation_kwargs(env_kwargs: Mapping[str, Any]) -> dict[str, Any]:
    """``env_kwargs`` with the training-only fields at SPEC's values (dropped: they are the defaults)."""
    return {k: v for k, v in env_kwargs.items() if k not in TRAINING_ONLY_FIELDS}


def check_approach_scale(scale: Any, num_agents: int = 1) -> float:
    """``scale`` as a float in (0, 1], or a ValueError naming it (below 1 single-agent only)."""
    scale = _check_fraction("approach_scale", scale)
    if scale != 1 and num_agents > 1:
        raise ValueError(f"approach_scale={scale!r} is single-agent (num_agents={num_agents}); use 1.0")
    return scale


def start_types_of(value: Any, field: str) -> tuple[str, ...]:
    """The START_TYPES names ``value`` gives, one or several different ones joined by ``+``; a
    ValueError naming ``field`` otherwise."""
    parts = tuple(p.strip() for p in str(value).split("+"))
    if not parts or any(p not in START_TYPES for p in parts) or len(set(parts)) != len(parts):
        raise ValueError(f"{field}={value!r}: one of {START_TYPES}, or several different ones joined "
                         "by '+', e.g. default+grip+holding")
    return parts


def check_start_mix(mix: Any) -> dict[str, float]:
    """Validate a start mix ``{start type: probability}`` (START_TYPES names, probabilities >= 0
    summing to 1); returns it as a plain dict of floats."""
    if not isinstance(mix, Mapping) or not mix:
        raise ValueError(f"start_mix must be a non-empty {{start type: probability}} dict, got {mix!r}")
    unknown = sorted(str(k) for k in mix if k not in START_TYPES)
    if unknown:
        raise ValueError(f"start_mix has unknown start type(s) {unknown}; known: {START_TYPES}")
    out = {}
    for k, p in mix.items():
        if isinstance(p, bool) or not isinstance(p, (int, float)) or not math.isfinite(p) or p < 0:
            raise ValueError(f"start_mix[{k!r}] must be a probability >= 0, got {p!r}")
        out[k] = float(p)
    total = sum(out.values())
    if abs(total - 1.0) > 1e-6:
        raise ValueError(f"start_mix probabilities must sum to 1, got {total:g} in {mix!r}")
    return out


def start_probabilities(mix: Mapping[str, float]) -> tuple[float, ...]:
    """A validated start mix as one probability per START_TYPES entry."""
    mix = check_start_mix(mix)
    return tuple(mix.get(name, 0.0) for name in START_TYPES)


class _Presets(Mapping):
    """Read-only name → env kwargs; each lookup returns a fresh dict (safe to edit, pickle, deep-copy)."""

    def __init__(self, presets: dict[str, dict[str, Any]]) -> None:
        self._presets = presets

    def __getitem__(self, name: str) -> dict[str, Any]:
        if name not in self._presets:
            raise KeyError(f"preset {name!r} is unknown; known: {sorted(self._presets)}")
        return dict(self._presets[name])

    def __iter__(self):
        return iter(self._presets)

    def __len__(self) -> int:
        return len(self._presets)


# Named env-kwarg sets: gym.make(id, **PRESETS["easy_aligned"]) (trainers and benchmarks share them).
PRESETS: Mapping[str, dict[str, Any]] = _Presets({
    # the released CooHOI code's layout: box straight ahead, handle facing the agent, target ahead
    "aligned": dict(layout="aligned", handle="facing"),
    # issue 14's evaluation config: 0.5 m box × 0.9–1.1, 2–5 kg, agent and target 1–3 m from the box
    "easy_aligned": dict(
        layout="aligned", handle="facing", size_scale=(0.9, 1.1), mass=(2.0, 5.0),
        agent_distance=(1.0, 3.0), target_distance=(1.0, 3.0),
    ),
})

"""A behaviour-cloning prior for the lift from the floor: the pick-up clip's lift as action targets.

No trained policy has lifted the box from grip starts (box resting, hands squeezed into its grip
faces): lifted 0 % in every run since session 8. The pick-up clip's lift, played open loop as PD
targets from the same starts (``benchmarks/lift_playback.py``), raises the box's bottom above
5–10 cm in most worlds but topples the humanoid — a motion to start from, not a controller. This
term pulls the actor's Gaussian means on grip-start steps towards that motion's actions:

    L_prior = mean over prior rows of Σ_dims (μ − a_clip(k))²

where a row is a prior row when its episode started as ``grip`` and its ``episode_step`` t is
below ``steps`` (``rows="grip_or_reached"``: also default, walking and walk_end starts from reaching their
stand point until the lift holds, SPEC §6's stages; ``rows="grip_or_at_box"``: those, and walk_end starts
from their first step until the lift holds; ``rows="grip_or_near_stand"``: those, and walks whose root is
within the reach radius of its stand point), and a_clip(k) = ``action_map().actions`` of
the clip's joint angles at frame grip + k of the lift (``starts.builders.lift_frames``: the grip
frame to the top, then held).
Which frame k, by ``phase`` (``PHASES``):

- ``"state"`` (default): the clip frame nearest the agent's current joint rotations (the AMP
  frame's joint features), ``lookahead`` frames on. A function of the state, so a Markov policy
  can represent it: this rule played as PD targets (lookahead 4) lifts the box ≥ 5 cm from 95 %
  of 64 grip starts without a fall (docs/benchmarks.md, sessions 15–17).
- ``"forward"``: the "state" rule, but a row whose hands hold the grip (``gripping``: the farther
  hand within the grip radius now, or the episode gripped so far) searches only the frames from
  the grip frame on. With a table from the reach-in (``start="reach"``) the "state" rule sends a
  crouched pose early in the lift back to the crouch's own frames (session 29: grip starts lifted
  18 % with it, 99 % with the lift's own table); this rule keeps both halves.
- ``"staged"``: "forward", and a row whose hands do not hold the grip searches only the frames up
  to the grip frame (the reach-in). Under "forward" a walk's end (crouched, arms forward, hands
  open) is nearest to the lift's top, so the prior taught the walk's end to hold an absent box up
  rather than reach for it (session 32: 0.28 m off the grip, the frame chosen was the table's
  last in most rows; ``benchmarks/walk_end_stance.py``).
- ``"time"``: frame ⌊t · speed⌋. Not a function of the state: at t = 0 the target is the start
  pose itself, so a deterministic policy that fits it stays there (measured: lifted 0 %).

PPO's own objective stays; the trainer weights this term by ``lift_prior_coeff`` (0: off). Sum
over dims and mean over rows, as the action-bounds loss.

The same table read backwards is a **put-down prior** (``LiftPrior.put_down``; the trainer's
``put_prior_coeff``): on the rows whose handle is within a radius of its place at the target
(``rows="near_target"``; ``near_target_rows`` reads it from the observation), the "state" phase
with a negative lookahead, the clip frame nearest the current pose ``L`` frames
back towards the grip frame. Played as PD targets from holding starts (a carry pose, the box
0.7 m up) with ``L`` = 2 it sets the box on the floor in 97 % of 64 worlds, 3 % falling, where
holding the start pose falls in 89 % (``benchmarks/lift_playback.py --start holding --speeds 0
--lookaheads -2``).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import partial
from typing import Any, Callable, Mapping, Optional

import torch

from coohoi_envs.config import START_TYPES, CarryConfig
from coohoi_envs.humanoid import action_map
from coohoi_envs.motions import library_of
from coohoi_envs.starts.builders import lift_frames, reach_frames
from coohoi_envs.terms.observations import AMP_JOINT_FEATURES, observation_layout
from coohoi_envs.terms.stage_metrics import STAGES

GRIP_CODE = START_TYPES.index("grip")
# starts that walk to the box, or begin where a recorded walk ended
WALK_CODES = (START_TYPES.index("default"), START_TYPES.index("walking"), START_TYPES.index("walk_end"))
# where the action table begins: "grip", the grip frame (the lift alone); "reach", the pick-up
# clip's first frame, standing at the box (the reach-in, crouch and squeeze, then the lift), for
# grip starts drawn along the reach-in (CarryConfig.grip_phase), where the lift table's nearest
# frame to a standing pose is the lift's top
TABLE_STARTS = ("grip", "reach")


@dataclass
class LiftPrior:
    """The clip's lift as an action table, and the rows of a batch it applies to."""

    table: torch.Tensor  # (F, 28) actions of clip frames grip (or the reach-in's first) … top
    speed: float  # clip frames per control step ("time" phase)
    steps: int  # episode steps from the start the prior covers
    features: Optional[torch.Tensor] = None  # (F, 52) the frames' AMP joint features ("state" phase)
    phase: str = "state"
    lookahead: int = 4  # frames past the nearest ("state" phase); negative: back towards the grip frame
    rows: str = "grip_start"  # which rows it applies to (ROWS)
    grip_index: int = 0  # the table's grip frame ("forward" phase: gripping rows search from it on)

    def __post_init__(self) -> None:
        if self.phase not in PHASES:
            raise ValueError(f"lift prior phase {self.phase!r}: choose one of {sorted(PHASES)}")
        if self.rows not in ROWS:
            raise ValueError(f"lift prior rows {self.rows!r}: choose one of {sorted(ROWS)}")
        if self.phase in ("state", "forward") and self.features is None:
            raise ValueError(f"the {self.phase!r} lift prior phase needs the clip frames' AMP joint features")
        if not 0 <= self.grip_index < self.table.shape[0]:
            raise ValueError(f"lift prior grip_index={self.grip_index} outside the table's {self.table.shape[0]} frames")

    @classmethod
    def from_env_kwargs(cls, env_kwargs: Mapping[str, Any], speed: float = 1.0, steps: int = 60,
                        device: Any = "cpu", phase: str = "state", lookahead: int = 4,
                        start: str = "grip", rows: str = "grip_start") -> "LiftPrior":
        """The prior of the motion set the env with ``env_kwargs`` starts its grip episodes from.
        ``start`` (TABLE_STARTS): where the table begins, the grip frame or the reach-in's first;
        ``rows`` (ROWS): which rows the prior covers."""
        if start not in TABLE_STARTS:
            raise ValueError(f"lift prior table start {start!r}: choose one of {TABLE_STARTS}")
        library = library_of(CarryConfig(**dict(env_kwargs)).motion_set)
        grip, top = lift_frames(library)
        first = reach_frames(library)[0] if start == "reach" else grip
        actions = action_map().actions(library.qpos[first: top + 1, 7:])  # qpos: free root, then the 28 hinges
        as_t = partial(torch.as_tensor, dtype=torch.float32, device=device)
        return cls(as_t(actions), float(speed), int(steps), as_t(library.frame_amp[first: top + 1, AMP_JOINT_FEATURES]),
                   phase, int(lookahead), rows, grip - first)

    @classmethod
    def put_down(cls, env_kwargs: Mapping[str, Any], lookback: int = 2, device: Any = "cpu") -> "LiftPrior":
        """The put-down prior: the lift read backwards ("state" phase, ``lookback`` frames towards the
        grip frame) on the rows near the target (``near_target_rows``), at any episode step."""
        lift = cls.from_env_kwargs(env_kwargs, device=device, phase="state", lookahead=-int(lookback))
        return cls(lift.table, lift.speed, 2**62, lift.features, "state", -int(lookback), "near_target", lift.grip_index)

    def targets(self, start_type: torch.Tensor, episode_step: torch.Tensor,
                amp_frame: Optional[torch.Tensor] = None,
                near: Optional[torch.Tensor] = None, gripping: Optional[torch.Tensor] = None,
                stages: Optional[torch.Tensor] = None) -> tuple[torch.Tensor, torch.Tensor]:
        """(actions (..., 28), mask (...) bool) for rows with these start codes, episode steps,
        current AMP frames (..., 105; the "state" and "forward" phases read them), near flags (the
        "near_target" rows: the handle over its target place, ``near_target_rows``; the
        "grip_or_near_stand" rows: the root at its stand point, ``near_stand_rows``), gripping flags (the hands at
        their grip points; the "forward" phase reads them) and stage flags (..., 6; the episode's SPEC
        §6 stages so far in ``STAGES`` order; the "grip_or_reached" rows read them)."""
        t = episode_step.round().long().clamp_min(0)
        mask = ROWS[self.rows](self, start_type, t, near, stages)
        return self.table[self.frames(t, amp_frame, gripping)], mask

    def frames(self, t: torch.Tensor, amp_frame: Optional[torch.Tensor] = None,
               gripping: Optional[torch.Tensor] = None) -> torch.Tensor:
        """(...,) long: the table frame each row targets (``phase``), within the table."""
        return PHASES[self.phase](self, t, amp_frame, gripping).clamp(0, self.table.shape[0] - 1)


Flags = Optional[torch.Tensor]


def _time_phase(prior: LiftPrior, t: torch.Tensor, amp_frame: Flags, gripping: Flags) -> torch.Tensor:
    return torch.floor(t.float() * prior.speed).long()


def _frame_distances(prior: LiftPrior, amp_frame: Flags) -> torch.Tensor:
    """(rows, F) joint-feature distances of each row's pose to the table's frames."""
    if amp_frame is None:
        raise ValueError(f"the {prior.phase!r} lift prior phase needs the rows' AMP frames")
    joints = amp_frame[..., AMP_JOINT_FEATURES]
    return torch.cdist(joints.reshape(-1, joints.shape[-1]), prior.features)


def _state_phase(prior: LiftPrior, t: torch.Tensor, amp_frame: Flags, gripping: Flags) -> torch.Tensor:
    return _frame_distances(prior, amp_frame).argmin(-1).reshape(t.shape) + prior.lookahead


def _nearest_by_grip(prior: LiftPrior, t: torch.Tensor, amp_frame: Flags, gripping: Flags,
                     open_hands_reach: bool) -> torch.Tensor:
    """The nearest frame + lookahead; gripping rows search from the grip frame on and, with
    ``open_hands_reach``, the other rows only up to it."""
    if gripping is None:
        raise ValueError(f"the {prior.phase!r} lift prior phase needs the rows' gripping flags")
    d = _frame_distances(prior, amp_frame)
    index = torch.arange(d.shape[-1], device=d.device)
    held = gripping.reshape(-1, 1).bool()
    d = d.masked_fill(held & (index < prior.grip_index), float("inf"))
    if open_hands_reach:
        d = d.masked_fill(~held & (index > prior.grip_index), float("inf"))
    return d.argmin(-1).reshape(t.shape) + prior.lookahead


def _forward_phase(prior: LiftPrior, t: torch.Tensor, amp_frame: Flags, gripping: Flags) -> torch.Tensor:
    return _nearest_by_grip(prior, t, amp_frame, gripping, open_hands_reach=False)


def _staged_phase(prior: LiftPrior, t: torch.Tensor, amp_frame: Flags, gripping: Flags) -> torch.Tensor:
    return _nearest_by_grip(prior, t, amp_frame, gripping, open_hands_reach=True)


# how a row picks its clip frame: name → (prior, episode steps, AMP frames, gripping flags) → frame indices
PHASES: dict[str, Callable[[LiftPrior, torch.Tensor, Flags, Flags], torch.Tensor]] = {
    "time": _time_phase, "state": _state_phase, "forward": _forward_phase, "staged": _staged_phase}


def _grip_start_rows(prior: LiftPrior, start_type: torch.Tensor, t: torch.Tensor, near: Flags,
                     stages: Flags) -> torch.Tensor:
    return (start_type.round().long() == GRIP_CODE) & (t < prior.steps)


def _near_target_rows(prior: LiftPrior, start_type: torch.Tensor, t: torch.Tensor, near: Flags,
                      stages: Flags) -> torch.Tensor:
    if near is None:
        raise ValueError("the 'near_target' prior rows need the rows' near flags")
    return near.bool() & (t < prior.steps)


def unlifted_walks(start_type: torch.Tensor, stages: torch.Tensor, codes: tuple[int, ...] = WALK_CODES) -> torch.Tensor:
    """(...,) bool: rows whose start is one of ``codes`` (the walks by default) and whose lift has not held."""
    code = start_type.round().long()
    return torch.isin(code, torch.tensor(codes, device=code.device)) & ~stages[..., STAGES.index("lifted")].bool()


def _grip_or_reached_rows(prior: LiftPrior, start_type: torch.Tensor, t: torch.Tensor, near: Flags,
                          stages: Flags) -> torch.Tensor:
    # also a walk's end: default, walking and walk_end starts from reaching the stand point (where the
    # pick-up clip's first frame stands, the reach-in table's start) until the lift holds
    if stages is None:
        raise ValueError("the 'grip_or_reached' prior rows need the rows' stage flags")
    at_box = unlifted_walks(start_type, stages) & stages[..., STAGES.index("reached")].bool()
    return _grip_start_rows(prior, start_type, t, near, stages) | at_box


def _grip_or_at_box_rows(prior: LiftPrior, start_type: torch.Tensor, t: torch.Tensor, near: Flags,
                         stages: Flags) -> torch.Tensor:
    # "grip_or_reached", and walk_end starts from their first step: they begin where a walk reached its
    # stand point, but SPEC's "reached" wants 0.5 s still there, which 64 % of them never count
    # (session 33, R32Lp's training), so under "grip_or_reached" most walk-end steps got no prior
    rows = _grip_or_reached_rows(prior, start_type, t, near, stages)
    return rows | unlifted_walks(start_type, stages, (START_TYPES.index("walk_end"),))


def _grip_or_near_stand_rows(prior: LiftPrior, start_type: torch.Tensor, t: torch.Tensor, near: Flags,
                             stages: Flags) -> torch.Tensor:
    # "grip_or_at_box", and walks whose root is near its stand point (``near``: near_stand_rows) until the
    # lift holds: the approach's last stretch, so the walk arrives in the reach-in's stance (session 33:
    # walk ends grip 0 % even in the clip's joint angles, while the clip's upright first frame grips 56 %)
    if near is None:
        raise ValueError("the 'grip_or_near_stand' prior rows need the rows' near-stand-point flags")
    rows = _grip_or_at_box_rows(prior, start_type, t, near, stages)
    return rows | (unlifted_walks(start_type, stages) & near.bool())


# which rows a prior covers: name → (prior, start codes, episode steps, near flags, stage flags) → mask
ROWS: dict[str, Callable[[LiftPrior, torch.Tensor, torch.Tensor, Flags, Flags], torch.Tensor]] = {
    "grip_start": _grip_start_rows, "near_target": _near_target_rows, "grip_or_reached": _grip_or_reached_rows,
    "grip_or_at_box": _grip_or_at_box_rows, "grip_or_near_stand": _grip_or_near_stand_rows}
# the rows whose ``near`` flags say the root is at its stand point (near_stand_rows), not the handle at its target
NEAR_STAND_ROWS = ("grip_or_near_stand",)
# the rows a lift prior may cover (the trainer's lift_prior_rows); "near_target" is the put-down prior's
LIFT_ROWS = tuple(r for r in ROWS if r != "near_target")


def near_target_rows(obs: torch.Tensor, radius: float, observe_mass: bool = False) -> torch.Tensor:
    """(...,) bool: the observation's handle (its held point) within ``radius`` (m, xy) of where it
    is at the target pose: ``handle_pos`` against ``target_pos``, both in the heading frame. With
    the object at its target orientation this is the object's own xy distance to its target."""
    layout = observation_layout(observe_mass)
    d = obs[..., layout["handle_pos"]][..., :2] - obs[..., layout["target_pos"]][..., :2]
    return d.square().sum(-1) <= radius * radius


def near_stand_rows(obs: torch.Tensor, radius: float, observe_mass: bool = False) -> torch.Tensor:
    """(...,) bool: the observation's stand point (``stand_point``, heading frame, from the root)
    within ``radius`` (m, xy) of the root."""
    d = obs[..., observation_layout(observe_mass)["stand_point"]][..., :2]
    return d.square().sum(-1) <= radius * radius


def lift_prior_loss(loc: torch.Tensor, target: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """Σ over the last dim of (loc − target)², mean over the rows where ``mask`` holds (0 if none)."""
    m = mask.to(loc.dtype)
    per_row = (loc - target).square().sum(-1)
    return (per_row * m).sum() / m.sum().clamp_min(1.0)


__all__ = ["GRIP_CODE", "LIFT_ROWS", "NEAR_STAND_ROWS", "PHASES", "ROWS", "TABLE_STARTS", "LiftPrior", "lift_prior_loss",
           "near_stand_rows", "near_target_rows", "unlifted_walks"]

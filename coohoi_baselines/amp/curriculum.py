"""A start-mix curriculum (approach → lift → carry) driven by measured stage metrics.

The carry task is learnt backwards: from *holding* starts (box in the hands) the policy first
learns to carry and put down, from *stand-point* starts to grip and lift, from *default* starts
to walk to the box. The share of each start type moves with what the policy can do, measured
per start type by the env's stage metrics (SPEC §6) and smoothed over iterations:

    p_carry = clip(success from holding starts / carry_success, 0, 1)
    p_lift  = clip(lifted from stand-point starts / lift_rate, 0, 1)
    mix     = (1 − p_carry) · mix_start + p_carry · ((1 − p_lift) · mix_carried + p_lift · mix_lifted)

so the mix slides continuously from mostly holding / stand-point starts towards mostly
default starts, and every start type keeps the share its mixes give it (nothing is forgotten).

Inside the holding starts a carry curriculum widens the carry: their target starts at
``target_scale_start`` of its drawn distance from the box (a put-down close to where the box is
held) and moves out by ``target_scale_step`` each time the smoothed success from holding starts
reaches ``widen_success`` after at least ``widen_min_episodes`` holding episodes at the current
distance; that success is then measured afresh at the new distance. Success at a
fraction of the distance counts as that fraction of the carry competence in the mix above.

Inside the default starts an approach curriculum does the same for the walk: the agent starts at
``approach_scale_start`` of its drawn distance beyond the spawn clearance (a step or two from the
stand point) and moves out by ``approach_scale_step`` each time the smoothed share of default
starts that end up at the stand point ("approached": SPEC's "reached" without its stillness
condition, which exploration noise defeats) reaches ``widen_reached`` after
``widen_min_episodes`` default episodes there.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping, Optional

from coohoi_envs.config import START_TYPES

# every start type but reference; grip, lift, walking, put_down, walk_end: none unless a mix asks
START_KINDS = tuple(t for t in START_TYPES if t != "reference")


def _check_mix(name: str, mix: Mapping[str, float]) -> dict[str, float]:
    unknown = sorted(set(mix) - set(START_KINDS))
    if unknown:
        raise ValueError(f"{name}: unknown start type(s) {unknown}; choose from {START_KINDS}")
    out = {k: float(mix.get(k, 0.0)) for k in START_KINDS}
    if any(not math.isfinite(v) or v < 0 for v in out.values()) or sum(out.values()) <= 0:
        raise ValueError(f"{name}={dict(mix)!r}: probabilities must be finite, >= 0 and not all 0")
    total = sum(out.values())
    return {k: v / total for k, v in out.items()}


@dataclass
class CurriculumConfig:
    """Mixes at the curriculum's three corners and the competences that move between them."""

    enabled: bool = False
    mix_start: dict = field(default_factory=lambda: {"holding": 0.45, "stand_point": 0.45, "default": 0.10})
    mix_carried: dict = field(default_factory=lambda: {"holding": 0.25, "stand_point": 0.50, "default": 0.25})
    mix_lifted: dict = field(default_factory=lambda: {"holding": 0.15, "stand_point": 0.30, "default": 0.55})
    carry_success: float = 0.5  # success rate from holding starts at which carrying counts as learnt
    lift_rate: float = 0.5  # lifted rate from stand-point starts at which lifting counts as learnt
    smoothing: float = 0.8  # exponential smoothing of the per-iteration rates (0 = last iteration only)
    min_episodes: int = 8  # episodes pooled (over iterations) into each fold of a smoothed rate
    target_scale_start: float = 0.2  # holding starts' first target distance, a fraction of the drawn one
    target_scale_step: float = 0.2  # how far it moves out once carrying at the current distance is learnt
    # smoothed holding-start success at which the target moves out. Session 6 widened at
    # carry_success (0.5): success plateaued at 0.2–0.25 and the distance never moved
    widen_success: float = 0.2
    # holding episodes that must end at the current distance before it may move: the first
    # iterations' ended episodes are the short ones, and a policy that drops the box right ahead
    # "succeeds" at 0.2 of the distance (session 7: the target moved out at iteration 10 on them)
    widen_min_episodes: int = 1000
    # the approach curriculum (default starts; 1.0: the drawn distance from the start). Session 7's
    # default starts never walked: the nearest began 0.35 m beyond the "reached" radius
    approach_scale_start: float = 1.0
    approach_scale_step: float = 0.2
    widen_reached: float = 0.5  # smoothed "approached" rate from default starts at which the walk widens

    def __post_init__(self) -> None:
        for name in ("mix_start", "mix_carried", "mix_lifted"):
            setattr(self, name, _check_mix(name, getattr(self, name)))
        for name in ("carry_success", "lift_rate", "widen_success", "widen_reached"):
            v = getattr(self, name)
            if not 0 < v <= 1:
                raise ValueError(f"curriculum.{name} must be in (0, 1], got {v!r}")
        if not 0 < self.target_scale_start <= 1:
            raise ValueError(f"curriculum.target_scale_start must be in (0, 1], got {self.target_scale_start!r}")
        for name in ("target_scale_step", "approach_scale_start", "approach_scale_step"):
            v = getattr(self, name)
            if not 0 < v <= 1:
                raise ValueError(f"curriculum.{name} must be in (0, 1], got {v!r}")
        if not isinstance(self.widen_min_episodes, int) or self.widen_min_episodes < 0:
            raise ValueError(f"curriculum.widen_min_episodes must be an int >= 0, got {self.widen_min_episodes!r}")
        if not 0 <= self.smoothing < 1:
            raise ValueError(f"curriculum.smoothing must be in [0, 1), got {self.smoothing!r}")


def _smooth(cfg: CurriculumConfig, rate: float, pooled: float) -> float:
    """The exponentially smoothed ``rate`` with a pool's rate folded in."""
    return cfg.smoothing * rate + (1 - cfg.smoothing) * pooled


def _widen(cfg: CurriculumConfig, rate: float, scale: float, episodes: int, pooled: Optional[float], count: int,
           threshold: float, step: float) -> tuple[float, float, int]:
    """One iteration of a widening distance: the smoothed ``rate`` folds in ``pooled`` (a pool's
    rate, None while the pool fills); ``scale`` moves out by ``step`` once the rate reaches
    ``threshold`` after ``widen_min_episodes`` episodes at it, and the rate is then measured afresh."""
    episodes += count
    if pooled is not None:
        rate = _smooth(cfg, rate, pooled)
        if rate >= threshold and scale < 1.0 and episodes >= cfg.widen_min_episodes:
            return 0.0, min(1.0, scale + step), 0
    return rate, scale, episodes


_POOLS = ("carry", "lift", "reach")


class StartCurriculum:
    """Smoothed competences and the start mix they imply; plain data in ``state_dict``."""

    def __init__(self, cfg: CurriculumConfig) -> None:
        self.cfg = cfg
        self.carry = 0.0  # smoothed success rate from holding starts, at the current target scale
        self.lift = 0.0  # smoothed lifted rate from stand-point starts
        self.target_scale = cfg.target_scale_start  # holding starts' target distance, fraction of the drawn one
        self.episodes_at_scale = 0  # holding episodes ended since the target scale last moved
        self.reach = 0.0  # smoothed "approached" rate from default starts, at the current approach scale
        self.approach_scale = cfg.approach_scale_start  # default starts' distance, fraction of the drawn one
        self.episodes_at_approach = 0  # default episodes ended since the approach scale last moved
        # [successes, episodes] not yet folded in, per competence: an iteration ends a few long
        # episodes of each start type, so rates are pooled over iterations until min_episodes
        # have ended (taking only iterations with min_episodes ended counted the short, failed
        # ones; session 8's default starts, ≈ 2 a 300-step iteration, never reached 8)
        self.pending = {k: [0.0, 0] for k in _POOLS}

    def _pool(self, name: str, value: float, count: int) -> Optional[float]:
        """Add ``count`` ended episodes at rate ``value`` to pool ``name``; its rate once it holds
        ``min_episodes`` (the pool then starts again), else None."""
        if count <= 0 or value != value:
            return None
        pool = self.pending[name]
        pool[0] += float(value) * count
        pool[1] += count
        if pool[1] < self.cfg.min_episodes:
            return None
        rate = pool[0] / pool[1]
        self.pending[name] = [0.0, 0]
        return rate

    def update(self, rates: Mapping[str, Mapping[str, float]], counts: Mapping[str, int]) -> dict[str, float]:
        """Fold one iteration's per-start-type stage rates (fractions in [0, 1]) and ended-episode
        counts in; return the start mix for the next iteration."""
        c = self.cfg
        n = {k: int(counts.get(k, 0)) for k in ("holding", "stand_point", "default")}
        self.carry, self.target_scale, self.episodes_at_scale = _widen(
            c, self.carry, self.target_scale, self.episodes_at_scale,
            self._pool("carry", rates["holding"]["success"], n["holding"]), n["holding"],
            c.widen_success, c.target_scale_step)
        lift = self._pool("lift", rates["stand_point"]["lifted"], n["stand_point"])
        if lift is not None:
            self.lift = _smooth(c, self.lift, lift)
        self.reach, self.approach_scale, self.episodes_at_approach = _widen(
            c, self.reach, self.approach_scale, self.episodes_at_approach,
            self._pool("reach", rates["default"].get("approached", 0.0), n["default"]), n["default"],
            c.widen_reached, c.approach_scale_step)
        return self.mix()

    def mix(self, carry: Optional[float] = None, lift: Optional[float] = None) -> dict[str, float]:
        """The mix for competences ``carry`` / ``lift`` (default: the smoothed ones; ``carry`` is
        success at the full target distance, the smoothed one counts at its target scale)."""
        c = self.cfg
        carry = self.carry * self.target_scale if carry is None else carry
        p_carry = min(1.0, max(0.0, carry / c.carry_success))
        p_lift = min(1.0, max(0.0, (self.lift if lift is None else lift) / c.lift_rate))
        return {k: (1 - p_carry) * c.mix_start[k]
                + p_carry * ((1 - p_lift) * c.mix_carried[k] + p_lift * c.mix_lifted[k]) for k in START_KINDS}

    def restart_changed(self, before: Mapping[str, Any]) -> None:
        """After ``load_state_dict``: restart the holding-target and approach distances at this
        config's ``target_scale_start`` / ``approach_scale_start`` where ``before`` (the stored
        run's curriculum config) had another, their competence measured afresh."""
        c = self.cfg
        if "target_scale_start" in before and float(before["target_scale_start"]) != c.target_scale_start:
            self.carry, self.target_scale, self.episodes_at_scale = 0.0, c.target_scale_start, 0
            self.pending["carry"] = [0.0, 0]
        if "approach_scale_start" in before and float(before["approach_scale_start"]) != c.approach_scale_start:
            self.reach, self.approach_scale, self.episodes_at_approach = 0.0, c.approach_scale_start, 0
            self.pending["reach"] = [0.0, 0]

    def state_dict(self) -> dict[str, float]:
        return {"carry": self.carry, "lift": self.lift, "target_scale": self.target_scale,
                "episodes_at_scale": self.episodes_at_scale, "reach": self.reach,
                "approach_scale": self.approach_scale, "episodes_at_approach": self.episodes_at_approach,
                "pending": {k: list(v) for k, v in self.pending.items()}}

    def load_state_dict(self, state: Mapping[str, float]) -> None:
        self.carry, self.lift = float(state["carry"]), float(state["lift"])
        # a run stored before the carry curriculum trained at the drawn distance
        self.target_scale = float(state.get("target_scale", 1.0))
        # a run stored before the episode count: its distance had been trained on
        self.episodes_at_scale = int(state.get("episodes_at_scale", self.cfg.widen_min_episodes))
        # a run stored before the approach curriculum walked the drawn distance
        self.reach = float(state.get("reach", 0.0))
        self.approach_scale = float(state.get("approach_scale", 1.0))
        self.episodes_at_approach = int(state.get("episodes_at_approach", self.cfg.widen_min_episodes))
        pending = state.get("pending", {})  # a run stored before pooling had nothing pending
        self.pending = {k: [float(pending[k][0]), int(pending[k][1])] if k in pending else [0.0, 0] for k in _POOLS}


__all__ = ["CurriculumConfig", "START_KINDS", "StartCurriculum"]

"""Deterministic evaluation during training, keeping the best checkpoint.

A carry policy's success moves a lot between checkpoints minutes apart (0–37 % from holding
starts across ten snapshots of one run, docs/benchmarks.md, session 26), so the last checkpoint
is a poor pick. Every ``eval_every`` iterations the trainer scores its actor's mean on the same
episodes (fixed seed: common random numbers, so two scores differ by the policy, not the draw),
on SPEC's env (the training-only aids off, as ``coohoi evaluate`` scores it), from one start
type or several (``eval_start="default+grip+holding"``), and keeps the checkpoint with the best
score as ``best.pt``.

Several start types: a best.pt picked on one start type gave back the others (session 29: the
pick on default starts lost the lift from grip starts, 99 → 18 %; the pick on grip starts lost
holding success, 73 → 42 %). Each start type plays ``eval_episodes`` episodes; the scores are
keyed ``start:stage`` and the rank names them so (``default:reached,grip:lifted,-default:fell``);
``eval_score="sum"`` ranks by the signed sum of the entries instead of their order.
"""

from __future__ import annotations

import math
from typing import Any, Callable, Optional, Sequence

import torch

from coohoi_envs.config import evaluation_kwargs, start_types_of
from coohoi_envs.terms.stage_metrics import STAGES

from .envs import make_env
from .evaluation import MAX_EVAL_WORLDS, run_episodes, summarise

BEST_NAME = "best.pt"


DEFAULT_RANK = ("success", "-fell")
# the settings a stored best score was measured under: a resumed run whose settings differ
# scores afresh (a grip-start score cannot beat or lose to a holding-start one)
EVAL_SETTINGS = ("eval_start", "eval_episodes", "eval_max_episode_steps", "eval_seed", "eval_rank", "eval_score")
# what a checkpoint saved before a setting existed was scored under
SETTING_DEFAULTS = {"eval_rank": list(DEFAULT_RANK), "eval_score": "order"}


def eval_starts(start: str) -> tuple[str, ...]:
    """The start types an ``eval_start`` names: one, or several joined by ``+``."""
    return start_types_of(start, "eval_start")


def stage_of(entry: str) -> str:
    """The metric key an ``eval_rank`` entry names (``-fell`` → ``fell``, ``-grip:fell`` → ``grip:fell``)."""
    return entry[1:] if entry.startswith("-") else entry


def check_rank(rank: Sequence[str], starts: Sequence[str] = ()) -> tuple[str, ...]:
    """``rank`` as a tuple of stage names (SPEC §6), each optionally prefixed ``-`` (fewer is better);
    with several evaluation ``starts``, each named ``start:stage``."""
    if isinstance(rank, str):
        rank = [r for r in rank.split(",") if r]
    rank = tuple(str(r).strip() for r in rank)
    several = len(starts) > 1

    def ok(entry: str) -> bool:
        start, _, stage = stage_of(entry).rpartition(":")
        return stage in STAGES and ((start in starts) if several else not start)

    bad = [r for r in rank if not ok(r)]
    if not rank or bad:
        form = (f"start:stage with a start of {tuple(starts)}, e.g. {starts[0]}:reached,-{starts[0]}:fell" if several
                else "a stage, e.g. success,lifted,-fell")
        raise ValueError(f"eval_rank={list(rank)!r}: each entry must be {form} (stages {STAGES}), optionally "
                         "prefixed '-' (fewer is better)")
    return rank


def _order(values: tuple[float, ...]) -> tuple[float, ...]:
    return values


def _sum(values: tuple[float, ...]) -> tuple[float, ...]:
    return (sum(values),)


# how the signed rank entries make a score that compares as a tuple: name → entries → score
SCORES: dict[str, Callable[[tuple[float, ...]], tuple[float, ...]]] = {"order": _order, "sum": _sum}


def eval_score(metrics: dict[str, float], rank: Sequence[str] = DEFAULT_RANK, how: str = "order") -> tuple[float, ...]:
    """What "best" means: the stages of ``rank`` (``-name``: fewer is better) compared in order, or
    (``how="sum"``) their signed sum. The default: the higher success rate; between equal ones,
    the fewer falls."""
    if how not in SCORES:
        raise ValueError(f"eval_score={how!r}: choose one of {sorted(SCORES)}")
    return SCORES[how](tuple(-metrics[stage_of(r)] if r.startswith("-") else metrics[r] for r in rank))


def is_better(new: dict[str, float], best: Optional[dict[str, float]], rank: Sequence[str] = DEFAULT_RANK,
              how: str = "order") -> bool:
    """Whether ``new`` beats ``best`` (``None``: nothing kept yet) under ``rank`` scored ``how``."""
    if best is None:
        return True
    return eval_score(new, rank, how) > eval_score(best, rank, how)


class PeriodicEvaluator:
    """Stage metrics (SPEC §6, % of episodes) of an actor on a fixed set of episodes.

    ``episodes`` episodes from each of ``start``'s start types (``eval_starts``), ``max_episode_steps``
    control steps each, seed ``seed``, on ``env_id`` with ``env_kwargs`` as evaluation poses them
    (``max_episode_steps`` None: the config's length). The envs are built once; ``env`` is the
    first start type's (for reference controllers). Keys: ``stage`` for one start type,
    ``start:stage`` for several.
    """

    def __init__(self, env_id: str, env_kwargs: dict, start: str, episodes: int, max_episode_steps: Optional[int],
                 seed: int, device: Any = "cpu") -> None:
        self.starts = eval_starts(start)
        self.envs = {}
        for s in self.starts:
            kwargs = dict(evaluation_kwargs(env_kwargs), init="default", start_mix={s: 1.0})
            if max_episode_steps is not None:  # None: the config's own length
                kwargs["max_episode_steps"] = max_episode_steps
            self.envs[s] = make_env(env_id, min(episodes, MAX_EVAL_WORLDS), 1, device, None, **kwargs)
        self.env = self.envs[self.starts[0]]
        self.episodes, self.seed, self.start = episodes, seed, start

    def __call__(self, actor: Callable) -> dict[str, float]:
        out: dict[str, float] = {}
        for start, env in self.envs.items():
            # run_episodes seeds torch's generator: the training run's draws must not restart after it
            with torch.random.fork_rng(devices=[]):
                s = summarise([run_episodes(env, actor, self.episodes, seed=self.seed)])
            prefix = f"{start}:" if len(self.starts) > 1 else ""
            # plain floats: the scores go into checkpoints, which weights_only loading reads
            out.update({prefix + name: float(s["success_rate"] if name == "success" else s[f"stage_{name}"])
                        for name in STAGES})
        if not all(math.isfinite(v) for v in out.values()):
            raise RuntimeError(f"periodic evaluation produced a non-finite metric: {out}")
        return out

    def close(self) -> None:
        for env in self.envs.values():
            env.close()


__all__ = ["BEST_NAME", "DEFAULT_RANK", "EVAL_SETTINGS", "SCORES", "SETTING_DEFAULTS", "PeriodicEvaluator", "check_rank",
           "eval_score", "eval_starts", "is_better", "stage_of"]

"""Deterministic evaluation during training, keeping the best checkpoint.

A carry policy's success moves a lot between checkpoints minutes apart (0–37 % from holding
starts across ten snapshots of one run, docs/benchmarks.md, session 26), so the last checkpoint
is a poor pick. Every ``eval_every`` iterations the trainer scores its actor's mean on the same
episodes (fixed seed: common random numbers, so two scores differ by the policy, not the draw),
on SPEC's env (the training-only aids off, as ``coohoi evaluate`` scores it), from one start
type, and keeps the checkpoint with the best score as ``best.pt``.
"""

from __future__ import annotations

import math
from typing import Any, Callable, Optional, Sequence

import torch

from coohoi_envs.config import evaluation_kwargs
from coohoi_envs.terms.stage_metrics import STAGES

from .envs import make_env
from .evaluation import MAX_EVAL_WORLDS, run_episodes, summarise

BEST_NAME = "best.pt"


DEFAULT_RANK = ("success", "-fell")
# the settings a stored best score was measured under: a resumed run whose settings differ
# scores afresh (a grip-start score cannot beat or lose to a holding-start one)
EVAL_SETTINGS = ("eval_start", "eval_episodes", "eval_max_episode_steps", "eval_seed", "eval_rank")


def stage_of(entry: str) -> str:
    """The stage an ``eval_rank`` entry names (``-fell`` → ``fell``)."""
    return entry[1:] if entry.startswith("-") else entry


def check_rank(rank: Sequence[str]) -> tuple[str, ...]:
    """``rank`` as a tuple of stage names (SPEC §6), each optionally prefixed ``-`` (fewer is better)."""
    if isinstance(rank, str):
        rank = [r for r in rank.split(",") if r]
    rank = tuple(str(r).strip() for r in rank)
    bad = [r for r in rank if stage_of(r) not in STAGES]
    if not rank or bad:
        raise ValueError(f"eval_rank={list(rank)!r}: each entry must be a stage of {STAGES}, optionally "
                         "prefixed '-' (fewer is better), e.g. success,lifted,-fell")
    return rank


def eval_score(metrics: dict[str, float], rank: Sequence[str] = DEFAULT_RANK) -> tuple[float, ...]:
    """What "best" means: the stages of ``rank`` compared in order (``-name``: fewer is better). The
    default: the higher success rate; between equal ones, the fewer falls."""
    return tuple(-metrics[stage_of(r)] if r.startswith("-") else metrics[r] for r in rank)


def is_better(new: dict[str, float], best: Optional[dict[str, float]], rank: Sequence[str] = DEFAULT_RANK) -> bool:
    """Whether ``new`` beats ``best`` (``None``: nothing kept yet) under ``rank``."""
    if best is None:
        return True
    return eval_score(new, rank) > eval_score(best, rank)


class PeriodicEvaluator:
    """Stage metrics (SPEC §6, % of episodes) of an actor on a fixed set of episodes.

    ``episodes`` episodes from ``start`` starts, ``max_episode_steps`` control steps each, seed
    ``seed``, on ``env_id`` with ``env_kwargs`` as evaluation poses them (``max_episode_steps`` None:
    the config's length). The env is built once; ``env`` is it (for reference controllers).
    """

    def __init__(self, env_id: str, env_kwargs: dict, start: str, episodes: int, max_episode_steps: Optional[int],
                 seed: int, device: Any = "cpu") -> None:
        kwargs = dict(evaluation_kwargs(env_kwargs), init="default", start_mix={start: 1.0})
        if max_episode_steps is not None:  # None: the config's own length
            kwargs["max_episode_steps"] = max_episode_steps
        self.env = make_env(env_id, min(episodes, MAX_EVAL_WORLDS), 1, device, None, **kwargs)
        self.episodes, self.seed, self.start = episodes, seed, start

    def __call__(self, actor: Callable) -> dict[str, float]:
        # run_episodes seeds torch's generator: the training run's draws must not restart after it
        with torch.random.fork_rng(devices=[]):
            s = summarise([run_episodes(self.env, actor, self.episodes, seed=self.seed)])
        # plain floats: the scores go into checkpoints, which weights_only loading reads
        out = {name: float(s["success_rate"] if name == "success" else s[f"stage_{name}"]) for name in STAGES}
        if not all(math.isfinite(v) for v in out.values()):
            raise RuntimeError(f"periodic evaluation produced a non-finite metric: {out}")
        return out

    def close(self) -> None:
        self.env.close()


__all__ = ["BEST_NAME", "DEFAULT_RANK", "EVAL_SETTINGS", "PeriodicEvaluator", "check_rank", "eval_score", "is_better", "stage_of"]

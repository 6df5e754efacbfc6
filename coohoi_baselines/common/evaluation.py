"""Batched evaluation in the paper's table format (SPEC §6) and optional video.

Each of ``episodes`` episodes per seed is assigned to one of ``min(episodes, 256)`` worlds up
front (a world runs its quota, then its further episodes are ignored), so short (failed)
episodes are not over-represented. Success: |x_obj − x*| < 0.2 m at the episode's end;
precision: mean of that distance in cm over successful episodes. Actions are deterministic
(the distribution's mean). A world reset by a physics fault counts as a failed episode.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Optional, Sequence

import numpy as np
import torch
from torchrl.envs.utils import ExplorationType, set_exploration_type

from .collect import GROUP

COLUMNS = ("Agent Number", "Method", "Weight (kg)", "Distance (m)", "Obs. noise", "Success Rate (%)", "Precision (cm)")
PHYSICS_REASON = 3
MAX_EVAL_WORLDS = 256


@dataclass
class EpisodeStats:
    """Per-episode outcomes of one seed."""

    success: np.ndarray  # (E,) bool
    distance: np.ndarray  # (E,) m at the end
    reason: np.ndarray  # (E,) int termination code (0 truncation/timeout, 1 fall, 2 kick, 3 physics)


@torch.no_grad()
def run_episodes(env: Any, actor: Callable, episodes: int, seed: int,
                 frame_hook: Optional[Callable[[], None]] = None) -> EpisodeStats:
    """Run ``episodes`` complete episodes on ``env`` (batch size B) with deterministic actions."""
    B = env.batch_size[0]
    quota = np.full(B, episodes // B)
    quota[: episodes % B] += 1
    env.set_seed(seed)
    torch.manual_seed(seed)
    td = env.reset()
    got: list[list[tuple[bool, float, int]]] = [[] for _ in range(B)]
    with set_exploration_type(ExplorationType.DETERMINISTIC):
        while any(len(g) < q for g, q in zip(got, quota)):
            td = actor(td)
            td, nxt = env.step_and_maybe_reset(td)
            if frame_hook is not None:
                frame_hook()
            done = td.get(("next", "done")).reshape(B).cpu().numpy()
            if done.any():
                info = td.get(("next", GROUP, "info"))
                succ = info.get("success")[:, 0].cpu().numpy() > 0
                dist = info.get("distance_to_target")[:, 0].cpu().numpy()
                reason = info.get("termination_reason")[:, 0].cpu().numpy().astype(int)
                for w in np.flatnonzero(done):
                    if len(got[w]) < quota[w]:
                        phys = reason[w] == PHYSICS_REASON
                        got[w].append((bool(succ[w]) and not phys, float(dist[w]), int(reason[w])))
            td = nxt
    flat = [e for g in got for e in g]
    return EpisodeStats(np.array([e[0] for e in flat]), np.array([e[1] for e in flat]), np.array([e[2] for e in flat]))


def summarise(stats: Sequence[EpisodeStats]) -> dict[str, float]:
    """Success rate (%) and precision (cm) over all seeds, with the spread across seeds."""
    succ = np.concatenate([s.success for s in stats])
    dist = np.concatenate([s.distance for s in stats])
    per_seed = [100.0 * s.success.mean() for s in stats]
    prec = 100.0 * dist[succ].mean() if succ.any() else math.nan
    return {"episodes": int(succ.size), "success_rate": 100.0 * succ.mean(), "success_rate_std": float(np.std(per_seed)),
            "precision_cm": float(prec), "fall_rate": 100.0 * float(np.mean(np.concatenate([s.reason for s in stats]) == 1))}


def fmt_range(r: Sequence[float]) -> str:
    lo, hi = (float(x) for x in r)
    g = lambda v: f"{v:g}"  # noqa: E731
    return g(lo) if lo == hi else f"[{g(lo)},{g(hi)}]"


def table_row(num_agents: int, method: str, mass: Sequence[float], distance: Sequence[float], noise: float,
              summary: dict[str, float]) -> dict[str, str]:
    agents = {1: "Single Agent", 2: "Two Agent", 4: "Four Agent"}.get(num_agents, f"{num_agents} Agents")
    prec = summary["precision_cm"]
    return {"Agent Number": agents, "Method": method, "Weight (kg)": fmt_range(mass),
            "Distance (m)": fmt_range(distance), "Obs. noise": f"{noise:g}",
            "Success Rate (%)": f"{summary['success_rate']:.2f}",
            "Precision (cm)": "NAN" if math.isnan(prec) else f"{prec:.2f}"}


def markdown_table(rows: Sequence[dict[str, str]]) -> str:
    lines = ["| " + " | ".join(COLUMNS) + " |", "|" + "---|" * len(COLUMNS)]
    lines += ["| " + " | ".join(r[c] for c in COLUMNS) + " |" for r in rows]
    return "\n".join(lines)


def write_tables(rows: Sequence[dict[str, str]], stem: Path) -> tuple[Path, Path]:
    """``stem.csv`` and ``stem.md``."""
    stem.parent.mkdir(parents=True, exist_ok=True)
    csv_path, md_path = stem.with_suffix(".csv"), stem.with_suffix(".md")
    with open(csv_path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(COLUMNS))
        w.writeheader()
        w.writerows(rows)
    md_path.write_text(markdown_table(rows) + "\n")
    return csv_path, md_path

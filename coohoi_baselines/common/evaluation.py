"""Batched evaluation in the paper's table format (SPEC §6) and optional video.

Each of ``episodes`` episodes per seed is assigned to one of ``min(episodes, 256)`` worlds up
front (a world runs its quota, then its further episodes are ignored), so short (failed)
episodes are not over-represented. Success: |x_obj − x*| < 0.2 m at the episode's end;
precision: mean of that distance in cm over successful episodes. Actions are deterministic
(the distribution's mean). A world reset by a physics fault counts as a failed episode.

Beside the paper's columns, each row has the stage metrics of SPEC §6 (``coohoi_envs.
stage_metrics``: fell, reached, gripped, lifted, halfway, in % of episodes; success is the SR
column), one row over all episodes ("Start" = all) and, where episodes started in more than one
way, one per start type. Two reference controllers run on the same seeds (``REFERENCE_CONTROLLERS``:
uniform random actions, and PD targets held at each episode's initial joint angles), so a learnt
number sits next to what nothing learnt scores.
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

from coohoi_envs.config import START_TYPES
from coohoi_envs.humanoid import action_map
from coohoi_envs.terms.stage_metrics import INFO_KEYS as STAGE_KEYS
from coohoi_envs.terms.stage_metrics import STAGES

from .collect import GROUP

PAPER_COLUMNS = ("Agent Number", "Method", "Weight (kg)", "Distance (m)", "Obs. noise", "Success Rate (%)",
                 "Precision (cm)")
STAGE_COLUMNS = tuple(f"{s.capitalize()} (%)" for s in STAGES if s != "success")  # success: the SR column
COLUMNS = PAPER_COLUMNS + ("Start",) + STAGE_COLUMNS
PHYSICS_REASON = 3
MAX_EVAL_WORLDS = 256


@dataclass
class EpisodeStats:
    """Per-episode outcomes of one seed."""

    success: np.ndarray  # (E,) bool
    distance: np.ndarray  # (E,) m at the end
    reason: np.ndarray  # (E,) int termination code (0 truncation/timeout, 1 fall, 2 kick, 3 physics, 4 drop)
    stages: np.ndarray = None  # (E, 6) bool, SPEC §6 stages in stage_metrics.STAGES order
    start_type: np.ndarray = None  # (E,) int, codes into coohoi_envs.config.START_TYPES

    def __post_init__(self) -> None:
        n = self.success.shape[0]
        if self.stages is None:
            self.stages = np.zeros((n, len(STAGES)), bool)
        if self.start_type is None:
            self.start_type = np.zeros(n, np.int64)

    def subset(self, mask: np.ndarray) -> "EpisodeStats":
        return EpisodeStats(self.success[mask], self.distance[mask], self.reason[mask], self.stages[mask],
                            self.start_type[mask])


def method_label(method: str, stochastic: bool) -> str:
    """A table row's method, marked when its actions were sampled rather than the policy's mean."""
    return method + (" (stochastic actions)" if stochastic else "")


@torch.no_grad()
def run_episodes(env: Any, actor: Callable, episodes: int, seed: int,
                 frame_hook: Optional[Callable[[], None]] = None, stochastic: bool = False) -> EpisodeStats:
    """Run ``episodes`` complete episodes on ``env`` (batch size B) with deterministic actions (the
    policy's mean; ``stochastic``: sampled, as in training)."""
    B = env.batch_size[0]
    quota = np.full(B, episodes // B)
    quota[: episodes % B] += 1
    env.set_seed(seed)
    torch.manual_seed(seed)
    td = env.reset()
    got: list[list[tuple]] = [[] for _ in range(B)]
    with set_exploration_type(ExplorationType.RANDOM if stochastic else ExplorationType.DETERMINISTIC):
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
                # the episode's stages: the running flags at its last step (the info before the reset)
                stages = np.stack([info.get(k)[:, 0].cpu().numpy() > 0 for k in STAGE_KEYS], axis=1)
                start = info.get("start_type")[:, 0].cpu().numpy().astype(int)
                for w in np.flatnonzero(done):
                    if len(got[w]) < quota[w]:
                        phys = reason[w] == PHYSICS_REASON
                        got[w].append((bool(succ[w]) and not phys, float(dist[w]), int(reason[w]),
                                       stages[w], int(start[w])))
            td = nxt
    flat = [e for g in got for e in g]
    return EpisodeStats(np.array([e[0] for e in flat]), np.array([e[1] for e in flat]), np.array([e[2] for e in flat]),
                        np.array([e[3] for e in flat]).reshape(-1, len(STAGES)), np.array([e[4] for e in flat]))


def _core(env: Any):
    """The ``CarryCore`` under a (possibly transformed) TorchRL carry env."""
    base = getattr(env, "base_env", env)
    return base.core


class RandomActions:
    """Reference controller: uniform random actions in [-1, 1], from its own seeded generator."""

    name = "Random actions (reference)"

    def __init__(self, env: Any, seed: int = 0) -> None:
        self.shape = env.full_action_spec[GROUP, "action"].shape
        self.device = env.device
        self.gen = torch.Generator().manual_seed(seed)

    def __call__(self, td):
        a = torch.rand(self.shape, generator=self.gen) * 2.0 - 1.0
        td.set((GROUP, "action"), a.to(self.device))
        return td


class HoldStartPose:
    """Reference controller: PD targets fixed at each episode's initial joint angles (nothing learnt).

    A world whose step counter is 0 has just started an episode; its joint angles then are the
    targets until it ends.
    """

    name = "Hold start pose (reference)"

    def __init__(self, env: Any, seed: int = 0) -> None:
        self.core = _core(env)
        self.device = env.device
        self.targets = self.core.dof_pos()
        self.amap = action_map()

    def __call__(self, td):
        fresh = self.core.steps == 0
        if fresh.any():
            self.targets[fresh] = self.core.dof_pos()[fresh]
        a = torch.from_numpy(self.amap.actions(self.targets).astype(np.float32))
        td.set((GROUP, "action"), a.to(self.device))
        return td


REFERENCE_CONTROLLERS = (RandomActions, HoldStartPose)


def reference_rows(env: Any, num_agents: int, episodes: int, seeds: int, progress: bool = False) -> list[dict]:
    """Rows of the reference controllers on ``env``, same seeds as the evaluated policy (1000 + s)."""
    rows = []
    conf = env.config
    for ctrl_type in REFERENCE_CONTROLLERS:
        stats = []
        for s in range(seeds):
            stats.append(run_episodes(env, ctrl_type(env, seed=1000 + s), episodes, seed=1000 + s))
        if progress:
            print(f"  {ctrl_type.name}: SR {100 * np.mean([x.success.mean() for x in stats]):.2f}%", flush=True)
        rows += split_rows(num_agents, ctrl_type.name, conf.mass, conf.target_distance, 0.0, stats)
    return rows


def summarise(stats: Sequence[EpisodeStats]) -> dict[str, float]:
    """Success rate (%) and precision (cm) over all seeds, with the spread across seeds, and the
    stage metrics (``stage_<name>``, % of episodes)."""
    succ = np.concatenate([s.success for s in stats])
    dist = np.concatenate([s.distance for s in stats])
    stages = np.concatenate([s.stages for s in stats])
    per_seed = [100.0 * s.success.mean() if s.success.size else math.nan for s in stats]
    prec = 100.0 * dist[succ].mean() if succ.any() else math.nan
    out = {"episodes": int(succ.size), "success_rate": 100.0 * succ.mean() if succ.size else math.nan,
           "success_rate_std": float(np.nanstd(per_seed)) if succ.size else math.nan, "precision_cm": float(prec),
           "fall_rate": 100.0 * float(np.mean(np.concatenate([s.reason for s in stats]) == 1)) if succ.size else math.nan}
    for i, name in enumerate(STAGES):
        out[f"stage_{name}"] = 100.0 * float(stages[:, i].mean()) if succ.size else math.nan
    return out


def split_rows(num_agents: int, method: str, mass: Sequence[float], distance: Sequence[float], noise: float,
               stats: Sequence[EpisodeStats]) -> list[dict[str, str]]:
    """The row over all episodes and, if episodes started in more than one way, one per start type."""
    rows = [table_row(num_agents, method, mass, distance, noise, summarise(stats), start="all")]
    types = np.unique(np.concatenate([s.start_type for s in stats]))
    if types.size > 1:
        for t in types:
            sub = [s.subset(s.start_type == t) for s in stats]
            rows.append(table_row(num_agents, method, mass, distance, noise, summarise(sub), start=START_TYPES[t]))
    return rows


def fmt_range(r: Sequence[float]) -> str:
    lo, hi = (float(x) for x in r)
    g = lambda v: f"{v:g}"  # noqa: E731
    return g(lo) if lo == hi else f"[{g(lo)},{g(hi)}]"


def table_row(num_agents: int, method: str, mass: Sequence[float], distance: Sequence[float], noise: float,
              summary: dict[str, float], start: str = "all") -> dict[str, str]:
    agents = {1: "Single Agent", 2: "Two Agent", 4: "Four Agent"}.get(num_agents, f"{num_agents} Agents")
    pct = lambda v: "NAN" if math.isnan(v) else f"{v:.2f}"  # noqa: E731
    row = {"Agent Number": agents, "Method": method, "Weight (kg)": fmt_range(mass),
           "Distance (m)": fmt_range(distance), "Obs. noise": f"{noise:g}",
           "Success Rate (%)": pct(summary["success_rate"]), "Precision (cm)": pct(summary["precision_cm"]),
           "Start": start}
    for col, name in zip(STAGE_COLUMNS, (s for s in STAGES if s != "success")):
        row[col] = f"{summary[f'stage_{name}']:.1f}" if f"stage_{name}" in summary else ""
    return row


def markdown_table(rows: Sequence[dict[str, str]]) -> str:
    lines = ["| " + " | ".join(COLUMNS) + " |", "|" + "---|" * len(COLUMNS)]
    lines += ["| " + " | ".join(r.get(c, "") for c in COLUMNS) + " |" for r in rows]
    return "\n".join(lines)


def table_stem(path: Path | str) -> Path:
    """The tables' stem for an ``--out`` path: a ``.csv`` / ``.md`` ending dropped, any other dot kept
    (``eval/near_0.2`` → ``near_0.2.*``, not ``near_0.*``; ``table.md`` → ``table.*``)."""
    path = Path(path)
    return path.with_suffix("") if path.suffix in (".csv", ".md") else path


def reference_stem(stem: Path | str) -> Path:
    """The reference controllers' tables beside ``stem``'s: ``<stem>_reference.*``."""
    stem = table_stem(stem)
    return stem.with_name(stem.name + "_reference")


def write_tables(rows: Sequence[dict[str, str]], stem: Path) -> tuple[Path, Path]:
    """``stem.csv`` and ``stem.md`` (``stem`` through ``table_stem``)."""
    stem = table_stem(stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    csv_path, md_path = stem.with_name(stem.name + ".csv"), stem.with_name(stem.name + ".md")
    with open(csv_path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(COLUMNS), restval="")
        w.writeheader()
        w.writerows(rows)
    md_path.write_text(markdown_table(rows) + "\n")
    return csv_path, md_path

"""``coohoi reproduce --preset cpu|paper|tiny --out runs/NAME``: the paper's pipeline in one command.

1. stage 1 — AMP, single agent, box (``<out>/stage1_amp``);
2. stage 2 — MAPPO, two agents, long box, actor and discriminator from stage 1 (``<out>/stage2_mappo``);
3. the from-scratch baseline — the same MAPPO run with ``init="none"`` (``<out>/scratch_mappo``);
4. evaluation of all three, a Table-1-style ``table.md`` / ``table.csv`` and training curves
   (``curves_stage1.png``, ``curves_stage2.png``).

Each stage is skipped if its run already reached its frame budget and resumed if it stopped
earlier, so a killed ``reproduce`` continues where it was. Frame budgets of the ``cpu`` preset
come from throughput measured on the 2-core machine (docs/baselines.md, "Reproduce").
"""

from __future__ import annotations

import argparse
import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Optional

STAGES = ("stage1_amp", "stage2_mappo", "scratch_mappo")


@dataclass(frozen=True)
class ReproducePreset:
    """Sizes of one ``reproduce`` preset (training presets by name plus frame budgets and evaluation)."""

    amp_preset: str
    mappo_preset: str
    amp_frames: int
    mappo_frames: int  # world-steps for stage 2 and for the from-scratch baseline each
    episodes: int
    seeds: int
    eval_agents: tuple[int, ...] = (2,)
    amp_env: dict = field(default_factory=dict)
    mappo_env: dict = field(default_factory=dict)
    amp_num_envs: Optional[int] = None
    mappo_num_envs: Optional[int] = None
    init_mode: str = "mixed"  # stage-1 reference-state init when available


# cpu: measured under load ~4 on the 2 cores with one torch thread: AMP cpu preset ~970 frames/s,
# MAPPO cpu preset (2 agents) ~660 world-steps/s, evaluation ~1 min per seed and run at 256 worlds.
# 2.5 M / 970 + 2 x 0.9 M / 660 + ~6 min evaluation ~= 43 + 45 + 6 = 94 min (<= 2 h with margin).
REPRODUCE_PRESETS = {
    "tiny": ReproducePreset("tiny", "tiny", amp_frames=4 * 8 * 2, mappo_frames=2 * 8 * 2, episodes=2, seeds=1,
                            amp_env={"max_episode_steps": 6}, init_mode="default",
                            mappo_env={"max_episode_steps": 6, "agent_distance": (2.0, 3.0),
                                       "target_distance": (2.0, 3.0)}),
    "cpu": ReproducePreset("cpu", "cpu", amp_frames=2_500_000, mappo_frames=900_000, episodes=256, seeds=2),
    "paper": ReproducePreset("paper", "paper", amp_frames=4096 * 32 * 15000, mappo_frames=4096 * 32 * 15000,
                             episodes=4096, seeds=4, eval_agents=(2, 4)),
}


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("reproduce", help="stage 1 (AMP) → stage 2 (MAPPO) + from-scratch baseline → Table 1")
    p.add_argument("--preset", default="cpu", choices=sorted(REPRODUCE_PRESETS),
                   help="cpu (<= 2 h on 2 cores), paper (GPU sizes), tiny (seconds, tests)")
    p.add_argument("--out", required=True, help="folder for the three runs, table.{md,csv} and curves")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--device", default="auto", help="auto (CUDA when present) | cpu | cuda")
    p.add_argument("--episodes", type=int, default=None, help="evaluation episodes per seed (preset's)")
    p.add_argument("--seeds", type=int, default=None, help="evaluation seeds (preset's)")
    p.add_argument("--no-progress", action="store_true")
    p.set_defaults(func=run)


def _run_stage(label: str, run_dir: Path, frames: int, config_cls, trainer_cls, new_config: Callable[[], Any],
               describe: Callable[[Any], str], progress: bool) -> Path:
    """Train ``run_dir`` to ``frames``: skip it if its checkpoint got there, resume it (with its own
    config) if it stopped earlier, else start it from ``new_config()``."""
    from .common.checkpoint import CHECKPOINT_NAME, load_checkpoint

    path = run_dir / CHECKPOINT_NAME
    ckpt = load_checkpoint(path) if path.exists() else None  # read once: frames and config
    if ckpt is not None and int(ckpt["frames"]) >= frames:
        print(f"[reproduce] {label}: {run_dir} already trained, skipping")
        return run_dir
    cfg = config_cls.from_dict(ckpt["config"]) if ckpt is not None else new_config()
    print(f"[reproduce] {label}: {describe(cfg)} -> {run_dir}")
    tr = trainer_cls(cfg, run_dir, resume=ckpt is not None)
    tr.train(progress=progress)
    tr.close()
    return run_dir


def train_stage1(rp: ReproducePreset, out: Path, seed: int, device: str, progress: bool) -> Path:
    from .amp.config import AmpConfig, preset
    from .amp.trainer import AmpTrainer
    from .common.envs import best_init

    def new_config() -> AmpConfig:
        env = dict(rp.amp_env)
        env.setdefault("init", best_init(rp.init_mode))
        kw: dict[str, Any] = dict(total_frames=rp.amp_frames, seed=seed, device=device, env_kwargs=env)
        if rp.amp_num_envs:
            kw["num_envs"] = rp.amp_num_envs
        return preset(rp.amp_preset, **kw)

    return _run_stage("stage 1", out / "stage1_amp", rp.amp_frames, AmpConfig, AmpTrainer, new_config,
                      lambda cfg: f"AMP, single agent, {cfg.total_frames} frames", progress)


def train_mappo(rp: ReproducePreset, out: Path, name: str, init: str, seed: int, device: str,
                progress: bool) -> Path:
    from .mappo.config import MappoConfig, preset
    from .mappo.trainer import MappoTrainer

    def new_config() -> MappoConfig:
        kw: dict[str, Any] = dict(total_frames=rp.mappo_frames, seed=seed, device=device, init=init,
                                  env_kwargs=dict(rp.mappo_env))
        if rp.mappo_num_envs:
            kw["num_envs"] = rp.mappo_num_envs
        return preset(rp.mappo_preset, **kw)

    return _run_stage(name, out / name, rp.mappo_frames, MappoConfig, MappoTrainer, new_config,
                      lambda cfg: (f"MAPPO, {cfg.num_agents} agents, {cfg.object}, init={cfg.init}, "
                                   f"{cfg.total_frames} world-steps"), progress)


def plot_curves(runs: dict[str, Path], path: Path, title: str) -> Path:
    """Task, held and carry rewards and the success rate of ended episodes against frames."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .common.logger import read_metrics

    panels = (("reward/task", "task reward r_G (per step)"), ("reward/held", "held reward"),
              ("reward/carry", "carry reward"), ("episodes/success_rate", "success rate (ended episodes)"))
    fig, axes = plt.subplots(1, len(panels), figsize=(4 * len(panels), 3.2))
    for label, run_dir in runs.items():
        m = read_metrics(run_dir / "metrics.csv")
        for ax, (key, name) in zip(axes, panels):
            if key in m:
                ax.plot(m["frames"], m[key], label=label)
            ax.set_title(name, fontsize=9)
            ax.set_xlabel("frames (world-steps)", fontsize=8)
        if "eval/success" in m:  # the periodic deterministic evaluation (eval_every), % -> fraction
            pts = [(f, v / 100.0) for f, v in zip(m["frames"], m["eval/success"]) if v == v]
            if pts:
                axes[-1].plot(*zip(*pts), "o--", ms=4, label=f"{label}: deterministic evaluation")
                axes[-1].legend(fontsize=7)
    axes[0].legend(fontsize=8)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def run(args: argparse.Namespace) -> int:

    from .amp.evaluate import evaluate_amp
    from .common.evaluation import write_tables
    from .mappo.evaluate import evaluate_mappo

    rp = REPRODUCE_PRESETS[args.preset]
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    progress = not args.no_progress
    episodes, seeds = args.episodes or rp.episodes, args.seeds or rp.seeds
    t0 = time.perf_counter()
    times: dict[str, float] = {}

    s1 = train_stage1(rp, out, args.seed, args.device, progress)
    times["stage1_amp"] = time.perf_counter() - t0
    s2 = train_mappo(rp, out, "stage2_mappo", str(s1), args.seed, args.device, progress)
    times["stage2_mappo"] = time.perf_counter() - t0 - sum(times.values())
    sc = train_mappo(rp, out, "scratch_mappo", "none", args.seed, args.device, progress)
    times["scratch_mappo"] = time.perf_counter() - t0 - sum(times.values())

    print(f"[reproduce] evaluating ({episodes} episodes x {seeds} seeds)")
    rows = evaluate_amp(s1, episodes=episodes, seeds=seeds, device=args.device, progress=progress)
    rows += evaluate_mappo(sc, episodes=episodes, seeds=seeds, device=args.device, progress=progress,
                           num_agents=rp.eval_agents)
    rows += evaluate_mappo(s2, episodes=episodes, seeds=seeds, device=args.device, progress=progress,
                           num_agents=rp.eval_agents)
    times["evaluation"] = time.perf_counter() - t0 - sum(times.values())
    csv_path, md_path = write_tables(rows, out / "table")
    plot_curves({"stage 1 (AMP, box)": s1}, out / "curves_stage1.png", "Stage 1: single-agent AMP")
    plot_curves({"CooHOI (init from stage 1)": s2, "from scratch": sc}, out / "curves_stage2.png",
                "Stage 2: two agents, long box")
    summary = {"preset": args.preset, "seconds": times, "total_minutes": (time.perf_counter() - t0) / 60,
               "episodes": episodes, "seeds": seeds}
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    print(md_path.read_text())
    print(f"[reproduce] wrote {md_path}, {csv_path}, curves_stage1.png, curves_stage2.png in "
          f"{summary['total_minutes']:.1f} min")
    return 0 if all(math.isfinite(v) for v in times.values()) else 1

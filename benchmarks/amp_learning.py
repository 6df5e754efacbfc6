"""AMP learning evidence on an easy carry config, measured on this machine (issue 6, part 5).

Trains the ``cpu`` preset for ``--minutes`` of wall-clock on an easy config (object and target
1–2 m away, 2–4 kg box, reference-state init "mixed" when the install has it), measures a
uniform-random-action baseline and the env-only frames/s in the same run, and saves
``docs/images/amp_learning.png``: walk, held and carry rewards (per-step means) against the
random baseline, and the discriminator's accuracy on motion and policy samples.

    python benchmarks/amp_learning.py --minutes 45            # the full run (<= 45 min)
    python benchmarks/amp_learning.py --minutes 6 --out runs/amp_learning_6min
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from pathlib import Path

import numpy as np
import torch

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from coohoi_baselines.amp.config import parse_assignments, preset  # noqa: E402
from coohoi_baselines.amp.trainer import AmpTrainer  # noqa: E402
from coohoi_baselines.common.collect import GROUP  # noqa: E402
from coohoi_baselines.common.envs import best_init, make_env  # noqa: E402
from coohoi_baselines.common.logger import read_metrics  # noqa: E402

TERMS = ("walk", "held", "carry")


def easy_env_kwargs() -> dict:
    return {"agent_distance": (1.0, 2.0), "target_distance": (1.0, 2.0), "mass": (2.0, 4.0),
            "size_scale": (0.9, 1.1), "max_episode_steps": 300, "init": best_init("mixed")}


@torch.no_grad()
def random_baseline(env_kwargs: dict, num_envs: int, steps: int, seed: int) -> dict:
    """Uniform random actions: mean reward terms per step, success rate, env-only frames/s."""
    env = make_env("CooHOI-Carry-v0", num_envs, 1, "cpu", seed, **env_kwargs)
    gen = torch.Generator().manual_seed(seed)
    td = env.reset()
    sums = {k: 0.0 for k in TERMS}
    ended = succ = 0
    t0 = time.perf_counter()
    for _ in range(steps):
        td.set((GROUP, "action"), torch.rand(num_envs, 1, 28, generator=gen) * 2 - 1)
        td, nxt = env.step_and_maybe_reset(td)
        info = td.get(("next", GROUP, "info"))
        for k in TERMS:
            sums[k] += float(info.get("reward_" + k).mean())
        done = td.get(("next", "done"))[:, 0]
        ended += int(done.sum())
        succ += int((info.get("success")[:, 0] > 0)[done].sum())
        td = nxt
    dt = time.perf_counter() - t0
    core = env.core  # the raw batched core, no TorchRL layer
    a = np.random.default_rng(seed).uniform(-1, 1, (num_envs, 1, 28))
    t1 = time.perf_counter()
    for _ in range(steps):
        res = core.step(a)
        d = res.terminated | res.truncated
        if d.any():
            core.reset(np.flatnonzero(d))
    dt_core = time.perf_counter() - t1
    out = {k: sums[k] / steps for k in TERMS}
    out.update(success_rate=succ / max(ended, 1), episodes=ended, env_fps=num_envs * steps / dt,
               core_fps=num_envs * steps / dt_core)
    return out


def plot(metrics: dict, base: dict, path: Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    f = np.asarray(metrics["frames"]) / 1e3
    fig, axes = plt.subplots(1, 4, figsize=(16, 3.6))
    for ax, k in zip(axes, TERMS):
        y = np.asarray(metrics["reward/" + k])
        ax.plot(f, y, color="0.75", lw=0.8)
        w = max(1, len(y) // 15)
        if len(y) >= w:
            ax.plot(f[w - 1:], np.convolve(y, np.ones(w) / w, mode="valid"), color="C0", label="AMP (smoothed)")
        ax.axhline(base[k], color="C3", ls="--", label="random actions")
        ax.set_title(f"r_{k} (per step)"), ax.set_xlabel("frames (k)")
        ax.legend(fontsize=7)
    ax = axes[3]
    ax.plot(f, metrics["disc/acc_motion"], label="motion samples")
    ax.plot(f, metrics["disc/acc_policy"], label="policy samples")
    ax.set_ylim(0, 1.05), ax.set_title("discriminator accuracy"), ax.set_xlabel("frames (k)"), ax.legend(fontsize=7)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--minutes", type=float, default=45.0, help="training wall-clock budget (default 45)")
    p.add_argument("--num-envs", type=int, default=64)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default="runs/amp_learning")
    p.add_argument("--image", default=str(ROOT / "docs" / "images" / "amp_learning.png"))
    p.add_argument("--baseline-steps", type=int, default=300, help="random-policy steps per world")
    p.add_argument("--set", nargs="*", default=[], metavar="FIELD=VALUE", help="AmpConfig overrides")
    args = p.parse_args(argv)

    env_kwargs = easy_env_kwargs()
    print(f"easy config: {env_kwargs}  torch threads {torch.get_num_threads()}  cpus {os.cpu_count()}", flush=True)
    base = random_baseline(env_kwargs, args.num_envs, args.baseline_steps, args.seed)
    print("random baseline:", json.dumps({k: round(v, 4) for k, v in base.items()}), flush=True)

    cfg = preset("cpu", num_envs=args.num_envs, seed=args.seed, env_kwargs=env_kwargs, total_frames=10**12,
                 checkpoint_every=10**9, **parse_assignments(args.set))
    out = Path(args.out)
    if (out / "checkpoint.pt").exists():
        (out / "checkpoint.pt").unlink()  # a fresh measurement every time
    tr = AmpTrainer(cfg, out)
    t0 = time.perf_counter()
    while time.perf_counter() - t0 < 60 * args.minutes:
        m = tr.iteration()
        tr.logger.log(tr.iteration_count, tr.frames, m)
        if tr.iteration_count % 10 == 0:
            print(f"it {tr.iteration_count:5d} frames {tr.frames:8d} fps {m['time/fps']:6.0f} "
                  f"walk {m['reward/walk']:.3f} held {m['reward/held']:.3f} carry {m['reward/carry']:.3f} "
                  f"style {m['reward/style']:.3f} acc(m/p) {m['disc/acc_motion']:.2f}/{m['disc/acc_policy']:.2f} "
                  f"sr {m['episodes/success_rate']:.3f}", flush=True)
    wall = time.perf_counter() - t0
    tr.save()
    tr.close()
    metrics = read_metrics(out / "metrics.csv")
    n = len(metrics["frames"])
    last = slice(max(0, n - max(1, n // 10)), n)  # the last 10 % of iterations

    def tail(k):
        return float(np.nanmean(np.asarray(metrics[k])[last]))

    def first(k):
        return float(np.asarray(metrics[k])[: max(1, n // 10)].mean())

    train_fps = tr.frames / wall
    # the env's time inside this run (policy-visited states, not random actions' cheaper ones)
    env_seconds = float(np.sum(cfg.frames_per_iteration / np.asarray(metrics["time/env_fps"])))
    summary = {
        "minutes": wall / 60, "iterations": tr.iteration_count, "frames": tr.frames, "train_fps": train_fps,
        "env_only_fps": base["env_fps"], "core_fps": base["core_fps"], "train_vs_env": train_fps / base["env_fps"],
        "env_fps_in_run": tr.frames / env_seconds, "train_vs_env_in_run": env_seconds / wall,
        "random": {k: base[k] for k in TERMS + ("success_rate",)},
        "first_10pct": {k: first("reward/" + k) for k in TERMS},
        "last_10pct": {k: tail("reward/" + k) for k in TERMS},
        "last_success_rate": tail("episodes/success_rate"), "last_fall_rate": tail("episodes/fall_rate"),
        "last_disc_acc": {"motion": tail("disc/acc_motion"), "policy": tail("disc/acc_policy")},
        "init": env_kwargs["init"],
    }
    print(json.dumps(summary, indent=2))
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    title = (f"AMP, cpu preset, {args.num_envs} envs, easy config (init={env_kwargs['init']}), "
             f"{wall / 60:.1f} min, {tr.frames} frames, {train_fps:.0f} frames/s; success (last 10%) "
             f"{100 * summary['last_success_rate']:.1f}%")
    plot(metrics, base, Path(args.image), title)
    print(f"wrote {args.image}")
    return 0 if math.isfinite(train_fps) else 1


if __name__ == "__main__":
    sys.exit(main())

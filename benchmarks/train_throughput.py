"""Training throughput of the AMP trainer against the env's own random-action stepping (issue 15).

One run, one process, one env config and world count (``--preset``'s config on the easy config
of ``amp_learning.py``; the preset's own ``env_kwargs`` win):

1. *env-only*: the TorchRL env alone, uniform random actions, ``step_and_maybe_reset``, torch
   on one thread (as collection runs it) — measured ``--rounds`` + 1 times, before, between and
   after the training blocks, so that both rates sample the machine over the same minutes (one
   before/after pair swung 3 878–5 536 frames/s, more than the gap to the target);
2. *training*: ``--warmup`` iterations, then ``--iterations`` timed trainer iterations in
   ``--rounds`` blocks (each later block after one untimed iteration, so a batch collected ahead
   before the pause is not counted); the wall split into collection (of which the env's step),
   the rollout's style reward and GAE, and the updates. Both rates are total frames over total
   seconds;
   With the curriculum on, once more under the curriculum's first start mix (the starts the
   trainer sets, not the env config's): printed for information, the target reads the config's;
3. *same states* (in-process collection): one more collection through the trainer, then the env
   restored to the state it started from and the same actions replayed with no policy in the
   loop: the env's time on identical states inside collection and standalone;
4. *update A/B* (``--update-ab``): the update of one batch with each Adam implementation and with
   bf16 on/off, interleaved in rounds, median CPU and wall seconds.

Prints each figure with the load average at that moment and the ratio training / env-only;
exits 1 when the ratio is below ``--target`` (0.6, issue 15).

    python benchmarks/train_throughput.py [--preset cpu] [--workers 0] [--collect-ahead] [--iterations 12] [--rounds 3]
        [--env-threads N] [--update-ab ROUNDS]
"""

from __future__ import annotations

import argparse
import os
import platform
import random
import sys
import time
from pathlib import Path

import numpy as np
import torch

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks.amp_learning import easy_env_kwargs  # noqa: E402
from coohoi_baselines.amp.config import PRESETS, AmpConfig, preset  # noqa: E402
from coohoi_baselines.amp.trainer import AmpTrainer, make_adam  # noqa: E402
from coohoi_baselines.common.collect import GROUP, RolloutCollector  # noqa: E402
from coohoi_baselines.common.envs import make_env  # noqa: E402

TARGET = 0.6


def load() -> str:
    return "load {:.1f} {:.1f} {:.1f}".format(*os.getloadavg())


def cpu_name() -> str:
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


@torch.no_grad()
def env_only_fps(cfg: AmpConfig, steps: int, seed: int, start_mix: dict | None = None) -> float:
    """Frames/s of the TorchRL env alone with uniform random actions (torch on one thread);
    ``start_mix``: over the config's starts (the curriculum's, which the trainer sets)."""
    kwargs = dict(cfg.env_kwargs)
    if start_mix is not None:  # as the trainer's set_start_mix: the mix replaces init / reference_prob
        kwargs = {k: v for k, v in kwargs.items() if k not in ("init", "reference_prob")}
        kwargs["start_mix"] = start_mix
    env = make_env(cfg.env_id, cfg.num_envs, 1, "cpu", seed, **kwargs)
    gen = torch.Generator().manual_seed(seed)
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        td = env.reset()
        t0 = time.perf_counter()
        for _ in range(steps):
            td.set((GROUP, "action"), torch.rand(cfg.num_envs, 1, 28, generator=gen) * 2 - 1)
            _, td = env.step_and_maybe_reset(td)
        return cfg.num_envs * steps / (time.perf_counter() - t0)
    finally:
        torch.set_num_threads(threads)
        env.close()


def timed_training(tr: AmpTrainer, iterations: int, warmup: int) -> dict:
    """Wall of ``iterations`` trainer iterations after ``warmup``, split into its parts."""
    cfg = tr.cfg
    parts = {"rollout": 0.0}
    rollout = tr._rollout

    def timed_rollout():
        t = time.perf_counter()
        out = rollout()
        parts["rollout"] += time.perf_counter() - t
        return out

    for _ in range(warmup):
        tr.iteration()
    tr._rollout = timed_rollout
    rows = []
    t0 = time.perf_counter()
    for _ in range(iterations):
        rows.append(tr.iteration())
    wall = time.perf_counter() - t0
    del tr._rollout
    F = cfg.frames_per_iteration
    collect_s = sum(F / m["time/collect_fps"] for m in rows)
    env_s = sum(F / m["time/env_fps"] for m in rows)
    return {"train_fps": iterations * F / wall, "collect_s": collect_s / iterations, "env_s": env_s / iterations,
            "reward_gae_s": (parts["rollout"] - collect_s) / iterations, "rollout_s": parts["rollout"] / iterations,
            "update_s": (wall - parts["rollout"]) / iterations, "wall_s": wall / iterations, "iterations": iterations}


def split(iterations: int, rounds: int) -> list[int]:
    """``iterations`` as ``rounds`` near-equal block sizes."""
    return [iterations // rounds + (k < iterations % rounds) for k in range(rounds)]


def combine(blocks: list[dict]) -> dict:
    """Per-iteration parts averaged over blocks (weighted by their iterations); frames/s over all."""
    n = np.array([b["iterations"] for b in blocks], dtype=float)
    out = {k: float(np.dot(n, [b[k] for b in blocks]) / n.sum()) for k in blocks[0] if k not in ("iterations", "train_fps")}
    out["train_fps"] = float(sum(b["train_fps"] * b["wall_s"] * b["iterations"] for b in blocks)
                             / sum(b["wall_s"] * b["iterations"] for b in blocks))
    out["iterations"] = int(n.sum())
    return out


def same_states(tr: AmpTrainer) -> tuple[float, float, bool]:
    """Env seconds per step of one collection inside the trainer, and of the same actions replayed
    standalone from the same env state; and whether the replay reached the same observations."""
    col = tr.collector
    if not isinstance(col, RolloutCollector):
        raise TypeError("same-state timing needs in-process collection (--workers 0)")
    T = tr.cfg.horizon
    state, td0 = col.env_state(), col.td.clone()
    td, _, _ = tr._rollout()  # as training collects: torch on one thread, policy in the loop
    inside = col.env_seconds / T
    actions = td.get((GROUP, "action"))
    col.load_env_state(state)
    cur, spent = td0, 0.0
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        with torch.no_grad():
            for t in range(T):
                cur = cur.clone(False)
                cur.set((GROUP, "action"), actions[:, t])
                t0 = time.perf_counter()
                out, cur = tr.env.step_and_maybe_reset(cur)
                spent += time.perf_counter() - t0
    finally:
        torch.set_num_threads(threads)
    same = torch.equal(out.get(("next", GROUP, "observation")), td[:, -1].get(("next", GROUP, "observation")))
    return inside, spent / T, same


def update_ab(tr: AmpTrainer, rounds: int) -> None:
    """One batch's update with each variant, interleaved in shuffled rounds; median CPU and wall s."""
    td, amp, _ = tr._rollout()
    params = [p for g in tr.optim.param_groups for p in g["params"]]
    variants = {f"adam={impl}, bf16={bf}": (impl, bf) for impl in ("single", "foreach", "fused")
                for bf in (False, True)}
    res: dict[str, list] = {k: [] for k in variants}
    for _ in range(rounds):
        order = list(variants)
        random.shuffle(order)
        for k in order:
            impl, bf = variants[k]
            tr.optim = make_adam(params, tr.cfg.lr, impl)
            tr.disc_optim = make_adam(list(tr.disc.parameters()), tr.cfg.disc_lr or tr.cfg.lr, impl)
            tr.cfg.bf16 = bf
            tr._update(td, amp, tr._ppo_step)  # first step after the rebuild allocates Adam's state
            c0, t0 = time.process_time(), time.perf_counter()
            tr._update(td, amp, tr._ppo_step)
            res[k].append((time.perf_counter() - t0, time.process_time() - c0))
    print(f"# update A/B, {rounds} interleaved rounds, torch threads {torch.get_num_threads()}, {load()}")
    for k, v in res.items():
        w = np.asarray(v)
        print(f"  {k:28s} wall median {np.median(w[:, 0]):.3f} s  cpu median {np.median(w[:, 1]):.3f} s")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", default="cpu", choices=sorted(PRESETS), help="AMP preset (default cpu)")
    ap.add_argument("--workers", type=int, default=0, help="collector_workers (0: in-process)")
    ap.add_argument("--collect-ahead", action="store_true",
                    help="collect_ahead: the next batch collected in a thread during the update")
    ap.add_argument("--num-envs", type=int, default=None, help="worlds (default: the preset's)")
    ap.add_argument("--env-threads", type=int, default=0,
                    help="the training env's physics threads (env_threads; 0: the env's default). The "
                         "env-only rate keeps the env's default, the rate a user's env steps at")
    ap.add_argument("--iterations", type=int, default=12, help="timed iterations, over all rounds")
    ap.add_argument("--rounds", type=int, default=3, help="training blocks, with env-only measured between them")
    ap.add_argument("--warmup", type=int, default=3)
    ap.add_argument("--env-steps", type=int, default=300, help="steps of each env-only measurement")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--target", type=float, default=TARGET, help="training / env-only ratio to meet")
    ap.add_argument("--update-ab", type=int, default=0, metavar="ROUNDS", help="also run the update A/B")
    args = ap.parse_args(argv)
    if not 1 <= args.rounds <= args.iterations:
        ap.error(f"--rounds {args.rounds} must be between 1 and --iterations ({args.iterations})")

    base = preset(args.preset)
    over = {"seed": args.seed, "collector_workers": args.workers, "collect_ahead": args.collect_ahead,
            "env_kwargs": {**easy_env_kwargs(), **base.env_kwargs}}
    if args.num_envs:
        over["num_envs"] = args.num_envs
    if args.env_threads < 0:
        ap.error(f"--env-threads {args.env_threads} must be >= 0 (0: the env's default)")
    over["env_threads"] = args.env_threads
    cfg = preset(args.preset, **over)
    print(f"# {cpu_name()}, {os.cpu_count()} CPUs ({len(os.sched_getaffinity(0))} usable), torch "
          f"{torch.__version__}, preset {args.preset} (bf16={cfg.bf16}, adam={cfg.adam_impl}), {cfg.num_envs} "
          f"worlds x horizon {cfg.horizon}, workers {args.workers}, collect_ahead {cfg.collect_ahead}, "
          f"env_threads {cfg.env_threads or 'default'}, "
          f"{args.iterations} timed iterations after "
          f"{args.warmup}; {load()}")

    env_rates = [env_only_fps(cfg, args.env_steps, args.seed)]
    print(f"env-only, random actions (1/{args.rounds + 1}): {env_rates[0]:8.0f} frames/s   {load()}", flush=True)
    tr = AmpTrainer(cfg, None)
    blocks = []
    try:
        for k, n in enumerate(split(args.iterations, args.rounds)):
            if k:  # env-only between blocks: nothing may collect beside it
                tr._finish_ahead()
                env_rates.append(env_only_fps(cfg, args.env_steps, args.seed + k))
                print(f"env-only, random actions ({k + 1}/{args.rounds + 1}): {env_rates[-1]:8.0f} frames/s   {load()}",
                      flush=True)
            blocks.append(timed_training(tr, n, args.warmup if k == 0 else 1))
            print(f"training block {k + 1}/{args.rounds}: {blocks[-1]['train_fps']:8.0f} frames/s   {load()}", flush=True)
        r = combine(blocks)
        print(f"training:                         {r['train_fps']:8.0f} frames/s   {load()}")
        if cfg.collect_ahead:  # collection runs beside the update: the wall is not a sum of the parts
            print(f"  per iteration {r['wall_s']:.3f} s; collection {r['collect_s']:.3f} (env step {r['env_s']:.3f}) "
                  f"in the background thread; main thread: waiting for the batch + style reward and GAE "
                  f"{r['rollout_s']:.3f}, updates {r['update_s']:.3f}; in-run env "
                  f"{cfg.frames_per_iteration / r['env_s']:.0f} frames/s", flush=True)
            tr._finish_ahead()  # the same-state check below collects in this thread, nothing ahead
            tr._ahead, tr.cfg.collect_ahead = None, False
        else:
            print(f"  per iteration {r['wall_s']:.3f} s = collection {r['collect_s']:.3f} (env step {r['env_s']:.3f}) "
                  f"+ style reward and GAE {r['reward_gae_s']:.3f} + updates {r['update_s']:.3f}; "
                  f"in-run env {cfg.frames_per_iteration / r['env_s']:.0f} frames/s", flush=True)
        if args.workers <= 1:
            inside, alone, same = same_states(tr)
            print(f"same states, env ms/step: inside collection {1e3 * inside:.2f}, standalone {1e3 * alone:.2f} "
                  f"(ratio {inside / alone:.2f}; identical states: {same})   {load()}", flush=True)
        if args.update_ab:
            update_ab(tr, args.update_ab)
    finally:
        tr.close()
    env_rates.append(env_only_fps(cfg, args.env_steps, args.seed + args.rounds))
    print(f"env-only, random actions ({args.rounds + 1}/{args.rounds + 1}): {env_rates[-1]:8.0f} frames/s   {load()}")
    env_fps = len(env_rates) / sum(1.0 / x for x in env_rates)  # equal frames each: total frames / total seconds
    print(f"env-only over the run: {env_fps:.0f} frames/s (measurements {min(env_rates):.0f}–{max(env_rates):.0f})")
    if cfg.curriculum.enabled:  # what the trainer steps: its starts, not the env config's (information only)
        mix = {k: v for k, v in cfg.curriculum.mix_start.items() if v > 0}
        mixed = env_only_fps(cfg, args.env_steps, args.seed, start_mix=mix)
        print(f"env-only, random actions, the curriculum's first start mix {mix}: {mixed:.0f} frames/s "
              f"(training / it = {r['train_fps'] / mixed:.2f}; not the target's figure)   {load()}")
    ratio = r["train_fps"] / env_fps
    ok = ratio >= args.target
    print(f"training / env-only = {ratio:.2f} (target >= {args.target:.2f}): {'met' if ok else 'NOT met'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())

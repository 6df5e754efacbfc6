"""Throughput of the batched cooperative carry: env steps/s against the raw physics of the same worlds.

For each B (worlds) the same ``CarryCore`` (N humanoids + long box per world) is timed three ways,
in one run, best of ``--repeats``:

* ``physics``: ``core.batch.step(nstep=core.frame_skip)`` with random PD targets — the raw
  ``mujoco.batch.Batch`` cost (same model, substeps and nthread), worlds reset every 30 steps;
* ``core``: ``CarryCore.step`` (physics + observations, rewards, terminations, AMP features) and
  ``core.reset(ids)`` of ended worlds, numpy actions;
* ``torchrl``: ``CoopCarryTorchEnv.rollout`` (the core plus tensor conversion and TorchRL's
  step/reset bookkeeping) with random actions and partial resets, with torch's default intra-op
  threads (``torchrl``) and with ``torch.set_num_threads(1)`` (``torchrl-1t``): on a 2-core
  machine torch's threads and the physics threads compete for the cores.

Usage: ``python benchmarks/coop_throughput.py [--worlds 16 64] [--agents 2] [--steps 300]``
"""

from __future__ import annotations

import argparse
import os
import time

import mujoco
import numpy as np

from coohoi_envs.config import COOP_DEFAULTS, CarryConfig
from coohoi_envs.core import CarryCore

RESET_EVERY = 30  # raw-physics worlds restart this often (env episodes end by falls after ~15-40 steps)


def _physics(core: CarryCore, steps: int, rng: np.random.Generator) -> float:
    core.reset()
    b, cols = core.batch, core.idx.ctrl.reshape(-1)
    amap = core._amap
    t0 = time.perf_counter()
    for t in range(steps):
        a = rng.uniform(-1, 1, (core.B, core.A, amap.offset.shape[-1]))
        core._ctrl[:, cols] = (amap.offset + amap.scale * a).reshape(core.B, -1)
        b.step(nstep=core.frame_skip, stage=mujoco.mjtStage.mjSTAGE_VEL)
        if (t + 1) % RESET_EVERY == 0:
            core.reset()
    return core.B * steps / (time.perf_counter() - t0)


def _core(core: CarryCore, steps: int, rng: np.random.Generator) -> float:
    core.reset()
    t0 = time.perf_counter()
    for _ in range(steps):
        res = core.step(rng.uniform(-1, 1, (core.B, core.A, 28)))
        done = res.terminated | res.truncated
        if done.any():
            core.reset(np.flatnonzero(done))
    return core.B * steps / (time.perf_counter() - t0)


def _torchrl(env, steps: int) -> float:
    env.reset()
    t0 = time.perf_counter()
    env.rollout(steps, break_when_any_done=False)
    return env.num_worlds * steps / (time.perf_counter() - t0)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--worlds", type=int, nargs="+", default=[16, 64])
    p.add_argument("--agents", type=int, default=2)
    p.add_argument("--steps", type=int, default=150)
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--nthread", type=int, default=None, help="default: the core's (1 below 8 worlds, else 2)")
    p.add_argument("--no-torchrl", action="store_true")
    args = p.parse_args()

    cfg = CarryConfig(**dict(COOP_DEFAULTS, num_agents=args.agents))
    rng = np.random.default_rng(0)
    if not args.no_torchrl:  # imported up front so its start-up cost stays out of the timings
        import torch

        from coohoi_envs.faces.torchrl_env import CoopCarryTorchEnv

    print(f"coop throughput: N={args.agents} humanoids + {cfg.object}, {os.cpu_count()} CPUs, "
          f"{args.steps} control steps, best of {args.repeats}")
    header = (f"{'B':>4} {'nthread':>7} {'substeps':>8} {'physics':>9} {'core':>9} {'torchrl':>9} {'torchrl-1t':>10}"
              f" {'core/phys':>9} {'torchrl/phys':>12} {'1t/phys':>8}")
    print(header + "\n" + "-" * len(header))
    for B in args.worlds:
        core = CarryCore(cfg, num_worlds=B, nthread=args.nthread, seed=0)
        nthread = core.batch.nthread
        env = None
        if not args.no_torchrl:
            env = CoopCarryTorchEnv(num_worlds=B, config=cfg, nthread=args.nthread, seed=0)
            env.rollout(10, break_when_any_done=False)  # warm-up
        _core(core, 20, rng)  # warm-up
        # the variants take turns within each repeat, so load from other processes hits them alike
        best = dict(phys=0.0, core=0.0, trl=float("nan"), trl1=float("nan"))
        for _ in range(args.repeats):
            best["phys"] = max(best["phys"], _physics(core, args.steps, rng))
            best["core"] = max(best["core"], _core(core, args.steps, rng))
            if env is not None:
                threads = torch.get_num_threads()
                best["trl"] = np.nanmax([best["trl"], _torchrl(env, args.steps)])
                torch.set_num_threads(1)
                best["trl1"] = np.nanmax([best["trl1"], _torchrl(env, args.steps)])
                torch.set_num_threads(threads)
        phys, env_core, trl, trl1 = best["phys"], best["core"], best["trl"], best["trl1"]
        print(f"{B:>4} {nthread:>7} {core.frame_skip:>8} {phys:>9.0f} {env_core:>9.0f} {trl:>9.0f} {trl1:>10.0f} "
              f"{env_core / phys:>9.2f} {trl / phys:>12.2f} {trl1 / phys:>8.2f}")
    print("(world-steps/s: one control step of one world with all its humanoids; agent-steps/s = N x that)")


if __name__ == "__main__":
    main()

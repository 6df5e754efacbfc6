"""Vector-env throughput against the raw physics it steps (issue 2, docs/benchmarks.md).

For each N: steps/s of ``gymnasium.make_vec("CooHOI-Carry-v0", num_envs=N)`` with random
actions, the time spent inside ``Batch.step`` during that same run (same states), and a raw
``mujoco.batch.Batch`` of the same model, substeps and threads stepping from the same reset
with the same controls. Prints env-cost / physics-cost. With ``--rounds R`` the raw and env
measurements alternate R times (each round a fresh env and batch from the same reset), and the
ratios are of their total seconds: on this shared VM one pair swung 1.12-1.34 within minutes.

    python benchmarks/env_throughput.py [--sizes 1 16 64 256] [--steps 300] [--nthread 2] [--rounds 3]
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import gymnasium as gym
import mujoco
import mujoco.batch
import numpy as np

import coohoi_envs  # noqa: F401
from coohoi_envs.humanoid import standing_action


STAND = standing_action()  # q* = 0: straight elbows and knees, the standing pose


def bench(n: int, steps: int, nthread: int, policy: str = "random", seed: int = 0) -> dict[str, float]:
    venv = gym.make_vec("CooHOI-Carry-v0", num_envs=n, nthread=nthread)
    venv.reset(seed=seed)
    core = venv.unwrapped.core
    rng = np.random.default_rng(seed)
    if policy == "random":  # falls within ~1 s: many resets
        actions = rng.uniform(-1, 1, (steps, n, 28)).astype(np.float32)
    else:  # stands: episodes run on, few resets
        actions = np.broadcast_to(STAND, (steps, n, 28)).copy()

    # raw physics: a fresh batch of the same model started from the env's reset state
    raw = mujoco.batch.Batch(core.model, n, nthread=core.batch.nthread, persistent=True)
    raw.bind("qpos")[:] = core._qpos
    raw.bind("qvel")[:] = core._qvel
    raw.bind("mocap_pos")[:] = core._mocap_pos
    raw.forward()
    raw_ctrl = raw.bind("ctrl")
    amap = core._amap
    cols = core.idx.ctrl.reshape(-1)
    targets = (amap.offset + amap.scale * actions[:, :, None, :]).reshape(steps, n, -1)
    t0 = time.perf_counter()
    for k in range(steps):
        raw_ctrl[:, cols] = targets[k]
        raw.step(nstep=core.frame_skip, stage=mujoco.mjtStage.mjSTAGE_VEL)
    raw_s = time.perf_counter() - t0

    spent = {"physics": 0.0, "compute": 0.0, "reset": 0.0, "reset_mujoco": 0.0}
    depth: dict[str, int] = {}  # CarryCore.reset may call itself (rejected reference starts): time the outer call

    def timed(fn, key):
        def call(*a, **kw):
            depth[key] = depth.get(key, 0) + 1
            t = time.perf_counter()
            try:
                return fn(*a, **kw)
            finally:
                depth[key] -= 1
                if depth[key] == 0:
                    spent[key] += time.perf_counter() - t
        return call

    core.batch.step = timed(core.batch.step, "physics")
    core.compute = timed(core.compute, "compute")
    core.reset = timed(core.reset, "reset")
    # MuJoCo's own share of a reset: restart, new per-world constants, forward kinematics
    for name in ("reset", "set_const", "forward"):
        setattr(core.batch, name, timed(getattr(core.batch, name), "reset_mujoco"))
    ended = 0
    t0 = time.perf_counter()
    for k in range(steps):
        _, _, term, trunc, _ = venv.step(actions[k])
        ended += int((term | trunc).sum())
    env_s = time.perf_counter() - t0
    venv.close()
    ms = {k: 1e3 * v / steps for k, v in spent.items()}
    return {
        "N": n, "resets_per_step": ended / steps,
        "env_sps": n * steps / env_s,
        "raw_sps": n * steps / raw_s,
        "ratio_raw": env_s / raw_s,
        "ratio_inrun": env_s / spent["physics"],
        "ms": ms,
        "ms_total": 1e3 * env_s / steps,
    }


def bench_rounds(n: int, steps: int, nthread: int, policy: str, rounds: int) -> dict:
    """``bench`` ``rounds`` times, raw and env alternating; ratios of total seconds, and their spread."""
    rs = [bench(n, steps, nthread, policy) for _ in range(rounds)]
    env_s = sum(n * steps / r["env_sps"] for r in rs)
    raw_s = sum(n * steps / r["raw_sps"] for r in rs)
    phys_s = sum(r["ms"]["physics"] * steps / 1e3 for r in rs)  # inside Batch.step, the env's own states
    ms = {k: float(np.mean([r["ms"][k] for r in rs])) for k in rs[0]["ms"]}
    return {"N": n, "resets_per_step": float(np.mean([r["resets_per_step"] for r in rs])),
            "env_sps": rounds * n * steps / env_s, "raw_sps": rounds * n * steps / raw_s,
            "ratio_raw": env_s / raw_s, "ratio_inrun": env_s / phys_s, "ms": ms,
            "ms_total": float(np.mean([r["ms_total"] for r in rs])),
            "spread": (min(r["ratio_raw"] for r in rs), max(r["ratio_raw"] for r in rs))}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[1, 16, 64, 256])
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--nthread", type=int, default=min(2, os.cpu_count() or 1))
    ap.add_argument("--policy", choices=("random", "stand"), default="random",
                    help="random actions (the issue's measure; frequent falls and resets) or the standing pose")
    ap.add_argument("--rounds", type=int, default=3, help="raw/env pairs per size, alternating (>= 1)")
    args = ap.parse_args()
    if args.rounds < 1:
        ap.error(f"--rounds {args.rounds} must be >= 1")
    print(f"# {platform.processor() or platform.machine()}, {os.cpu_count()} cores, mujoco {mujoco.__version__}, "
          f"nthread={args.nthread}, {args.steps} control steps (4 substeps of 1/120 s each), {args.policy} actions, "
          f"{args.rounds} alternating raw/env rounds")
    print(f"{'N':>5} {'env steps/s':>12} {'raw Batch steps/s':>18} {'env/raw':>8} {'env/physics-in-run':>19}"
          f"   ms per step: total = physics + compute + reset (of which MuJoCo) + other; resets/step; env/raw by round")
    for n in args.sizes:
        r = bench_rounds(n, args.steps, args.nthread, args.policy, args.rounds)
        m = r["ms"]
        other = r["ms_total"] - m["physics"] - m["compute"] - m["reset"]
        print(f"{r['N']:>5} {r['env_sps']:>12.0f} {r['raw_sps']:>18.0f} {r['ratio_raw']:>8.2f} {r['ratio_inrun']:>19.2f}"
              f"   {r['ms_total']:.2f} = {m['physics']:.2f} + {m['compute']:.2f} + {m['reset']:.2f} "
              f"({m['reset_mujoco']:.2f}) + {other:.2f}; {r['resets_per_step']:.2f}; {r['spread'][0]:.2f}-{r['spread'][1]:.2f}")


if __name__ == "__main__":
    main()

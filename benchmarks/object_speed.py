"""How fast the object moves in a policy's evaluation episodes, and how many end in a physics fault.

Session 26 found a box flung at 15-18 m/s as its holder fell, which SPEC §6's fault check (a
MuJoCo warning or a non-finite state) missed; ``CarryConfig.fault_object_speed`` (10 m/s) now
flags it. This prints, for a shipped policy's deterministic episodes on its evaluation env, the
distribution of each episode's peak object speed and the share of episodes ended by a physics
fault, with the speed bound as configured (``--bound``, 0 = the check off).

    python benchmarks/object_speed.py --policy carry_put --start holding --episodes 256 [--bound 0]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from tensordict.nn import TensorDictModule  # noqa: E402

from coohoi_baselines import pretrained  # noqa: E402
from coohoi_baselines.common.evaluation import PHYSICS_REASON, _core, run_episodes  # noqa: E402
from coohoi_baselines.common.periodic_eval import PeriodicEvaluator  # noqa: E402
from coohoi_envs.config import START_TYPES  # noqa: E402


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--policy", default="carry_put", help="shipped policy name or policy file")
    p.add_argument("--start", default="holding", choices=START_TYPES)
    p.add_argument("--episodes", type=int, default=256)
    p.add_argument("--seed", type=int, default=1000)
    p.add_argument("--bound", type=float, default=None, help="fault_object_speed, m/s (default: the config's)")
    p.add_argument("--max-episode-steps", type=int, default=600)
    args = p.parse_args(argv)
    if args.episodes < 1:
        p.error(f"--episodes {args.episodes} must be >= 1")
    policy = pretrained.load(args.policy)
    actor = TensorDictModule(policy, in_keys=[("humanoid", "observation")], out_keys=[("humanoid", "action")])
    task = dict(policy.env_kwargs) if args.bound is None else dict(policy.env_kwargs, fault_object_speed=args.bound)
    env = PeriodicEvaluator("CooHOI-Carry-v0", task, args.start, args.episodes, args.max_episode_steps, args.seed).env
    core = _core(env)
    ov = core.idx.object_qvel
    peak = np.zeros(core.B)  # this episode's peak speed per world (a step counter of 0: a fresh episode)
    peaks: list[float] = []

    def hook() -> None:
        speed = np.linalg.norm(core._qvel[:, ov : ov + 3], axis=1)
        fresh = core.steps == 0
        peaks.extend(peak[fresh].tolist())
        peak[fresh] = 0.0
        np.maximum(peak, speed, out=peak)

    stats = run_episodes(env, actor, args.episodes, seed=args.seed, frame_hook=hook)
    q = np.percentile(peaks, [50, 99, 100]) if peaks else [np.nan] * 3
    faults = int((stats.reason == PHYSICS_REASON).sum())
    print(f"policy {args.policy}, {args.start} starts, {stats.success.size} episodes, seed {args.seed}, "
          f"fault_object_speed {env.config.fault_object_speed:g} m/s")
    print(f"peak object speed per episode (m/s): median {q[0]:.2f}, 99th percentile {q[1]:.2f}, max {q[2]:.2f} "
          f"over {len(peaks)} ended episodes; above 5 m/s: {int(np.sum(np.array(peaks) > 5))}, "
          f"above 10 m/s: {int(np.sum(np.array(peaks) > 10))}")
    print(f"physics faults: {faults} of {stats.success.size} episodes ({100 * faults / stats.success.size:.1f} %); "
          f"success {100 * stats.success.mean():.1f} %")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

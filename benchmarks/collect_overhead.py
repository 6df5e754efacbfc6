"""Where in-process collection spends its time beside the env's step (issue 15, part 1).

One trainer (``--preset``'s config on ``amp_learning.py``'s easy config, in-process collection,
torch on one thread as collection runs it), then ``--rounds`` collections of one horizon each, in
two variants alternating (the order flipped every round so neither always runs first):

- *today's*: the trainer's own actor (``make_actor``: the policy module sets loc/scale directly)
  and ``collect.stack_steps`` (a lazy stack made contiguous);
- *TensorDictModule*: the same policy wrapped in ``tensordict.nn.TensorDictModule`` (whose every
  output goes through ``TensorDict.from_any``, a ``sys.path`` search for pandas in tensordict
  0.14) and the steps stacked with ``torch.stack`` — what collection did before commit 42ee437.

Prints, per variant, the median wall, env-step and non-env seconds of one collection, and for
today's variant the non-env part split into the policy call, the stack and the AMP history.

    python benchmarks/collect_overhead.py [--preset cpu-curriculum] [--rounds 16]
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np
import torch

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks.amp_learning import easy_env_kwargs  # noqa: E402
from coohoi_baselines.amp.config import PRESETS, preset  # noqa: E402
from coohoi_baselines.amp.trainer import AmpTrainer  # noqa: E402
from coohoi_baselines.common import collect  # noqa: E402
from coohoi_baselines.common.collect import GROUP  # noqa: E402


def tensordict_module_actor(policy: torch.nn.Module):
    """The actor as ``make_actor`` built it before: ``TensorDictModule`` around the policy."""
    from tensordict.nn import TensorDictModule
    from torchrl.modules import IndependentNormal, ProbabilisticActor

    g = (GROUP,)
    return ProbabilisticActor(
        TensorDictModule(policy, in_keys=[g + ("observation",)], out_keys=[g + ("loc",), g + ("scale",)]),
        in_keys={"loc": g + ("loc",), "scale": g + ("scale",)}, out_keys=[g + ("action",)],
        distribution_class=IndependentNormal, distribution_kwargs={"tanh_loc": False}, return_log_prob=True,
        log_prob_key=g + ("action_log_prob",))


def split_once(col: collect.RolloutCollector, horizon: int) -> dict[str, float]:
    """One ``RolloutCollector.collect`` with its policy calls, stack and AMP history timed (the
    collector's own code path, its parts wrapped for the call)."""
    parts = dict.fromkeys(("policy", "stack", "history"), 0.0)

    def timed(fn, key):
        def call(*a, **kw):
            t0 = time.perf_counter()
            try:
                return fn(*a, **kw)
            finally:
                parts[key] += time.perf_counter() - t0
        return call

    policy, stack, history = col.policy, collect.stack_steps, col.history.stack_trajectory
    col.policy, collect.stack_steps = timed(policy, "policy"), timed(stack, "stack")
    col.history.stack_trajectory = timed(history, "history")
    try:
        col.collect(horizon)
    finally:
        col.policy, collect.stack_steps = policy, stack
        del col.history.stack_trajectory  # back to the class's method
    return parts


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", default="cpu-curriculum", choices=sorted(PRESETS))
    ap.add_argument("--rounds", type=int, default=16, help="alternating rounds (>= 2)")
    args = ap.parse_args(argv)
    if args.rounds < 2:
        ap.error(f"--rounds {args.rounds} must be >= 2")
    torch.set_num_threads(1)
    cfg = preset(args.preset, env_kwargs=easy_env_kwargs(), device="cpu")
    tr = AmpTrainer(cfg)
    col = tr.collector
    if not isinstance(col, collect.RolloutCollector):
        raise SystemExit("collect_overhead.py needs in-process collection")
    stack_today = collect.stack_steps
    variants = {"today's": (col.policy, stack_today),
                "TensorDictModule": (tensordict_module_actor(tr.policy), lambda steps: torch.stack(steps, dim=1))}
    col.collect(cfg.horizon)  # warm-up: first resets, allocations
    res: dict[str, list] = {k: [] for k in variants}
    splits = []
    try:
        for r in range(args.rounds):
            for k in (list(variants) if r % 2 else list(variants)[::-1]):
                col.policy, collect.stack_steps = variants[k]
                t0 = time.perf_counter()
                col.collect(cfg.horizon)
                wall = time.perf_counter() - t0
                res[k].append((wall, col.env_seconds, wall - col.env_seconds))
            col.policy, collect.stack_steps = variants["today's"]
            splits.append(split_once(col, cfg.horizon))
    finally:
        collect.stack_steps = stack_today
    print(f"# preset {args.preset}, {cfg.num_envs} worlds x horizon {cfg.horizon}, {args.rounds} alternating rounds, "
          "load {:.1f} {:.1f} {:.1f}".format(*os.getloadavg()))
    for k, v in res.items():
        a = np.median(np.asarray(v), axis=0)
        print(f"{k:17s} collection median {a[0]:.3f} s: env step {a[1]:.3f} s, the rest {a[2]:.4f} s")
    med = {k: float(np.median([s[k] for s in splits])) for k in splits[0]}
    print("today's, the rest split (median s): " + ", ".join(f"{k} {v:.4f}" for k, v in med.items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())

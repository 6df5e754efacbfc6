"""Cost of per-world object dimensions (issue 3): expand()-written variants vs Batch.set_models.

Prints, for N worlds of a table carry: the reset time of all worlds and the step rate with one
shared geometry, with a pool of K dimension variants (per-world model fields, what the env uses),
and with one compiled model per world handed to ``Batch.set_models`` (the alternative).

    python benchmarks/object_variants.py [--worlds 64] [--variants 16] [--steps 100]
"""

from __future__ import annotations

import argparse
import time

import mujoco
import mujoco.batch
import numpy as np

from coohoi_envs.config import CarryConfig
from coohoi_envs.core import CarryCore
from coohoi_envs.objects import TableParams
from coohoi_envs.scene import build_scene


def _time(fn, repeat: int) -> float:
    t = time.perf_counter()
    for _ in range(repeat):
        fn()
    return (time.perf_counter() - t) / repeat


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--worlds", type=int, default=64)
    ap.add_argument("--variants", type=int, default=16)
    ap.add_argument("--steps", type=int, default=100)
    args = ap.parse_args()
    n = args.worlds
    act = np.zeros((n, 1, 28))
    print(f"{'setup':<34} {'build s':>8} {'reset ms':>9} {'env steps/s':>12}")
    for label, k in (("shared geometry", 1), (f"{args.variants} variants (expand)", args.variants)):
        t = time.perf_counter()
        core = CarryCore(CarryConfig(object="table", dimension_variants=k), num_worlds=n, seed=0)
        build = time.perf_counter() - t
        reset = _time(core.reset, 5)
        step = _time(lambda: core.step(act), args.steps)
        print(f"{label:<34} {build:>8.2f} {reset * 1e3:>9.1f} {n / step:>12.0f}")

    # the alternative: compile one model per world and hand them to set_models
    rng = np.random.default_rng(0)
    t = time.perf_counter()
    models = [build_scene(TableParams.sample(rng).build(), 1).model for _ in range(n)]
    compile_s = time.perf_counter() - t
    batch = mujoco.batch.Batch(models[0], n, nthread=2, persistent=True)
    t = time.perf_counter()
    batch.set_models(models)
    set_s = time.perf_counter() - t
    step = _time(lambda: batch.step(nstep=4, stage=mujoco.mjtStage.mjSTAGE_VEL), args.steps)
    print(f"{'set_models, one model per world':<34} {compile_s:>8.2f} {set_s * 1e3:>9.1f} {n / step:>12.0f}"
          "   (physics only; reset = set_models call; build = compiling the models)")


if __name__ == "__main__":
    main()

"""Do the episode starts stand by themselves? (docs/env.md "Task layouts and starts")

For each start type, N worlds start from it and hold the start pose with PD alone (actions =
``action_map().actions(initial joint angles)``, the "hold the start pose" reference controller)
for ``--seconds``. Printed per start type: % of worlds still up (no fall, SPEC §6) and, of the
worlds whose box started lifted (bottom ≥ 5 cm, SPEC §5), % whose box is still lifted.

    PYTHONPATH=$PWD python benchmarks/start_stability.py --worlds 64 --seconds 1
    PYTHONPATH=$PWD python benchmarks/start_stability.py --preset easy_aligned --seconds 10 --action-noise 0 0.01 0.055
    MUJOCO_GL=egl PYTHONPATH=$PWD python benchmarks/start_stability.py --pictures docs/images --starts default
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from coohoi_envs.config import PRESETS, START_TYPES  # noqa: E402
from coohoi_envs.scripted.start_stability import start_stability  # noqa: E402


def render_pictures(out: Path, size: int = 480) -> list[Path]:
    """One frame per start type (side view of world 0, easy_aligned layout) and of the aligned
    layout (agent, box and target in a line), as PNGs in ``out``. Needs MUJOCO_GL=egl headless."""
    import imageio.v3 as iio

    from coohoi_envs.core import CarryCore
    from coohoi_envs.config import CarryConfig
    from coohoi_envs.rendering.render import WorldRenderer
    from coohoi_envs.rotations import yaw_of

    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for start in START_TYPES:
        core = CarryCore(CarryConfig(**dict(PRESETS["easy_aligned"], start_mix={start: 1.0})), num_worlds=1, seed=1)
        core.reset()
        r = WorldRenderer(core, size, size)
        r.camera.azimuth = float(np.degrees(yaw_of(core._qpos[:1, 3:7])[0])) - 60.0  # from the agent's front right
        r.camera.elevation = -15.0
        r._aim = lambda r=r, core=core: _aim_close(r, core)
        paths.append(out / f"start_{start}.png")
        iio.imwrite(paths[-1], r.rgb())
        r.close()
    core = CarryCore(CarryConfig(**dict(PRESETS["easy_aligned"], agent_distance=(3.0, 3.0),
                                        target_distance=(3.0, 3.0))), num_worlds=1, seed=0)
    core.reset()
    r = WorldRenderer(core, size, size)
    r.camera.azimuth = float(np.degrees(yaw_of(core._qpos[:1, 3:7])[0])) + 90.0  # from the side of the line
    r.camera.elevation = -40.0
    r._aim = lambda r=r, core=core: _aim_line(r, core)
    paths.append(out / "start_aligned_layout.png")
    iio.imwrite(paths[-1], r.rgb())
    r.close()
    return paths


def _aim_close(r, core) -> None:
    """Look at the humanoid and its box from 3.4 m (the renderer's default frames the whole task)."""
    ix = core.idx
    mid = 0.5 * (r.data.xpos[ix.body[0, 0]] + r.data.xpos[ix.object_body])
    r.camera.lookat[:] = mid * np.array([1.0, 1.0, 0.0]) + np.array([0.0, 0.0, 0.75])
    r.camera.distance = 3.4


def _aim_line(r, core) -> None:
    """Look at the middle of agent, box and target, far enough for all three."""
    ix = core.idx
    pts = np.stack((r.data.xpos[ix.body[0, 0]], r.data.xpos[ix.object_body], core.target_pos[0]))
    r.camera.lookat[:] = pts.mean(axis=0) * np.array([1.0, 1.0, 0.0]) + np.array([0.0, 0.0, 0.4])
    r.camera.distance = float(np.ptp(pts[:, :2], axis=0).max()) * 1.5 + 2.0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--worlds", type=int, default=64)
    ap.add_argument("--seconds", type=float, default=1.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--starts", nargs="+", default=list(START_TYPES), choices=START_TYPES)
    ap.add_argument("--preset", default=None, choices=list(PRESETS),
                    help="a coohoi_envs.config.PRESETS name (default: the default config)")
    ap.add_argument("--reference-velocity-scale", type=float, default=None)
    ap.add_argument("--action-noise", type=float, nargs="+", default=[0.0], metavar="SIGMA",
                    help="Gaussian action noise std(s) around the held pose (exploration: AMP's 0.055)")
    ap.add_argument("--pictures", type=Path, default=None,
                    help="also render docs pictures (one per start type, the aligned layout) into this folder")
    args = ap.parse_args()
    if args.pictures is not None:
        for p in render_pictures(args.pictures):
            print(f"wrote {p}")
    config = {}
    if args.preset:
        config.update(PRESETS[args.preset])
        config.setdefault("mass", (2.0, 5.0))
    if args.reference_velocity_scale is not None:
        config["reference_velocity_scale"] = args.reference_velocity_scale
    print(f"hold the start pose for {args.seconds:g} s, {args.worlds} worlds, box 2-5 kg, seed {args.seed}"
          + (f", preset {args.preset}" if args.preset else "") + (f", {config}" if config else ""))
    print(f"| start type | action noise σ | % up at {args.seconds:g} s | mean s up | % box lifted at start "
          f"| % of those still lifted | % starts of that type | s |")
    print("|---|---|---|---|---|---|---|---|")
    for start in args.starts:
        for sigma in args.action_noise:
            t0 = time.perf_counter()
            r = start_stability(start, args.worlds, args.seconds, args.seed, action_noise=sigma, **config)
            kept = "–" if np.isnan(r["box_kept"]) else f"{100 * r['box_kept']:.0f}"
            print(f"| {start} | {sigma:g} | {100 * r['up']:.0f} | {r['seconds_up']:.2f} | {100 * r['lifted_at_start']:.0f} "
                  f"| {kept} | {100 * r['start_type_share']:.0f} | {time.perf_counter() - t0:.1f} |", flush=True)

if __name__ == "__main__":
    main()

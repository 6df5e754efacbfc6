"""PD-tracking figures of the bundled walk clips (docs/motions.md's table; issue 5).

Per walk: upright and following time over 4 s of open-loop PD tracking (``track_clip``), the
root's distance from the clip's at 3 s, following time at timesteps ×0.94 / 0.97 / 1.03 / 1.06
of 1/120 s, and how many of 16 *neighbour* gaits (every searched ``Gait`` field moved by
N(0, 1) × 2 % of its search range in benchmarks/gait_search.py, seed 0) follow for ≥ 3 s.

    python benchmarks/walk_tracking.py [walk_forward_fast ...]
"""

from __future__ import annotations

import argparse

import numpy as np

from coohoi_envs.motions import BUNDLED_DIR, MotionClip
from coohoi_envs.motions.generator import WALK_GAITS
from coohoi_envs.motions.tracking import track_clip, tracking_model
from gait_search import DURATION, following, gait_of, gait_vector, neighbour_offsets, space

SCALES = (0.94, 0.97, 1.03, 1.06)


def neighbours_following(name: str, n: int = 16, seed: int = 0) -> int:
    """How many of ``n`` neighbour gaits of the bundled walk follow for ≥ 3 s (nominal timestep)."""
    g = WALK_GAITS[name]
    flds, low, high = space(max(1.0, g.ramp_time) if g.ramp_time > 0 else 0.0)
    x = gait_vector(g, flds)
    model = [tracking_model()]
    return sum(following(gait_of(g, np.clip(x + o, low, high), flds), model)[0] >= 3.0
               for o in neighbour_offsets(np.random.default_rng(seed), n, low, high))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("names", nargs="*", help=f"walk clips (default: all of {', '.join(WALK_GAITS)})")
    args = ap.parse_args()
    unknown = set(args.names) - set(WALK_GAITS)
    if unknown:  # argparse's choices= refuses an empty nargs="*" list on Python 3.11
        ap.error(f"unknown walk clip(s) {sorted(unknown)}; choose from {sorted(WALK_GAITS)}")
    print("| clip | upright (s) | following (s) | root error at 3 s (m) | following, timestep "
          + " / ".join(f"×{s}" for s in SCALES) + " (s) | neighbours following ≥ 3 s |")
    for name in args.names or list(WALK_GAITS):
        clip = MotionClip.load(BUNDLED_DIR / f"{name}.npz")
        model = tracking_model()
        r = track_clip(clip, duration=DURATION, model=model)
        at3 = r["root_xy_error"][int(round(3.0 / model.opt.timestep)) - 1]
        scaled = [track_clip(clip, duration=DURATION, model=tracking_model(s / 120))["following_time"] for s in SCALES]
        print(f"| {name} | {r['upright_time']:.2f} | {r['following_time']:.2f} | {at3:.2f} | "
              + " / ".join(f"{s:.2f}" for s in scaled) + f" | {neighbours_following(name)}/16 |", flush=True)


if __name__ == "__main__":
    main()

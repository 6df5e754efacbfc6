"""What SPEC §5's reward pays a holding start for each way of ending it, by target distance.

A holding start has the box in the hands, lifted; its target lies straight ahead at distance D
from the box. Each row is a still end state scored per step with the env's own reward terms
(``coohoi_envs.terms.rewards``): keep holding the box where it is, drop it where it is, carry it
a fixed 0.75 m and drop it (session 11's traced policy), carry it to the target and keep holding
it, or place it there; and one moving state, half way to the target carrying it at v* (the
agent facing the target), against which "hold in place" is what stopping costs. The agent
stands at its stand point behind the box in every state (r_walk is then 1), hands on the grip
points while it holds (and after a put-down, unless it let go: each hand 0.3 m off its grip point).

    PYTHONPATH=$PWD python benchmarks/carry_incentive.py [--distances 0.3 0.5 1 2 3]
        [--face-weight W] [--carry-speed-weight W] [--face-done-near]   (SPEC §5's r_G: 0, 0, off)

It shows what the carry curriculum's first distance (0.2 of 1–3 m, targets 0.2–0.6 m away) asks
for: while the box is within 0.5 m of the target ("near"), r_lift and c_far pay in full whether
it is held or not, and a put-down pays c_put, so putting it down anywhere near pays more than
holding it, and a carry to the target gains little over a fixed step.
"""

from __future__ import annotations

import argparse

import numpy as np

from coohoi_envs.config import CarryConfig
from coohoi_envs.objects import make_object
from coohoi_envs.terms import rewards, terminations

LIFT_BOTTOM = 0.3  # m: the lifted box's lowest corner above the floor
LET_GO = 0.3  # m: each hand's distance from its grip point once it has let go
FIXED_CARRY = 0.75  # m: session 11's traced carry length before the drop


def end_state_reward(distance: float, box_x: float, lifted: bool, hands_on: bool,
                     cfg: CarryConfig = CarryConfig(), speed: float = 0.0, lift_bottom: float = LIFT_BOTTOM) -> dict:
    """Per-step r_G and its terms for an end state: box centre at ``box_x`` on the line to the
    target at ``distance`` (both from the box's start), ``lifted`` or resting, the hands on its
    grip points (``hands_on``) or let go; agent and box moving towards the target at ``speed``."""
    rest = make_object("box").rest_height  # scale 1: the easy config's 0.9-1.1 changes it by 10 %
    bottom = np.array(lift_bottom if lifted else 0.0)
    obj = np.array([box_x, 0.0, rest + bottom])
    target = np.array([distance, 0.0, rest])
    quat = np.array([1.0, 0.0, 0.0, 0.0])
    # the env's own predicates (SPEC §5), as reward_episodes composes them
    is_lifted = terminations.lifted(bottom, cfg.lift_threshold)
    near = terminations.near(obj, target, cfg.near_radius)
    placed = terminations.placed(obj, target, is_lifted, cfg.place_radius)
    # only the hands' offset from these points enters a term (r_held), so their place on the box is nominal
    grips = np.array([[box_x, 0.25, obj[2]], [box_x, -0.25, obj[2]]])
    hands = grips if hands_on else grips + np.array([[-LET_GO, 0.0, 0.0], [-LET_GO, 0.0, 0.0]])
    stand = np.array([box_x - 0.6, 0.0, 0.0])
    vel, heading = np.array([speed, 0.0, 0.0]), np.array([1.0, 0.0])
    r_walk = rewards.walk_reward(stand, vel, heading, stand, obj, is_lifted, cfg.target_speed)
    r_held = rewards.held_reward(hands, grips, placed, cfg.held_sharpness)
    r_lift = rewards.lift_reward(bottom, near, cfg.lift_height)
    r_carry = rewards.carry_reward(obj, target, quat, quat, is_lifted, cfg.near_radius)
    r_face = rewards.face_reward(stand, vel, heading, target, cfg.face_backward, near if cfg.face_done_near else None)
    r_speed = rewards.carry_speed_reward(obj, vel, target, is_lifted, near, cfg.target_speed)
    r_put = rewards.put_reward(obj, target, bottom, near)
    r_g = rewards.task_reward(r_walk, r_held, r_lift, r_carry, r_face, cfg.face_weight, cfg.task_weights,
                              r_speed, cfg.carry_speed_weight, r_put, cfg.put_weight)
    return {"r_G": float(r_g), "walk": float(r_walk), "held": float(r_held), "lift": float(r_lift),
            "carry": float(r_carry), "face": float(r_face), "speed": float(r_speed), "put": float(r_put),
            "near": bool(near)}


STATES = (  # name → (box_x, lifted, hands_on, moving at v*) for target distance d
    ("carrying at v*, half way", lambda d: (d / 2, True, True, True)),
    ("hold in place", lambda d: (0.0, True, True)),
    ("put down in place, hands on", lambda d: (0.0, False, True)),
    ("drop in place, let go", lambda d: (0.0, False, False)),
    (f"carry {FIXED_CARRY} m, put down", lambda d: (FIXED_CARRY, False, True)),
    ("carry to target, hold", lambda d: (d, True, True)),
    ("walk about at the target, holding", lambda d: (d, True, True, True)),
    ("placed at target", lambda d: (d, False, False)),
)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--distances", type=float, nargs="+", default=[0.3, 0.5, 1.0, 2.0, 3.0],
                    help="target distances from the box's start, m")
    ap.add_argument("--face-weight", type=float, default=0.0, help="r_face's weight (config face_weight)")
    ap.add_argument("--carry-speed-weight", type=float, default=0.0,
                    help="r_carry_speed's weight (config carry_speed_weight)")
    ap.add_argument("--put-weight", type=float, default=0.0, help="r_put's weight (config put_weight)")
    ap.add_argument("--lift-bottom", type=float, default=LIFT_BOTTOM,
                    help="the lifted box's lowest corner above the floor, m (a carry holds it 0.4-0.8 m up)")
    ap.add_argument("--face-done-near", action="store_true", help="r_face 1 near the target (config face_done_near)")
    args = ap.parse_args()
    bad = [d for d in args.distances if not np.isfinite(d) or d <= 0]
    if bad:
        ap.error(f"--distances must be positive metres, got {bad}")
    try:
        cfg = CarryConfig(face_weight=args.face_weight, carry_speed_weight=args.carry_speed_weight,
                          face_done_near=args.face_done_near, put_weight=args.put_weight)
    except ValueError as e:
        ap.error(str(e))
    print(f"per-step r_G of each end state, face_weight {cfg.face_weight:g}, carry_speed_weight "
          f"{cfg.carry_speed_weight:g}, put_weight {cfg.put_weight:g}, face_done_near {cfg.face_done_near}, lifted box "
          f"{args.lift_bottom:g} m up (terms walk / held / lift / carry / face / carry speed / put; * = box near the target)")
    print("| target distance m | " + " | ".join(name for name, _ in STATES) + " |")
    print("|---|" + "---|" * len(STATES))
    for d in args.distances:
        cells = []
        for _, state in STATES:
            box_x, lifted, hands_on, *moving = state(d)
            r = end_state_reward(d, box_x, lifted, hands_on, cfg, cfg.target_speed if moving else 0.0, args.lift_bottom)
            cells.append(f"{r['r_G']:.3f}{'*' if r['near'] else ''} ({r['walk']:.2f}/{r['held']:.2f}/"
                         f"{r['lift']:.2f}/{r['carry']:.2f}/{r['face']:.2f}/{r['speed']:.2f}/{r['put']:.2f})")
        print(f"| {d:g} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()

"""Upholstered seating: armchair (single carry) and sofa (long, cooperative) (SPEC §3).

Both are blocks: legs, a seat cushion, a backrest and two arms. The armchair faces +x (back at
-x, width along y); the sofa is long along x with its arms at the ±x ends (back at -y) so its
end handles fall on the (full-depth) arms. Handles span the arms' height band, where a squeeze holds.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from .base import ObjectAsset, Primitive, box_part, make_asset
from .params import ObjectParams

_LEG = 0.05  # square leg section, m


@dataclass(frozen=True)
class ArmchairParams(ObjectParams):
    """An armchair; ``depth`` along x (front at +x), ``width`` along y."""

    width: float = 0.7
    depth: float = 0.7
    seat_height: float = 0.42
    back_height: float = 0.85
    arm_height: float = 0.62
    arm_width: float = 0.1
    back_thickness: float = 0.12
    leg_height: float = 0.1
    mass: float = 12.0

    RANGES: ClassVar = {
        "width": (0.6, 0.82), "depth": (0.6, 0.82), "seat_height": (0.38, 0.46), "back_height": (0.75, 1.0),
        "arm_height": (0.55, 0.68), "arm_width": (0.06, 0.15), "back_thickness": (0.08, 0.16),
        "leg_height": (0.06, 0.15), "mass": (8.0, 18.0),
    }

    def __post_init__(self) -> None:
        self._check_positive()
        _check_seating(self, self.width - 2 * self.arm_width, self.depth - self.back_thickness)

    def build(self) -> ObjectAsset:
        W, D, lh, aw, bt = self.width, self.depth, self.leg_height, self.arm_width, self.back_thickness
        x0, x1, y0, y1 = -D / 2, D / 2, -W / 2, W / 2
        prims: list[Primitive] = [
            box_part((x0 + bt, y0 + aw, lh), (x1, y1 - aw, self.seat_height), "seat"),
            box_part((x0, y0, lh), (x0 + bt, y1, self.back_height), "back"),
            box_part((x0 + bt, y0, lh), (x1, y0 + aw, self.arm_height), "arm"),
            box_part((x0 + bt, y1 - aw, lh), (x1, y1, self.arm_height), "arm"),
        ]
        prims += _legs((x0, x1), (y0, y1), lh, n_along_x=2)
        return make_asset("armchair", prims, self.mass, grip_parts=("arm",), rgba=(0.30, 0.45, 0.62, 1.0))


@dataclass(frozen=True)
class SofaParams(ObjectParams):
    """A sofa long along x; ``depth`` along y (front at +y, back at -y).

    Depth is kept at most 0.8 m: the end handles squeeze across it, and the AMP humanoid's
    sphere hands span no more than that while reaching down to the arms.
    """

    length: float = 1.8
    depth: float = 0.7
    seat_height: float = 0.43
    back_height: float = 0.78
    arm_height: float = 0.6
    arm_width: float = 0.18
    back_thickness: float = 0.18
    leg_height: float = 0.08
    mass: float = 30.0

    RANGES: ClassVar = {
        "length": (1.5, 2.2), "depth": (0.65, 0.8), "seat_height": (0.38, 0.46), "back_height": (0.7, 0.9),
        "arm_height": (0.52, 0.68), "arm_width": (0.1, 0.25), "back_thickness": (0.12, 0.25),
        "leg_height": (0.05, 0.15), "mass": (20.0, 45.0),
    }

    def __post_init__(self) -> None:
        self._check_positive()
        self._require(self.length >= 1.5 * self.depth, "length", "a sofa is at least 1.5 x its depth long")
        _check_seating(self, self.length - 2 * self.arm_width, self.depth - self.back_thickness)

    def build(self) -> ObjectAsset:
        L, D, lh, aw, bt = self.length, self.depth, self.leg_height, self.arm_width, self.back_thickness
        x0, x1, y0, y1 = -L / 2, L / 2, -D / 2, D / 2
        prims: list[Primitive] = [
            box_part((x0 + aw, y0 + bt, lh), (x1 - aw, y1, self.seat_height), "seat"),
            box_part((x0 + aw, y0, lh), (x1 - aw, y0 + bt, self.back_height), "back"),
            # track arms: full depth, so an end carrier squeezes the arm alone, not the tall back
            box_part((x0, y0, lh), (x0 + aw, y1, self.arm_height), "arm"),
            box_part((x1 - aw, y0, lh), (x1, y1, self.arm_height), "arm"),
        ]
        prims += _legs((x0, x1), (y0, y1), lh, n_along_x=3)
        return make_asset("sofa", prims, self.mass, long=True, grip_parts=("arm",), rgba=(0.55, 0.30, 0.30, 1.0))


def _check_seating(p: ObjectParams, seat_span: float, seat_depth: float) -> None:
    p._require(seat_span >= 0.3, "arm_width", f"arms leave {seat_span:.2f} m of seat, need >= 0.3")
    p._require(seat_depth >= 0.3, "back_thickness", f"back leaves {seat_depth:.2f} m of seat depth, need >= 0.3")
    p._require(p.seat_height >= p.leg_height + 0.1, "seat_height", "needs >= 0.1 m of cushion above the legs")
    p._require(p.arm_height > p.seat_height + 0.05, "arm_height", "arms must rise >= 0.05 m above the seat")
    p._require(p.back_height > p.arm_height + 0.05, "back_height", "the back must rise >= 0.05 m above the arms")


def _legs(xs: tuple[float, float], ys: tuple[float, float], height: float, n_along_x: int) -> list[Primitive]:
    """Square legs under the corners (and evenly between them along x for long pieces)."""
    out = []
    for i in range(n_along_x):
        f = i / (n_along_x - 1)
        x = xs[0] + f * (xs[1] - xs[0] - _LEG)
        for y in (ys[0], ys[1] - _LEG):
            out.append(box_part((x, y, 0.0), (x + _LEG, y + _LEG, height), "leg"))
    return out

"""Single-carry furniture: table and high stool (SPEC §3), procedural from a few dimensions.

Built in a floor frame (z = 0 on the floor) and re-centred on the bounding box by
``make_asset``. Handles span the height band of the part a squeeze holds (tabletop, seat).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .base import ObjectAsset, Primitive, box_part, capsule_between, make_asset
from .params import ObjectParams


@dataclass(frozen=True)
class TableParams(ObjectParams):
    """A four-legged side/coffee table with an apron; length along x, width along y.

    Small enough that one humanoid squeezes the top from any side (≤ 0.9 m across).
    """

    length: float = 0.75
    width: float = 0.55
    height: float = 0.72
    top_thickness: float = 0.04
    leg_width: float = 0.05
    leg_inset: float = 0.04
    apron_height: float = 0.08
    mass: float = 8.0

    RANGES: ClassVar = {
        "length": (0.6, 0.9), "width": (0.45, 0.7), "height": (0.5, 0.78), "top_thickness": (0.025, 0.05),
        "leg_width": (0.035, 0.06), "leg_inset": (0.02, 0.06), "apron_height": (0.05, 0.1), "mass": (5.0, 13.0),
    }

    def __post_init__(self) -> None:
        self._check_positive()
        self._require(2 * (self.leg_inset + self.leg_width) < min(self.length, self.width) - 0.1, "leg_inset",
                      "legs (inset + width) leave no room under the top")
        self._require(self.top_thickness + self.apron_height < self.height - 0.1, "apron_height",
                      "top + apron leave no leg below them")

    def build(self) -> ObjectAsset:
        L, W, H, t = self.length, self.width, self.height, self.top_thickness
        lw, inset, ah = self.leg_width, self.leg_inset, self.apron_height
        prims: list[Primitive] = [box_part((-L / 2, -W / 2, H - t), (L / 2, W / 2, H), "top")]
        ox, oy = L / 2 - inset, W / 2 - inset  # outer faces of the leg frame
        for sx in (-1, 1):
            for sy in (-1, 1):
                lo = (sx * ox - (lw if sx > 0 else 0), sy * oy - (lw if sy > 0 else 0), 0.0)
                prims.append(box_part(lo, (lo[0] + lw, lo[1] + lw, H - t), "leg"))
        at = 0.02  # apron board thickness, flush with the legs' outer faces
        for s in (-1, 1):
            prims.append(box_part((-ox + lw, s * oy - (at if s > 0 else 0), H - t - ah),
                                  (ox - lw, s * oy + (0 if s > 0 else at), H - t), "apron"))
            prims.append(box_part((s * ox - (at if s > 0 else 0), -oy + lw, H - t - ah),
                                  (s * ox + (0 if s > 0 else at), oy - lw, H - t), "apron"))
        return make_asset("table", prims, self.mass, grip_parts=("top",), rgba=(0.62, 0.45, 0.28, 1.0))


@dataclass(frozen=True)
class HighStoolParams(ObjectParams):
    """A bar stool: round seat on four splayed round legs joined by a footrest ring of rungs."""

    seat_radius: float = 0.18
    seat_thickness: float = 0.04
    height: float = 0.72  # seat top above the floor
    leg_radius: float = 0.015
    leg_splay: float = 0.05  # how much farther out a foot is than the top of its leg
    footrest_height: float = 0.28
    mass: float = 5.0

    RANGES: ClassVar = {
        "seat_radius": (0.15, 0.21), "seat_thickness": (0.03, 0.06), "height": (0.62, 0.82),
        "leg_radius": (0.012, 0.02), "leg_splay": (0.0, 0.08), "footrest_height": (0.22, 0.35),
        "mass": (3.0, 8.0),
    }

    def __post_init__(self) -> None:
        self._check_positive()
        self._require(self.height > 0.3 + self.seat_thickness, "height", "a high stool is taller than 0.3 m + seat")
        self._require(self.footrest_height < self.height - self.seat_thickness - 0.1, "footrest_height",
                      "the footrest must sit below the seat")
        self._require(self.leg_radius < 0.2 * self.seat_radius, "leg_radius", "legs thicker than 20% of the seat radius")

    def build(self) -> ObjectAsset:
        r, t, H, lr = self.seat_radius, self.seat_thickness, self.height, self.leg_radius
        seat = Primitive("cylinder", (r, t / 2), (0.0, 0.0, H - t / 2), part="seat")
        top_r, foot_r = 0.72 * r, 0.72 * r + self.leg_splay
        angles = np.pi / 4 + 0.5 * np.pi * np.arange(4)
        prims: list[Primitive] = [seat]
        ends = []
        for a in angles:
            d = np.array([np.cos(a), np.sin(a), 0.0])
            p_top = d * top_r + np.array([0, 0, H - t])
            p_foot = d * foot_r + np.array([0, 0, lr])  # the capsule's end cap touches the floor
            ends.append((p_foot, p_top))
            prims.append(capsule_between(p_foot, p_top, lr, "leg"))
        f = (self.footrest_height - lr) / (H - t - lr)
        ring = [p0 + f * (p1 - p0) for p0, p1 in ends]
        for i in range(4):
            prims.append(capsule_between(ring[i], ring[(i + 1) % 4], 0.8 * lr, "footrest"))
        return make_asset("high_stool", prims, self.mass, grip_parts=("seat",), rgba=(0.35, 0.36, 0.40, 1.0))

"""Boxes: the single-agent cube and the cooperative long box (SPEC §3)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from .base import ObjectAsset, Primitive, make_asset
from .params import ObjectParams

# Boxes are gripped on the upper half of their side faces, where people squeeze a box to lift it
# and where the bundled pick-up / carry clips put the hands (0.16 m above a 0.5 m box's centre).
# With the full face the grip points sat at the centre, 0.16 m below the clips' hands: a holding
# start began with r_held 0.88 and "gripped" false, and a lift had to squat 0.16 m deeper.
BOX_GRIP_BAND = (0.5, 1.0)


class _SizedParams(ObjectParams):
    """Sampling for classes whose dimensions are one ``size`` tuple (length, width, height)."""

    SIZE_RANGES: ClassVar[tuple[tuple[float, float], ...]] = ()
    MASS_RANGE: ClassVar[tuple[float, float]] = (1.0, 1.0)

    @classmethod
    def sample(cls, rng: np.random.Generator | int | None = None, **fixed: Any):
        rng = np.random.default_rng(rng)
        unknown = sorted(set(fixed) - {"size", "mass"})
        if unknown:
            raise ValueError(f"{cls.__name__}.sample: unknown field(s) {unknown}; known: ['mass', 'size']")
        size = fixed.get("size", tuple(float(rng.uniform(lo, hi)) for lo, hi in cls.SIZE_RANGES))
        mass = fixed.get("mass", float(rng.uniform(*cls.MASS_RANGE)))
        return cls(size=tuple(size), mass=mass)

    def _check_size(self) -> None:
        if len(self.size) != 3:
            raise ValueError(f"{type(self).__name__}.size={self.size!r} must be (length, width, height)")
        self._check_positive()


@dataclass(frozen=True)
class BoxParams(_SizedParams):
    """A solid box; ``size`` is full length × width × height in metres at scale 1."""

    size: tuple[float, float, float] = (0.5, 0.5, 0.5)
    mass: float = 10.0

    SIZE_RANGES: ClassVar = ((0.4, 0.6), (0.4, 0.6), (0.4, 0.6))
    MASS_RANGE: ClassVar = (2.0, 13.0)  # SPEC §3 single-agent box mass

    def __post_init__(self) -> None:
        self._check_size()

    def build(self) -> ObjectAsset:
        half = 0.5 * np.asarray(self.size, dtype=np.float64)
        return make_asset("box", [Primitive("box", tuple(half), part="body")], self.mass, grip_band=BOX_GRIP_BAND)


@dataclass(frozen=True)
class LongBoxParams(_SizedParams):
    """A long box carried from its two ends (the paper's 2-agent object), or by 4 from its sides."""

    size: tuple[float, float, float] = (2.0, 0.5, 0.5)
    mass: float = 25.0

    SIZE_RANGES: ClassVar = ((1.6, 2.4), (0.4, 0.6), (0.4, 0.6))
    MASS_RANGE: ClassVar = (15.0, 40.0)  # SPEC §3 two-agent long box mass

    def __post_init__(self) -> None:
        self._check_size()
        if self.size[0] < self.size[1]:
            raise ValueError(f"LongBoxParams.size={self.size}: must be longest along x (length >= width)")

    def build(self) -> ObjectAsset:
        half = 0.5 * np.asarray(self.size, dtype=np.float64)
        return make_asset("long_box", [Primitive("box", tuple(half), part="body")], self.mass, long=True,
                          grip_band=BOX_GRIP_BAND, rgba=(0.55, 0.42, 0.30, 1.0))

"""Shared behaviour of the parametric object dataclasses: ranges, sampling, validation."""

from __future__ import annotations

import dataclasses
import math
from typing import Any, ClassVar, TypeVar

import numpy as np

P = TypeVar("P", bound="ObjectParams")


class ObjectParams:
    """Mixin for frozen dataclasses of object dimensions (metres) and mass (kg).

    ``RANGES`` holds the realistic range of each numeric field; ``sample`` draws every field
    uniformly from its range (fields given as keywords stay fixed). Construction checks that
    every numeric field is finite and positive; subclasses add geometric consistency checks.
    """

    RANGES: ClassVar[dict[str, tuple[float, float]]] = {}

    @classmethod
    def sample(cls: type[P], rng: np.random.Generator | int | None = None, **fixed: Any) -> P:
        """Dimensions drawn uniformly from ``RANGES``; ``fixed`` keywords override draws."""
        rng = np.random.default_rng(rng)
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(fixed) - names)
        if unknown:
            raise ValueError(f"{cls.__name__}.sample: unknown field(s) {unknown}; known: {sorted(names)}")
        values = {k: float(rng.uniform(lo, hi)) for k, (lo, hi) in cls.RANGES.items() if k not in fixed}
        return cls(**values, **fixed)

    def _check_positive(self) -> None:
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            vals = v if isinstance(v, tuple) else (v,)
            for x in vals:
                if isinstance(x, (int, float)) and not (math.isfinite(x) and x > 0):
                    raise ValueError(f"{type(self).__name__}.{f.name}={v!r} must be finite and > 0")

    def _require(self, ok: bool, field: str, why: str) -> None:
        if not ok:
            raise ValueError(f"{type(self).__name__}.{field}={getattr(self, field)!r}: {why}")

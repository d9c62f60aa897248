"""Telling a glitch from a relocation: a run of rejected fixes that agree with each other.

A gate rejects a fix far from the prediction. One such fix is a glitch; several in a row that
each lie where the previous one (carried forward by its own velocity) says they should are a
target that really is elsewhere, and the filter should restart there. Scattered rejections
restart the count, so noise alone never moves an estimate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class _Rejected:
    t_s: float
    x_m: float
    y_m: float
    vx_mps: float
    vy_mps: float


class JumpStreak:
    """Counts consecutive, mutually consistent rejected fixes."""

    def __init__(self, consistency_m: float):
        self.consistency_m = consistency_m
        self.count = 0
        self._last: _Rejected | None = None

    def clear(self) -> None:
        self.count = 0
        self._last = None

    def add(
        self, t_s: float, x_m: float, y_m: float, velocity_mps: tuple[float, float] | None
    ) -> int:
        """Record one rejected fix; returns the length of the consistent run it extends."""
        vx, vy = velocity_mps if velocity_mps is not None else (0.0, 0.0)
        last = self._last
        if last is None:
            self.count = 1
        else:
            dt = max(0.0, t_s - last.t_s)
            miss = math.hypot(x_m - (last.x_m + last.vx_mps * dt),
                              y_m - (last.y_m + last.vy_mps * dt))
            self.count = self.count + 1 if miss <= self.consistency_m else 1
        self._last = _Rejected(t_s, x_m, y_m, vx, vy)
        return self.count

"""Closest point of approach between two constant-velocity craft, in local ENU metres.

With relative position r = other - own and relative velocity w = v_other - v_own, the range
|r + w t| is smallest at t* = -(r . w) / |w|^2. A negative t* means the craft are already
opening: the closest approach is behind them, so the CPA reported is the current range (the
nearest they will be from now on) while TCPA stays negative to say "diverging".
"""

from __future__ import annotations

import math
from collections.abc import Sequence


def _pair(name: str, value: Sequence[float]) -> tuple[float, float]:
    try:
        a, b = float(value[0]), float(value[1])
    except (TypeError, ValueError, IndexError):
        raise ValueError(f"{name} must be an (x, y) pair of numbers, got {value!r}") from None
    if not (math.isfinite(a) and math.isfinite(b)):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return a, b


def cpa_tcpa(
    own_xy_m: Sequence[float],
    own_v_mps: Sequence[float],
    other_xy_m: Sequence[float],
    other_v_mps: Sequence[float],
) -> tuple[float, float]:
    """(CPA distance m, TCPA s) of `other` relative to `own`; see the module docstring."""
    ox, oy = _pair("own_xy_m", own_xy_m)
    ovx, ovy = _pair("own_v_mps", own_v_mps)
    tx, ty = _pair("other_xy_m", other_xy_m)
    tvx, tvy = _pair("other_v_mps", other_v_mps)
    rx, ry = tx - ox, ty - oy
    wx, wy = tvx - ovx, tvy - ovy
    range_m = math.hypot(rx, ry)
    w2 = wx * wx + wy * wy
    if w2 == 0.0:  # equal velocities: the range never changes, so the closest is now
        return range_m, 0.0
    tcpa_s = -(rx * wx + ry * wy) / w2
    if not math.isfinite(tcpa_s):  # a relative speed so small that t* overflows
        return range_m, 0.0
    if tcpa_s < 0.0:
        return range_m, tcpa_s
    return math.hypot(rx + wx * tcpa_s, ry + wy * tcpa_s), tcpa_s

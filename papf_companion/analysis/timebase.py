"""Vehicle time for every message, from the vehicle's own `time_boot_ms`.

A tlog stamps each record with the ground station's wall clock when it arrived; the vehicle
runs on its own clock, and a simulator may run it 10 or 25 times faster than the wall clock.
Guidance happens on the vehicle's clock (the guided timeout, turn rates, delays), so analysis
times everything by it: a message that carries the vehicle's `time_boot_ms` (ATTITUDE,
GLOBAL_POSITION_INT, SYSTEM_TIME) is timed exactly; any other message (heartbeats,
commands from a companion, AIS reports) is placed by its position in the log between the timed
messages around it, which is immune to bursty arrival and to the damaged timestamps a bad
record can leave. A reboot (boot time going back) continues the clock from where it was.
Without any vehicle-timed message, tlog wall time from the first record is used instead.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

REBOOT_JUMP_S = 5.0
"""Boot time going back by more than this is a reboot; less is reordering and is clamped."""
MAX_REBOOT_WALL_S = 3600.0
"""A reboot longer than this in tlog time is a damaged timestamp; it adds no time."""
TIMED_TYPES = ("ATTITUDE", "GLOBAL_POSITION_INT", "SYSTEM_TIME")


@dataclass(frozen=True)
class TimeBase:
    """Maps a message's index in the log to vehicle seconds (`t_s`)."""

    index: np.ndarray
    t_s: np.ndarray
    vehicle_clock: bool
    reboots: int
    vehicle_per_wall: float | None
    """Vehicle seconds per wall second (about 1 for a real vehicle, >1 for a fast simulator)."""

    def at(self, msgs: Sequence[Any]) -> np.ndarray:
        """Vehicle seconds for each message (by its `_index`)."""
        if not msgs:
            return np.zeros(0)
        idx = np.fromiter((m._index for m in msgs), dtype=float, count=len(msgs))
        return self.at_index(idx)

    def at_index(self, idx: np.ndarray) -> np.ndarray:
        if self.index.size == 0:
            return np.zeros(len(idx))
        return np.interp(idx, self.index, self.t_s)


def _wall_base(stamped: Sequence[Any]) -> TimeBase:
    """Tlog wall time from the first record, clamped so it never runs backwards."""
    if not stamped:
        return TimeBase(np.zeros(0), np.zeros(0), False, 0, None)
    idx = np.array([m._index for m in stamped], dtype=float)
    wall = np.array([m._timestamp for m in stamped], dtype=float)
    order = np.argsort(idx, kind="stable")
    idx, wall = idx[order], wall[order]
    good = np.isfinite(wall)
    if not good.any():
        return TimeBase(idx, np.zeros(len(idx)), False, 0, None)
    wall = np.where(good, wall, wall[good][0])
    t = np.maximum.accumulate(wall - wall[0])
    return TimeBase(idx, t, False, 0, None)


def build_timebase(timed: Sequence[Any], everything: Sequence[Any]) -> TimeBase:
    """The vehicle clock from `timed` (the vehicle's messages with `time_boot_ms`).

    `everything` (all decoded messages) is only used when nothing in the log is vehicle-timed.
    """
    if not timed:
        return _wall_base(everything)
    msgs = sorted(timed, key=lambda m: m._index)
    idx = np.array([m._index for m in msgs], dtype=float)
    boot = np.array([m.time_boot_ms for m in msgs], dtype=float) / 1000.0
    wall = np.array([m._timestamp for m in msgs], dtype=float)
    t = np.empty_like(boot)
    offset, reboots, high = 0.0, 0, boot[0]
    seg_start = 0
    rates: list[float] = []
    t[0] = boot[0]
    for i in range(1, len(boot)):
        if boot[i] < high - REBOOT_JUMP_S:
            reboots += 1
            seg_rate = _rate(boot[seg_start:i], wall[seg_start:i])
            rates.extend(seg_rate)
            seg_start = i
            # Carry on across the reboot by the wall time it took, at the last boot's rate.
            gap_s = float(wall[i] - wall[i - 1]) if np.isfinite(wall[i] - wall[i - 1]) else 0.0
            gap_s = min(max(gap_s, 0.0), MAX_REBOOT_WALL_S)
            offset = t[i - 1] + gap_s * (seg_rate[0] if seg_rate else 1.0) - boot[i]
            high = boot[i]
        high = max(high, boot[i])
        t[i] = max(boot[i] + offset, t[i - 1])
    rates.extend(_rate(boot[seg_start:], wall[seg_start:]))
    rate = float(np.median(rates)) if rates else None
    return TimeBase(idx, t, True, reboots, rate)


def _rate(boot: np.ndarray, wall: np.ndarray) -> list[float]:
    """Vehicle seconds per wall second over one boot, if it spans enough of both."""
    ok = np.isfinite(wall)
    if ok.sum() < 2:
        return []
    b, w = boot[ok], wall[ok]
    dw, db = float(w[-1] - w[0]), float(b[-1] - b[0])
    if dw <= 0.5 or db <= 0.5:
        return []
    return [db / dw]

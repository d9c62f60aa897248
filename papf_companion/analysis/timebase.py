"""Vehicle time for every message, from the vehicle's own `time_boot_ms`, checked against the tlog.

A tlog stamps each record with the ground station's wall clock when it arrived; the vehicle
runs on its own clock, and a simulator may run it 10 or 25 times faster than the wall clock.
Guidance happens on the vehicle's clock (the guided timeout, turn rates, delays), so analysis
times everything by it: a message that carries the vehicle's `time_boot_ms` (ATTITUDE,
GLOBAL_POSITION_INT, SYSTEM_TIME) is timed exactly; any other message (heartbeats,
commands from a companion, AIS reports) is placed by its position in the log between the timed
messages around it, which is immune to bursty arrival and to the damaged timestamps a bad
record can leave. Without any vehicle-timed message, tlog wall time from the first record is
used instead.

Each clock is checked against the other, because either can be wrong on its own:

- an outlier, a few timed messages whose boot time leaves the others' and comes back (one
  corrupted ATTITUDE saying 46 days), is dropped: its messages are placed by log position;
- boot time going back for good is a reboot; going forward by more than the wall clock allows
  (at the log's rate) is a vehicle clock jump. Both continue the clock across by the wall time
  they took, so no duration swallows them;
- a wall-clock step the vehicle clock does not show (a ground station's clock set by NTP) is
  listed, so that link gaps do not count it as silence.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

REBOOT_JUMP_S = 5.0
"""Boot time going back by more than this is a reboot; less is reordering and is clamped."""
JUMP_S = 5.0
"""Boot time may run ahead of the wall clock (at the log's rate) by this much before the step
is a jump: arrival in bursts moves the wall stamps by far less."""
RATE_TOLERANCE = 2.0
"""A boot-time step may be up to this many times the wall step at the log's rate."""
MAX_OUTLIER_RUN = 5
"""At most this many consecutive timed messages can be outliers; a longer run is the clock."""
MAX_REBOOT_WALL_S = 3600.0
"""A reboot or jump longer than this in tlog time is a damaged timestamp; it adds no time."""
RATE_WINDOW_S = 2.0
"""The vehicle clock's rate is the median over stretches of at least this much wall time."""
WALL_STEP_S = 2.0
"""A wall-clock step exceeding the vehicle's step (at the log's rate) by more is a clock step."""
SILENCE_S = 1.0
"""Wall time between two consecutive timed messages beyond which messages between them are
placed by their stamps, not their position in the log."""
TIMED_TYPES = ("ATTITUDE", "GLOBAL_POSITION_INT", "SYSTEM_TIME")


@dataclass(frozen=True)
class ClockStep:
    """A step of one clock between two consecutive vehicle-timed messages the other lacks."""

    prev_index: int
    """Log index of the timed message before the step."""
    index: int
    """Log index of the timed message after it."""
    start_wall_s: float
    """Wall stamp before the step."""
    wall_s: float
    vehicle_s: float
    excess_wall_s: float
    """Wall seconds the step has beyond what the vehicle clock shows (negative: went back)."""


@dataclass(frozen=True)
class TimeBase:
    """Maps a message's index in the log to vehicle seconds (`t_s`)."""

    index: np.ndarray
    t_s: np.ndarray
    vehicle_clock: bool
    reboots: int
    vehicle_per_wall: float | None
    """Vehicle seconds per wall second (about 1 for a real vehicle, >1 for a fast simulator)."""
    outliers: int = 0
    """Timed messages whose boot time the others and the wall clock contradict (dropped)."""
    vehicle_jumps: tuple[ClockStep, ...] = ()
    """Forward boot-time steps the wall clock does not show (bridged, not counted as time)."""
    wall_steps: tuple[ClockStep, ...] = ()
    """Wall-clock steps the vehicle clock does not show."""
    wall_s: np.ndarray | None = None
    """The timed messages' tlog stamps (None when the base is the wall clock itself)."""

    def at(self, msgs: Sequence[Any]) -> np.ndarray:
        """Vehicle seconds for each message (by its `_index`, and its stamp across a silence)."""
        if not msgs:
            return np.zeros(0)
        idx = np.fromiter((m._index for m in msgs), dtype=float, count=len(msgs))
        wall = np.fromiter((np.nan if m._timestamp is None else m._timestamp for m in msgs),
                           dtype=float, count=len(msgs))
        return self.at_index(idx, wall)

    def at_index(self, idx: np.ndarray, wall_s: np.ndarray | None = None) -> np.ndarray:
        """Vehicle seconds at log positions; with their stamps, placed by them in a silence.

        Between two timed messages close in wall time, an untimed one is placed by its
        position in the log. Across a silence (more than `SILENCE_S` of wall time between
        them) position says nothing: a heartbeat just after a 30 s link loss would be put 15 s
        into it. There it is placed by its stamp between theirs, when the stamp lies between.
        """
        if self.index.size == 0:
            return np.zeros(len(idx))
        t = np.interp(idx, self.index, self.t_s)
        if wall_s is None or self.wall_s is None or self.index.size < 2:
            return t
        b = np.clip(np.searchsorted(self.index, idx, side="right"), 1, self.index.size - 1)
        a = b - 1
        wa, wb = self.wall_s[a], self.wall_s[b]
        with np.errstate(invalid="ignore"):
            place = ((idx > self.index[a]) & (idx < self.index[b]) & (wb - wa > SILENCE_S)
                     & (wall_s >= wa) & (wall_s <= wb))
        if place.any():
            share = (wall_s[place] - wa[place]) / (wb[place] - wa[place])
            t[place] = self.t_s[a][place] + share * (self.t_s[b][place] - self.t_s[a][place])
        return t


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


def window_rate(boot_s: np.ndarray, wall_s: np.ndarray) -> float | None:
    """Vehicle seconds per wall second: the median over consecutive stretches of >= 2 s wall.

    A median, so a reboot, a jump, an outlier or a wall-clock step spoils only the one or two
    stretches it falls in; stretches where either clock went back are left out.
    """
    ok = np.isfinite(wall_s)
    b, w = boot_s[ok], wall_s[ok]
    ratios: list[float] = []
    start = 0
    for i in range(1, len(b)):
        dw = w[i] - w[start]
        if dw < 0.0:
            start = i
        elif dw >= RATE_WINDOW_S:
            db = b[i] - b[start]
            if db > 0.0:
                ratios.append(float(db / dw))
            start = i
    return float(np.median(ratios)) if ratios else None


def _consistent(d_boot_s: float, d_wall_s: float, rate: float) -> bool:
    """Could the vehicle clock have moved by d_boot_s while the wall clock moved by d_wall_s?"""
    wall = d_wall_s if d_wall_s > 0.0 else 0.0  # NaN and negative allow nothing
    return -REBOOT_JUMP_S <= d_boot_s <= JUMP_S + RATE_TOLERANCE * rate * wall


def _agrees_ahead(boot: np.ndarray, wall: np.ndarray, i: int, rate: float) -> bool:
    """Sample i agrees with most of the next few (a first sample must not be an outlier)."""
    ahead = range(i + 1, min(i + 1 + MAX_OUTLIER_RUN, len(boot)))
    votes = [_consistent(boot[j] - boot[i], wall[j] - wall[i], rate) for j in ahead]
    return not votes or sum(votes) * 2 > len(votes)


def drop_outliers(boot: np.ndarray, wall: np.ndarray, rate: float) -> np.ndarray:
    """Which samples to keep: a short run that leaves the clock and comes back is dropped."""
    n = len(boot)
    keep = np.ones(n, dtype=bool)
    start = 0
    while start < min(n - 1, MAX_OUTLIER_RUN) and not _agrees_ahead(boot, wall, start, rate):
        start += 1
    keep[:start] = False
    k, i = start, start + 1
    while i < n:
        if _consistent(boot[i] - boot[k], wall[i] - wall[k], rate):
            k, i = i, i + 1
            continue
        last = min(i + 1 + MAX_OUTLIER_RUN, n)
        back = next((j for j in range(i + 1, last)
                     if _consistent(boot[j] - boot[k], wall[j] - wall[k], rate)), None)
        if back is None and n - i < MAX_OUTLIER_RUN:
            keep[i:] = False  # too few samples after the jump to call it the clock
            break
        if back is not None:
            keep[i:back] = False
            k, i = back, back + 1
        else:
            k, i = i, i + 1  # the clock stays where it went: a reboot or a jump
    return keep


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
    keep = drop_outliers(boot, wall, window_rate(boot, wall) or 1.0)
    idx, boot, wall = idx[keep], boot[keep], wall[keep]
    rate = window_rate(boot, wall)
    r = rate or 1.0
    t = np.empty_like(boot)
    t[0] = boot[0]
    offset, reboots, high = 0.0, 0, boot[0]
    jumps: list[ClockStep] = []
    steps: list[tuple[int, ClockStep]] = []
    for i in range(1, len(boot)):
        db = float(boot[i] - boot[i - 1])
        dw = float(wall[i] - wall[i - 1])
        dw_ok = dw if np.isfinite(dw) else 0.0
        back = boot[i] < high - REBOOT_JUMP_S
        ahead = db > JUMP_S + RATE_TOLERANCE * r * max(dw_ok, 0.0)
        if back or ahead:
            if back:
                reboots += 1
            else:
                jumps.append(ClockStep(int(idx[i - 1]), int(idx[i]), float(wall[i - 1]), dw_ok,
                                       db, 0.0))
            # Carry on across by the wall time it took, at the log's rate.
            gap_s = min(max(dw_ok, 0.0), MAX_REBOOT_WALL_S)
            offset = t[i - 1] + gap_s * r - boot[i]
            high = boot[i]
        elif abs(dw_ok - max(db, 0.0) / r) > WALL_STEP_S and (dw_ok < 0.0 or db < 0.5 * r * dw_ok):
            steps.append((i, ClockStep(int(idx[i - 1]), int(idx[i]), float(wall[i - 1]), dw_ok,
                                       db, dw_ok - max(db, 0.0) / r)))
        high = max(high, boot[i])
        t[i] = max(boot[i] + offset, t[i - 1])
    return TimeBase(idx, t, True, reboots, rate, int((~keep).sum()), tuple(jumps),
                    _without_returns(steps), wall)


def _without_returns(steps: list[tuple[int, ClockStep]]) -> tuple[ClockStep, ...]:
    """Wall steps less those undone within a few samples: damaged stamps, not a clock set."""
    out: list[tuple[int, ClockStep]] = []
    for sample, step in steps:
        if out:
            prev_sample, prev = out[-1]
            undone = abs(prev.excess_wall_s + step.excess_wall_s) <= WALL_STEP_S
            if undone and sample - prev_sample <= MAX_OUTLIER_RUN:
                out.pop()
                continue
        out.append((sample, step))
    return tuple(step for _, step in out)

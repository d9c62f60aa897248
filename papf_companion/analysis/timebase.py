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
- a re-sent block, timed messages whose boot time goes back below what the clock has already
  shown while the wall clock runs on, after which the clock carries on where it was, is
  dropped too: placed at the newer time it arrived, its older samples would fake turn rates;
- boot time going back for good is a reboot; going forward by more than the wall clock allows
  (at the log's rate) is a vehicle clock jump. Both continue the clock across by the wall time
  they took, so no duration swallows them;
- a wall-clock step the vehicle clock does not show (a ground station's clock set by NTP) is
  listed, so that link gaps do not count it as silence.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from papf_companion.analysis.clock_checks import (
    MAX_OUTLIER_RUN,
    REBOOT_JUMP_S,
    WALL_STEP_S,
    allowed_s,
    drop_outliers,
    drop_resent,
    window_rate,
)

MAX_REBOOT_WALL_S = 3600.0
"""A reboot or jump longer than this in tlog time is a damaged timestamp; it adds no time."""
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
    resent: int = 0
    """Timed messages whose boot time went back to what the clock had already shown (dropped)."""
    dropped_index: np.ndarray = field(default_factory=lambda: np.zeros(0))
    """Log indices of the timed messages left out of the clock (outliers and re-sent ones),
    sorted: their values are left out of the series too."""

    reboot_t_s: tuple[float, ...] = ()
    """Vehicle time at each reboot (where the continued clock picks up after it)."""

    def kept(self, msgs: Sequence[Any]) -> np.ndarray:
        """Which of `msgs` the clock analysis kept (False for its outliers and re-sent ones)."""
        if not msgs or self.dropped_index.size == 0:
            return np.ones(len(msgs), dtype=bool)
        idx = np.fromiter((m._index for m in msgs), dtype=float, count=len(msgs))
        return ~np.isin(idx, self.dropped_index)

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
        if wall_s is None or self.wall_s is None:
            return t
        self._beyond_ends(idx, wall_s, t)
        if self.index.size < 2:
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


    def _beyond_ends(self, idx: np.ndarray, wall_s: np.ndarray, t: np.ndarray) -> None:
        """Before the first timed message and after the last, place by the stamp's distance.

        Heartbeats logged before the vehicle's first timed message (a vehicle initialising)
        are not all at its time: they are as far before it as their stamps say, at the log's
        rate (never before boot, never further than a plausible silence).
        """
        rate = self.vehicle_per_wall or 1.0
        for side, edge in ((idx < self.index[0], 0), (idx > self.index[-1], -1)):
            if not side.any():
                continue
            with np.errstate(invalid="ignore"):
                d_wall = wall_s[side] - self.wall_s[edge]
                ok = np.isfinite(d_wall) & (np.abs(d_wall) <= MAX_REBOOT_WALL_S)
                ok &= d_wall <= 0.0 if edge == 0 else d_wall >= 0.0
            placed = self.t_s[edge] + np.where(ok, d_wall, 0.0) * rate
            t[side] = np.maximum(placed, 0.0) if edge == 0 and self.t_s[0] >= 0.0 else placed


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
    keep = drop_outliers(boot, wall, window_rate(boot, wall) or 1.0)
    outliers = int((~keep).sum())
    # Each type's own samples: across types a few ms of disorder is normal (each message is
    # stamped when it is built), within one type the boot time never goes back but at a reboot.
    kinds = np.array([m.get_msgId() for m in msgs])
    resent_keep = np.ones(n_all := len(boot), dtype=bool)
    rate0 = window_rate(boot[keep], wall[keep]) or 1.0
    for kind in np.unique(kinds):
        sub = np.flatnonzero(keep & (kinds == kind))
        resent_keep[sub] = drop_resent(boot[sub], wall[sub], rate0)
    resent = int(n_all - resent_keep.sum())
    dropped = idx[~(keep & resent_keep)]
    keep &= resent_keep
    idx, boot, wall = idx[keep], boot[keep], wall[keep]
    rate = window_rate(boot, wall)
    r = rate or 1.0
    n = len(boot)
    db = np.diff(boot)
    dw = np.diff(wall)
    dw = np.where(np.isfinite(dw), dw, 0.0)
    ahead = db > allowed_s(dw, r)
    is_event = np.zeros(n - 1, dtype=bool)
    t = np.empty(n)
    t[0] = boot[0]
    start, offset, reboots = 0, 0.0, 0
    jumps: list[ClockStep] = []
    reboot_t: list[float] = []
    while True:
        # The next reboot (boot time back below this stretch's high) or jump after `start`.
        high = np.maximum.accumulate(boot[start:])
        back = boot[start + 1 :] < high[:-1] - REBOOT_JUMP_S
        hits = np.flatnonzero(back | ahead[start:])
        end = start + 1 + int(hits[0]) if hits.size else n
        t[start:end] = np.maximum.accumulate(np.r_[t[start], boot[start + 1 : end] + offset])
        if end == n:
            break
        i = end
        is_event[i - 1] = True
        is_reboot = bool(back[i - start - 1])
        if is_reboot:
            reboots += 1
        else:
            jumps.append(ClockStep(int(idx[i - 1]), int(idx[i]), float(wall[i - 1]),
                                   float(dw[i - 1]), float(db[i - 1]), 0.0))
        # Carry on across by the wall time it took, at the log's rate.
        gap_s = min(max(float(dw[i - 1]), 0.0), MAX_REBOOT_WALL_S)
        t[i] = t[i - 1] + gap_s * r
        if is_reboot:
            reboot_t.append(float(t[i]))
        offset, start = t[i] - boot[i], i
    excess = dw - np.maximum(db, 0.0) / r
    stepped = (~is_event & (np.abs(excess) > WALL_STEP_S)
               & ((dw < 0.0) | (db < 0.5 * r * dw)))
    steps = [(int(i) + 1, ClockStep(int(idx[i]), int(idx[i + 1]), float(wall[i]), float(dw[i]),
                                    float(db[i]), float(excess[i])))
             for i in np.flatnonzero(stepped)]
    return TimeBase(idx, t, True, reboots, rate, outliers, tuple(jumps),
                    _without_returns(steps), wall, resent, dropped, tuple(reboot_t))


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

"""What the vehicle's heartbeats say over time: flight mode, armed state and link gaps.

Mode numbers mean different things per vehicle type (Rover 15 is GUIDED, Copter 15 is
AUTOTUNE), so each heartbeat is named with pymavlink's mode tables for its own MAV_TYPE (Rover
and boats, Copter, Plane, Sub, ...; PX4's packed modes too).

Link gaps are measured on the receiving side's clock (tlog time): a gap is a silence between
two vehicle heartbeats, or between the log's first record and the first heartbeat or the last
heartbeat and the log's last record, that is longer than the vehicle's usual heartbeat
interval by more than the threshold (1 s by default). Comparing against the usual interval
keeps the ordinary jitter of a 1 Hz heartbeat from counting as a gap while a 1 s dropout of a
10 Hz one still does. A step of the ground station's clock is no silence and is taken out.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from papf_companion.analysis.defaults import LINK_GAP_S
from papf_companion.analysis.timebase import ClockStep

DEFAULT_LINK_GAP_S = LINK_GAP_S
MAX_PLAUSIBLE_GAP_S = 86400.0
"""A longer "gap" is a damaged tlog timestamp, not a silence."""
ASSUMED_INTERVAL_S = 1.0
"""The heartbeat interval when a log has too few heartbeats to tell (MAVLink's usual 1 Hz)."""


@dataclass(frozen=True)
class Span:
    """A stretch of vehicle time with one value (a mode, armed)."""

    label: str
    start_t_s: float
    end_t_s: float
    custom_mode: int | None = None

    @property
    def duration_s(self) -> float:
        return self.end_t_s - self.start_t_s


def mode_name(hb: Any) -> str:
    """The flight mode a heartbeat reports, named for its vehicle type."""
    return str(mavutil.mode_string_v10(hb))


def mode_spans(heartbeats: Sequence[Any], t_s: np.ndarray) -> list[Span]:
    """Consecutive runs of one mode; the last one ends at the last heartbeat."""
    spans: list[Span] = []
    for hb, t in zip(heartbeats, t_s, strict=True):
        name = mode_name(hb)
        if spans and spans[-1].label == name:
            continue
        if spans:
            prev = spans[-1]
            spans[-1] = Span(prev.label, prev.start_t_s, float(t), prev.custom_mode)
        spans.append(Span(name, float(t), float(t), int(hb.custom_mode)))
    if spans:
        last = spans[-1]
        spans[-1] = Span(last.label, last.start_t_s, float(t_s[-1]), last.custom_mode)
    return spans


def armed_spans(heartbeats: Sequence[Any], t_s: np.ndarray) -> list[Span]:
    """Intervals with the SAFETY_ARMED flag set in base_mode."""
    spans: list[Span] = []
    start: float | None = None
    for hb, t in zip(heartbeats, t_s, strict=True):
        armed = bool(hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
        if armed and start is None:
            start = float(t)
        elif not armed and start is not None:
            spans.append(Span("armed", start, float(t)))
            start = None
    if start is not None:
        spans.append(Span("armed", start, float(t_s[-1])))
    return spans


def mode_at(spans: Sequence[Span], t_s: np.ndarray) -> np.ndarray:
    """The mode name in force at each time ('' before the first heartbeat)."""
    out = np.full(len(t_s), "", dtype=object)
    if not spans:
        return out
    starts = np.array([s.start_t_s for s in spans])
    i = np.searchsorted(starts, t_s, side="right") - 1
    names = np.array([s.label for s in spans], dtype=object)
    ok = i >= 0
    out[ok] = names[i[ok]]
    return out


@dataclass(frozen=True)
class LogEdges:
    """Where the log itself starts and ends: silences before the first and after the last
    vehicle heartbeat count as much as any between two (a link lost for the rest of a log)."""

    start_wall_s: float | None
    end_wall_s: float | None
    start_index: int
    end_index: int
    start_t_s: float


@dataclass(frozen=True)
class LinkGap:
    start_wall_s: float
    wall_s: float
    """The silence in wall seconds, less any wall-clock steps inside it."""
    start_t_s: float
    vehicle_s: float | None
    """The silence on the vehicle clock (None at the log's edges: the vehicle is not heard)."""
    where: str = "between"
    """"start" (before the first heartbeat), "between" two, or "end" (after the last)."""
    clock_step_s: float = 0.0
    """Wall-clock steps inside the silence, taken out of wall_s."""


@dataclass(frozen=True)
class LinkReport:
    gaps: list[LinkGap]
    heartbeat_interval_s: float | None
    """The usual (median) interval between vehicle heartbeats, wall seconds."""
    clock_steps: int = 0
    """Silences that were only wall-clock steps (not gaps)."""


def link_gaps(
    heartbeats: Sequence[Any],
    t_s: np.ndarray,
    threshold_s: float = DEFAULT_LINK_GAP_S,
    edges: LogEdges | None = None,
    wall_steps: Sequence[ClockStep] = (),
) -> LinkReport:
    """Silences between vehicle heartbeats (and the log's edges) beyond the usual interval.

    A wall-clock step the vehicle clock does not show (`TimeBase.wall_steps`) is no silence:
    its excess is taken out of the silence it falls in.
    """
    if not heartbeats:
        return LinkReport([], None)
    wall = np.array([hb._timestamp for hb in heartbeats], dtype=float)
    index = np.array([hb._index for hb in heartbeats], dtype=float)
    d = np.diff(wall)
    usual = float(np.median(d[d > 0])) if np.any(d > 0) else None
    limit = (usual if usual is not None else ASSUMED_INTERVAL_S) + threshold_s
    steps = [s for s in wall_steps if s.excess_wall_s > 0.0]

    def excess(a_wall: float, b_wall: float, a_index: float, b_index: float) -> float:
        """Wall steps between two records: the step's records bracket them, its middle too."""
        return float(sum(s.excess_wall_s for s in steps
                         if a_index < s.index and s.prev_index < b_index
                         and a_wall < s.start_wall_s + s.wall_s / 2.0 <= b_wall))

    gaps: list[LinkGap] = []
    clock_steps = 0

    def check(a_wall: float, b_wall: float, a_index: float, b_index: float, start_t: float,
              vehicle_s: float | None, where: str) -> None:
        nonlocal clock_steps
        raw = b_wall - a_wall
        if not (math.isfinite(raw) and raw > limit):
            return
        stepped = excess(a_wall, b_wall, a_index, b_index)
        silence = raw - stepped
        if silence > limit and silence < MAX_PLAUSIBLE_GAP_S:
            gaps.append(LinkGap(a_wall, silence, start_t, vehicle_s, where, stepped))
        elif stepped > 0.0:
            clock_steps += 1

    if edges is not None and edges.start_wall_s is not None:
        check(edges.start_wall_s, float(wall[0]), edges.start_index, float(index[0]),
              edges.start_t_s, None, "start")
    for i in np.flatnonzero(d > limit):
        check(float(wall[i]), float(wall[i + 1]), float(index[i]), float(index[i + 1]),
              float(t_s[i]), float(t_s[i + 1] - t_s[i]), "between")
    if edges is not None and edges.end_wall_s is not None:
        check(float(wall[-1]), edges.end_wall_s, float(index[-1]), edges.end_index,
              float(t_s[-1]), None, "end")
    return LinkReport(gaps, usual, clock_steps)

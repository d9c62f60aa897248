"""What the vehicle's heartbeats say over time: flight mode, armed state and link gaps.

Mode numbers mean different things per vehicle type (Rover 15 is GUIDED, Copter 15 is
AUTOTUNE), so each heartbeat is named with pymavlink's mode tables for its own MAV_TYPE (Rover
and boats, Copter, Plane, Sub, ...; PX4's packed modes too).

Link gaps are measured on the receiving side's clock (tlog time): a gap is a silence between
two vehicle heartbeats that is longer than the vehicle's usual heartbeat interval by more than
the threshold (1 s by default). Comparing against the usual interval keeps the ordinary jitter
of a 1 Hz heartbeat from counting as a gap while a 1 s dropout of a 10 Hz one still does.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from papf_companion.analysis.defaults import LINK_GAP_S

DEFAULT_LINK_GAP_S = LINK_GAP_S
MAX_PLAUSIBLE_GAP_S = 86400.0
"""A longer "gap" is a damaged tlog timestamp, not a silence."""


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
class LinkGap:
    start_wall_s: float
    wall_s: float
    start_t_s: float
    vehicle_s: float


def link_gaps(
    heartbeats: Sequence[Any], t_s: np.ndarray, threshold_s: float = DEFAULT_LINK_GAP_S
) -> tuple[list[LinkGap], float | None]:
    """Silences between vehicle heartbeats beyond the usual interval + threshold.

    Returns the gaps and the usual (median) heartbeat interval in wall seconds.
    """
    if len(heartbeats) < 2:
        return [], None
    wall = np.array([hb._timestamp for hb in heartbeats], dtype=float)
    d = np.diff(wall)
    usual = float(np.median(d[d > 0])) if np.any(d > 0) else 0.0
    gaps = []
    for i in np.flatnonzero((d > usual + threshold_s) & (d < MAX_PLAUSIBLE_GAP_S)):
        gaps.append(LinkGap(float(wall[i]), float(d[i]), float(t_s[i]),
                            float(t_s[i + 1] - t_s[i])))
    return gaps, usual

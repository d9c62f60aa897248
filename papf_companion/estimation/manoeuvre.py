"""Manoeuvre detection for an AIS track: COG/SOG that keeps disagreeing, and the positions agree.

A track's velocity gate leaves out a COG/SOG that contradicts the track (odd units, a confused
receiver), but a vessel that gets under way from rest, or turns hard, also contradicts it: its
track's velocity is tight around the old motion, and the white-acceleration model lets it
widen by only about 0.3 m/s in 10 s. Left to the positions alone the track then takes tens of
seconds to catch up (a 2 m/s ship that set off from rest read 1.1 m/s after 3 s and 1.6 m/s
after 13 s), and every decision about that vessel is late.

So the tracker watches the reports that disagree with the track (past the 95 % quantile of
the velocity innovation): a run of consecutive reports, agreeing with each other, that begins
with one of them is a manoeuvre when the positions side with the reports: the velocity from
the run's first position to its latest one is closer to the reported velocity than to the
track's velocity when the run began, by more than the reports' consistency. A receiver
reporting a course or speed the vessel does not sail fails that test, because the positions
go on agreeing with the track.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class _Report:
    t_s: float
    x_m: float
    y_m: float
    vx_mps: float
    vy_mps: float


class ManoeuvreWatch:
    """A run of consecutive, mutually consistent COG/SOG reports that began off the track."""

    def __init__(self, consistency_mps: float, reports: int):
        self.consistency_mps = consistency_mps
        self.reports = reports
        self._first: _Report | None = None
        self._last: _Report | None = None
        self._track_at_start = (0.0, 0.0)
        self.count = 0

    def clear(self) -> None:
        self._first = self._last = None
        self.count = 0

    def add(self, t_s: float, x_m: float, y_m: float, velocity_mps: tuple[float, float],
            off_track: bool, track_velocity_mps: tuple[float, float]) -> bool:
        """Record one COG/SOG report (`off_track`: its velocity innovation is past the
        watch's threshold); True when the run shows a manoeuvre (the run is then over)."""
        report = _Report(t_s, x_m, y_m, *velocity_mps)
        last = self._last
        if last is None or math.hypot(report.vx_mps - last.vx_mps,
                                      report.vy_mps - last.vy_mps) > self.consistency_mps:
            self.clear()
            if off_track:
                self._first = self._last = report
                self._track_at_start = track_velocity_mps
                self.count = 1
            return False
        self._last, self.count = report, self.count + 1
        first = self._first
        assert first is not None
        dt = t_s - first.t_s
        if self.count < self.reports or dt <= 0.0:
            return False
        by_position = ((x_m - first.x_m) / dt, (y_m - first.y_m) / dt)
        to_report = math.dist(by_position, velocity_mps)
        to_track = math.dist(by_position, self._track_at_start)
        self.clear()
        return to_track - to_report > self.consistency_mps

"""Holding with traffic about: before a planner HOLD, keep clear of any vessel that is closing.

A stopped boat is not safe in a ship's path. When the planner asks for HOLD (the no-progress
watchdog, no way through, an unreachable goal, the boat inside a charted outline) and a
vessel would come within its clear CPA if we stopped or held on (`seamanship.closing_vessels`),
the service keeps manoeuvring on the (course, speed) of `seamanship.clear_away` instead, says
so, and holds once no vessel is closing, or when `max_s` has passed (the bound stated in
config, `guidance.keep_clear_max_s`). Courses that run into the chart within `lookahead_s`
are left out. The HOLD at the last goal is asked the same (status "reached", its own bound,
`guidance.last_goal_keep_clear_max_s`; service/cycle.py).

Not for data or link failures: stale or invalid own-ship data, a lost link, non-finite
planner inputs hold at once (a manoeuvre on them would be blind). Pure: the caller passes
the vehicle time; the episode's state is this object's.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import shapely

from papf_companion.planning.obstacles import ObstacleSet
from papf_companion.planning.seamanship import clear_away
from papf_companion.planning.traffic import Traffic

LOOKAHEAD_MIN_M = 10.0
"""A clear-away course is checked against the chart at least this far ahead."""


@dataclass(frozen=True)
class KeepClearStep:
    """This cycle's answer: manoeuvre on (heading, speed), or hold (`hold`, with `reason`)."""

    hold: bool
    reason: str
    heading_enu_rad: float = math.nan
    speed_mps: float = 0.0
    contacts: tuple[str, ...] = ()
    started: bool = False  # the episode began this cycle: tell the operator
    kept_s: float = 0.0  # how long we have kept clear in this episode


class KeepClear:
    """One keep-clear episode at a time, from the first planner HOLD to the HOLD itself."""

    def __init__(self, max_s: float, cruise_speed_mps: float, min_speed_mps: float,
                 lookahead_s: float = 30.0) -> None:
        self.max_s = max_s
        self.cruise_speed_mps = cruise_speed_mps
        self.min_speed_mps = min_speed_mps
        self.lookahead_s = lookahead_s
        self.since_s: float | None = None
        self.base_course_enu_rad = 0.0
        self.contacts: tuple[str, ...] = ()

    @property
    def active(self) -> bool:
        return self.since_s is not None

    def reset(self) -> None:
        """The planner steers again (or the episode ended in a HOLD)."""
        self.since_s = None
        self.contacts = ()

    def step(self, now_s: float, status: str, cause: str, x_m: float, y_m: float,
             heading_enu_rad: float, speed_mps: float, traffic: Traffic | None,
             chart: ObstacleSet | None = None) -> KeepClearStep:
        """Keep clear or hold, for a planner HOLD of `status` ("stalled", ...) whose reason
        is `cause`; a hold's `reason` is the cause with what was done first."""
        started = self.since_s is None
        if started:
            self.since_s = now_s
            self.base_course_enu_rad = heading_enu_rad
        assert self.since_s is not None
        kept_s = now_s - self.since_s
        if self.max_s <= 0.0 or traffic is None or not traffic.contacts:
            return self._hold(cause, kept_s)
        if kept_s >= self.max_s:
            names = ", ".join(self.contacts) or "traffic"
            return self._hold(f"{cause}; kept clear of {names} for {kept_s:.0f} s "
                              f"(limit {self.max_s:g} s), holding", kept_s)
        away = clear_away(x_m, y_m, heading_enu_rad, speed_mps, traffic,
                          self.cruise_speed_mps, self.min_speed_mps,
                          self.base_course_enu_rad, exclude=self._chart_check(x_m, y_m, chart))
        if away is None:
            if started:
                return self._hold(cause, kept_s)
            names = ", ".join(self.contacts)
            return self._hold(f"{cause}; clear of {names} after {kept_s:.0f} s, holding",
                              kept_s)
        self.contacts = away.contacts
        ranges = {c.contact_id: math.hypot(c.x_m - x_m, c.y_m - y_m) for c in traffic.contacts}
        who = ", ".join(f"vessel {i} closing at {ranges[i]:.0f} m" for i in away.contacts)
        reason = (f"{short_cause(status)} with {who}: keeping clear before HOLD "
                  f"(course {(90.0 - math.degrees(away.course_enu_rad)) % 360.0:.0f} deg, "
                  f"{away.speed_mps:.1f} m/s)")
        return KeepClearStep(False, reason, away.course_enu_rad, away.speed_mps,
                             away.contacts, started, kept_s)

    def _hold(self, reason: str, kept_s: float) -> KeepClearStep:
        self.reset()
        return KeepClearStep(True, reason, kept_s=kept_s)

    def _chart_check(self, x_m: float, y_m: float, chart: ObstacleSet | None
                     ) -> Callable[[float, float], bool] | None:
        """(course, speed) -> does the track run into the chart within the lookahead?"""
        if chart is None or not len(chart):
            return None
        geoms = list(chart.polygons)

        def blocked(course_enu_rad: float, speed_mps: float) -> bool:
            reach = max(LOOKAHEAD_MIN_M, speed_mps * self.lookahead_s)
            line = shapely.LineString([(x_m, y_m), (x_m + reach * math.cos(course_enu_rad),
                                                    y_m + reach * math.sin(course_enu_rad))])
            return any(g.intersects(line) for g in geoms)

        return blocked


def short_cause(status: str) -> str:
    """A planner status in words ("stalled" -> "stall")."""
    return {"stalled": "stall", "no_safe_command": "no safe command",
            "inside_obstacle": "inside an obstacle", "reached": "goal reached"}.get(status, status)

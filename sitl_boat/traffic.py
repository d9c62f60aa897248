"""Traffic vessels (their true motion) and the AIS receiver that reports them.

Each vessel either follows a route of local waypoints at a constant speed, turning towards the
next waypoint at a limited rate (optionally looping), or holds a constant course and speed.
Before its start time a vessel lies stopped at its start point; after the last waypoint of a
route that does not loop it stops there.

The AIS model reproduces the reporting intervals a Class A transponder uses, as ArduPilot's
SIM_AIS does: a position report every 2 s above 23 kn, 6 s above 14 kn, 10 s while under way,
and 180 s at anchor (speed below ~0.2 m/s, or navigational status anchored / moored). A report
is due once the interval for the vessel's *current* state has passed since its last report, so a
vessel that gets under way is reported promptly.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from sitl_boat.geodesy import LocalFrame

TWO_PI = 2.0 * math.pi
KNOT_MPS = 1852.0 / 3600.0

# AIS navigational status codes (ITU-R M.1371).
NAV_UNDER_WAY_ENGINE = 0
NAV_AT_ANCHOR = 1
NAV_MOORED = 5
NAV_UNDEFINED = 15

AIS_INTERVAL_FAST_S = 2.0
AIS_INTERVAL_MEDIUM_S = 6.0
AIS_INTERVAL_UNDER_WAY_S = 10.0
AIS_INTERVAL_ANCHORED_S = 180.0
AIS_FAST_MPS = 23.0 * KNOT_MPS
AIS_MEDIUM_MPS = 14.0 * KNOT_MPS
AIS_STOPPED_MPS = 0.2


def ais_report_interval_s(speed_mps: float, nav_status: int) -> float:
    """The position-report interval for a vessel in this state (SIM_AIS's speed bands)."""
    if nav_status in (NAV_AT_ANCHOR, NAV_MOORED) or speed_mps < AIS_STOPPED_MPS:
        return AIS_INTERVAL_ANCHORED_S
    if speed_mps > AIS_FAST_MPS:
        return AIS_INTERVAL_FAST_S
    if speed_mps > AIS_MEDIUM_MPS:
        return AIS_INTERVAL_MEDIUM_S
    return AIS_INTERVAL_UNDER_WAY_S


@dataclass(frozen=True, slots=True)
class VesselSpec:
    """One traffic vessel as configured (local metres; the scenario converts lat/lon)."""

    mmsi: int
    name: str
    length_m: float
    beam_m: float
    speed_mps: float
    start_time_s: float = 0.0
    route_xy_m: tuple[tuple[float, float], ...] | None = None
    """Waypoints to follow; None = constant course from ``start_xy_m``."""
    loop: bool = False
    start_xy_m: tuple[float, float] = (0.0, 0.0)
    course_rad: float = 0.0
    """Constant NED course (constant-course vessels only)."""
    nav_status: int | None = None
    """AIS navigational status; None = 0 (under way using engine)."""
    callsign: str = ""
    ship_type: int = 0
    """AIS ship type code (0 = not available)."""
    turn_rate_max_radps: float = math.radians(5.0)
    """How fast the vessel turns at a waypoint."""

    def __post_init__(self) -> None:
        if self.route_xy_m is not None and len(self.route_xy_m) < 2:
            raise ValueError(f"vessel {self.mmsi}: a route needs at least 2 waypoints")


@dataclass(frozen=True, slots=True)
class VesselState:
    """The true state of one traffic vessel."""

    mmsi: int
    name: str
    x_east_m: float
    y_north_m: float
    heading_rad: float
    """NED compass heading, [0, 2*pi)."""
    course_rad: float
    speed_mps: float
    turn_rate_radps: float
    length_m: float
    beam_m: float
    nav_status: int


@dataclass(frozen=True, slots=True)
class AisReport:
    """One AIS position report as received: what MAVLink AIS_VESSEL needs, in SI units."""

    mmsi: int
    name: str
    callsign: str
    lat_deg: float
    lon_deg: float
    cog_rad: float
    """Course over ground, NED compass, [0, 2*pi)."""
    sog_mps: float
    heading_rad: float
    """True heading, NED compass, [0, 2*pi)."""
    turn_rate_radps: float
    """Positive = turning right (clockwise)."""
    length_m: float
    beam_m: float
    bow_m: float
    """Distance from the position reference (the hull centre) to the bow."""
    stern_m: float
    port_m: float
    starboard_m: float
    nav_status: int
    ship_type: int
    report_time_s: float


class Vessel:
    """A traffic vessel's mutable kinematic state; one ``advance`` per physics step."""

    __slots__ = ("_course", "_end", "_interval", "_nav", "_route", "_turn_rate", "_velocity",
                 "_wp", "heading_rad", "last_report_s", "spec", "speed_mps", "turn_rate_radps",
                 "x_east_m", "y_north_m")

    def __init__(self, spec: VesselSpec) -> None:
        self.spec = spec
        self._route = spec.route_xy_m
        self._nav = NAV_UNDER_WAY_ENGINE if spec.nav_status is None else spec.nav_status
        self._end = False
        self._turn_rate = spec.turn_rate_max_radps
        if self._route is not None:
            (x0, y0), (x1, y1) = self._route[0], self._route[1]
            self.x_east_m, self.y_north_m = x0, y0
            self.heading_rad = math.atan2(x1 - x0, y1 - y0) % TWO_PI
            self._wp = 1
        else:
            self.x_east_m, self.y_north_m = spec.start_xy_m
            self.heading_rad = spec.course_rad % TWO_PI
            self._wp = 0
        self._course = self.heading_rad
        self.speed_mps = 0.0
        self.turn_rate_radps = 0.0
        self.last_report_s: float | None = None
        self._velocity: tuple[float, float, float, float] | None = None
        """(heading, speed, east, north): speed * sin / cos of the heading last moved along."""
        self._interval: tuple[float, int, float] | None = None
        """(speed, nav status, AIS report interval) last looked up."""

    @property
    def nav_status(self) -> int:
        return self._nav

    def advance(self, time_s: float, dt_s: float) -> None:
        """Move the vessel from ``time_s - dt_s`` to ``time_s``."""
        spec = self.spec
        if time_s < spec.start_time_s or self._end:
            self.speed_mps = 0.0
            self.turn_rate_radps = 0.0
            return
        speed = spec.speed_mps
        route = self._route
        rate = 0.0
        if route is not None:
            tx, ty = route[self._wp]
            dx, dy = tx - self.x_east_m, ty - self.y_north_m
            dist = math.hypot(dx, dy)
            # Accept the waypoint when it is within one turning radius (or one step).
            accept = max(speed / self._turn_rate if self._turn_rate > 0.0 else 0.0,
                         speed * dt_s, 1.0)
            if dist <= accept:
                nxt = self._wp + 1
                if nxt >= len(route):
                    if not spec.loop:
                        self._end = True
                        self.x_east_m, self.y_north_m = tx, ty
                        self.speed_mps = 0.0
                        self.turn_rate_radps = 0.0
                        return
                    nxt = 0
                self._wp = nxt
                tx, ty = route[nxt]
                dx, dy = tx - self.x_east_m, ty - self.y_north_m
            bearing = math.atan2(dx, dy)
            err = math.remainder(bearing - self.heading_rad, TWO_PI)
            max_turn = self._turn_rate * dt_s
            turn = max(-max_turn, min(max_turn, err))
            rate = turn / dt_s if dt_s > 0.0 else 0.0
            self.heading_rad = (self.heading_rad + turn) % TWO_PI
        h = self.heading_rad
        vel = self._velocity
        # ``is``: the same float object, so an exact test; a vessel holding its course keeps
        # its heading object and skips the trigonometry
        if vel is None or vel[0] is not h or vel[1] is not speed:
            vel = self._velocity = (h, speed, speed * math.sin(h), speed * math.cos(h))
        self.x_east_m += vel[2] * dt_s
        self.y_north_m += vel[3] * dt_s
        self.speed_mps = speed
        self.turn_rate_radps = rate
        self._course = h

    def state(self) -> VesselState:
        s = self.spec
        return VesselState(s.mmsi, s.name, self.x_east_m, self.y_north_m, self.heading_rad,
                           self._course, self.speed_mps, self.turn_rate_radps, s.length_m,
                           s.beam_m, self._nav)

    def report_due(self, time_s: float) -> bool:
        """True when the AIS interval for the current state has passed since the last report."""
        last = self.last_report_s
        if last is None:
            return True
        cached = self._interval
        if cached is None or cached[0] != self.speed_mps or cached[1] != self._nav:
            speed = self.speed_mps
            cached = self._interval = (speed, self._nav, ais_report_interval_s(speed,
                                                                               self._nav))
        return time_s - last >= cached[2] - 1e-9

    def make_report(self, time_s: float, frame: LocalFrame) -> AisReport:
        """Build the position report for now and remember when it was sent."""
        self.last_report_s = time_s
        s = self.spec
        lat, lon = frame.lat_lon(self.x_east_m, self.y_north_m)
        half_l, half_b = 0.5 * s.length_m, 0.5 * s.beam_m
        return AisReport(
            mmsi=s.mmsi, name=s.name, callsign=s.callsign, lat_deg=lat, lon_deg=lon,
            cog_rad=self._course, sog_mps=self.speed_mps, heading_rad=self.heading_rad,
            turn_rate_radps=self.turn_rate_radps, length_m=s.length_m, beam_m=s.beam_m,
            bow_m=half_l, stern_m=half_l, port_m=half_b, starboard_m=half_b,
            nav_status=self._nav, ship_type=s.ship_type, report_time_s=time_s,
        )


class Traffic:
    """All traffic vessels plus the AIS receiver's latest and not-yet-collected reports."""

    def __init__(self, specs: Sequence[VesselSpec], frame: LocalFrame) -> None:
        self.vessels = [Vessel(s) for s in specs]
        self.frame = frame
        self.latest: dict[int, AisReport] = {}
        self._new: dict[int, AisReport] = {}

    def advance(self, time_s: float, dt_s: float) -> None:
        """Move every vessel to ``time_s`` and emit the AIS reports that fall due."""
        frame = self.frame
        for v in self.vessels:
            v.advance(time_s, dt_s)
            if v.report_due(time_s):
                report = v.make_report(time_s, frame)
                mmsi = v.spec.mmsi
                self.latest[mmsi] = report
                self._new[mmsi] = report

    def take_new_reports(self) -> list[AisReport]:
        """Reports made since the last call (the latest per vessel), in vessel order."""
        if not self._new:
            return []
        new = list(self._new.values())
        self._new = {}
        return new

    def states(self) -> list[VesselState]:
        return [v.state() for v in self.vessels]

"""Narrow channels (COLREGs rule 9): keep to the starboard side, meet port to port, slow first.

A channel is a centreline and a width in the local frame (marked on the chart). While the
boat is in one (or within `approach_m` of an end, heading in), three things change:

* **Lane.** The field steers for a virtual goal on the *lane line*, the centreline offset to
  our starboard by `lane_fraction` x width, `lookahead_m` ahead along it (line-of-sight
  guidance), instead of the real goal; the target moves out of a vessel's margin and round a
  buoy in the lane. Being near, the virtual goal also keeps the banks' repulsion (which grows
  with the goal distance, d^n) from pushing the boat back onto the centreline, and the
  outlines repel only across the water between the target and the bank beside it. Within
  `lookahead_m` of the goal (along the channel) the real goal is used.
* **Channel traffic.** A vessel in the channel moving along it (within `along_deg` of its
  axis), or coming into it along it within `meet_tcpa_s`, is met in the lanes, port to
  port, not by the open-water give-way manoeuvre (whose alterations of 30 degrees or more do
  not fit between banks): the seamanship layer is not asked about it. The other vessels
  (crossing the channel, say) stay with that layer.
* **Speed before margins.** For each channel vessel we will meet or overtake within
  `meet_tcpa_s`, the water on our side at the meeting place is measured: from its hull's edge
  (its footprint less the safety margin) across to the first charted outline grown by the
  chart margin (or the channel's edge). When the vessel's full margin does not fit there, we
  slow to `meeting_speed_mps` (the meeting moves toward us, maybe to wider water); if it still
  does not fit, the vessel margin is reduced, never below `min_vessel_margin_m`, and reported;
  if even that does not fit we wait (speed 0). A vessel we would overtake where its full
  margin does not fit anywhere we would be alongside it is followed at its speed instead
  (slowing only delays the passing place; rule 9(e)): we overtake once the stretch has room.
  The chart's outlines and margin are never reduced.

The model is here; the step is `lanes.channel_advice`. Pure: shapely and floats, no I/O,
no clock.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

from shapely.geometry import LineString, Point, Polygon

from papf_companion.planning.obstacles import ObstacleSet

_DS_M = 1.0  # the tangent is taken over this much centreline either side


@dataclass(frozen=True)
class ChannelParams:
    """The tunables of rule 9 (the service config's `channels:` section; docs/planner.md)."""

    enabled: bool = True
    lane_fraction: float = 0.25  # lane line: this x width to starboard of the centreline
    lookahead_m: float = 15.0  # the virtual goal this far ahead along the lane
    approach_m: float = 30.0  # lane keeping starts this far before an end
    along_deg: float = 35.0  # a vessel moving within this of the axis is channel traffic
    meet_tcpa_s: float = 150.0  # channel vessels met or overtaken within this are checked
    meeting_speed_mps: float = 1.0  # the speed to slow to when margins conflict
    min_vessel_margin_m: float = 11.0  # the vessel margin is never reduced below this

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "enabled":
                if not isinstance(value, bool):
                    raise ValueError(f"channels.enabled must be true or false, got {value!r}")
                continue
            if isinstance(value, bool) or not isinstance(value, int | float) or not (
                    math.isfinite(value)):
                raise ValueError(f"channels.{f.name} must be a finite number, got {value!r}")
        if not 0.0 <= self.lane_fraction < 0.5:
            raise ValueError(f"channels.lane_fraction must be in [0, 0.5) (a fraction of the "
                             f"width from the centreline), got {self.lane_fraction!r}")
        for name in ("lookahead_m", "meet_tcpa_s"):
            if not getattr(self, name) > 0.0:
                raise ValueError(f"channels.{name} must be > 0, got {getattr(self, name)!r}")
        for name in ("approach_m", "meeting_speed_mps", "min_vessel_margin_m"):
            if getattr(self, name) < 0.0:
                raise ValueError(f"channels.{name} must be >= 0, got {getattr(self, name)!r}")
        if not 0.0 < self.along_deg <= 90.0:
            raise ValueError(f"channels.along_deg must be in (0, 90], got {self.along_deg!r}")


@dataclass(frozen=True)
class Channel:
    """One channel: a centreline (local ENU metres, two or more points) and a width."""

    name: str
    centreline: tuple[tuple[float, float], ...]
    width_m: float
    lane_fraction: float | None = None  # None: ChannelParams.lane_fraction
    speed_mps: float | None = None  # a speed limit in the channel, if any
    line: LineString = field(init=False, repr=False, compare=False)
    polygon: Polygon = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        pts = self.centreline
        if len(pts) < 2 or not all(len(p) == 2 and all(math.isfinite(v) for v in p)
                                   for p in pts):
            raise ValueError(f"channel {self.name!r}: centreline needs two or more finite "
                             f"[x_m, y_m] points, got {pts!r}")
        if not (math.isfinite(self.width_m) and self.width_m > 0.0):
            raise ValueError(f"channel {self.name!r}: width_m must be > 0, got {self.width_m!r}")
        if self.lane_fraction is not None and not 0.0 <= self.lane_fraction < 0.5:
            raise ValueError(f"channel {self.name!r}: lane_fraction must be in [0, 0.5), got "
                             f"{self.lane_fraction!r}")
        if self.speed_mps is not None and not (math.isfinite(self.speed_mps)
                                               and self.speed_mps > 0.0):
            raise ValueError(f"channel {self.name!r}: speed_mps must be > 0, got "
                             f"{self.speed_mps!r}")
        line = LineString(pts)
        if line.length <= 0.0 or not line.is_simple:
            raise ValueError(f"channel {self.name!r}: the centreline must not cross itself "
                             "or have zero length")
        object.__setattr__(self, "line", line)
        object.__setattr__(self, "polygon", line.buffer(0.5 * self.width_m, cap_style="flat"))

    def extended(self, extra_m: float) -> LineString:
        """The centreline with both ends carried on straight by `extra_m`."""
        c = list(self.line.coords)
        if extra_m <= 0.0:
            return self.line
        (x0, y0), (x1, y1) = c[0], c[1]
        (xa, ya), (xb, yb) = c[-2], c[-1]
        n0, n1 = math.hypot(x1 - x0, y1 - y0), math.hypot(xb - xa, yb - ya)
        start = (x0 - extra_m * (x1 - x0) / n0, y0 - extra_m * (y1 - y0) / n0)
        end = (xb + extra_m * (xb - xa) / n1, yb + extra_m * (yb - ya) / n1)
        return LineString([start, *c, end])


@dataclass(frozen=True)
class ChannelSet:
    """The charted channels and the rule 9 parameters, for `plan` (PlannerInputs.channels)."""

    channels: tuple[Channel, ...] = ()
    params: ChannelParams = ChannelParams()
    _zones: tuple[tuple[LineString, Polygon], ...] = field(
        init=False, repr=False, compare=False, default=())

    def __post_init__(self) -> None:
        extra = self.params.approach_m
        zones = []
        for ch in self.channels:
            line = ch.extended(extra)
            zones.append((line, line.buffer(0.5 * ch.width_m, cap_style="flat")))
        object.__setattr__(self, "_zones", tuple(zones))

    def zone(self, i: int) -> tuple[LineString, Polygon]:
        """Channel i's extended centreline and the area where its lane is kept."""
        return self._zones[i]


@dataclass(frozen=True)
class ChannelAdvice:
    """What rule 9 asks of this step. `channel` "" means: not in a channel."""

    channel: str = ""
    lane_goal_xy_m: tuple[float, float] | None = None  # steer the field for this point
    speed_cap_mps: float | None = None
    margins_m: tuple[tuple[str, float], ...] = ()  # (vessel, reduced margin) in force
    handled: tuple[str, ...] = ()  # vessels met in the lanes (not by the seamanship layer)
    lateral_m: float = math.nan  # our offset from the centreline, + = starboard
    lane_m: float = math.nan  # the offset steered for (the lane, or outside a margin)
    waiting: bool = False  # speed 0 (or following): no room to pass yet
    bank_range_m: float = math.inf  # the chart outlines' repulsive range here (lane to edge)
    vessel_range_m: float = math.inf  # the channel vessels' repulsive range (outside margins)
    reason: str = ""


@dataclass(frozen=True)
class Frame:
    """The channel seen from one point: arc length, centre point, unit tangent (our way)."""

    s_m: float
    cx: float
    cy: float
    tx: float
    ty: float

    @property
    def starboard(self) -> tuple[float, float]:
        return self.ty, -self.tx

    def lateral(self, x: float, y: float) -> float:
        sx, sy = self.starboard
        return (x - self.cx) * sx + (y - self.cy) * sy


def frame_at(line: LineString, s_m: float, way: int) -> Frame:
    s_m = min(max(s_m, 0.0), line.length)
    c = line.interpolate(s_m)
    a = line.interpolate(max(0.0, s_m - _DS_M))
    b = line.interpolate(min(line.length, s_m + _DS_M))
    dx, dy = b.x - a.x, b.y - a.y
    n = math.hypot(dx, dy) or 1.0
    return Frame(s_m, c.x, c.y, way * dx / n, way * dy / n)


def lateral_offset_m(channel: Channel, x_m: float, y_m: float, heading_enu_rad: float
                     ) -> float | None:
    """Our offset from the centreline (+ = our starboard side, for the way we are heading
    along it), or None outside the channel: the measure of rule 9 in the suites and tests."""
    q = Point(x_m, y_m)
    if not channel.polygon.contains(q):
        return None
    f = frame_at(channel.line, channel.line.project(q), 1)
    way = 1 if math.cos(heading_enu_rad) * f.tx + math.sin(heading_enu_rad) * f.ty >= 0 else -1
    return frame_at(channel.line, f.s_m, way).lateral(x_m, y_m)


def with_margins(moving: ObstacleSet, advice: ChannelAdvice, full_margin_m: float
                 ) -> ObstacleSet:
    """The footprints with the reduced vessel margins of `advice` (the others unchanged)."""
    if not advice.margins_m:
        return moving
    reduced = dict(advice.margins_m)
    polygons = []
    for name, poly in zip(moving.names, moving.polygons, strict=True):
        cut = full_margin_m - reduced.get(name, full_margin_m)
        if cut > 0.0:
            shrunk = poly.buffer(-cut, join_style="mitre")
            poly = shrunk if isinstance(shrunk, Polygon) and not shrunk.is_empty else poly
        polygons.append(poly)
    out = ObstacleSet.from_valid(polygons, list(moving.names))
    traffic = getattr(moving, "traffic", None)
    if traffic is not None:
        out.traffic = traffic  # type: ignore[attr-defined]
    return out

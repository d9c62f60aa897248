"""Narrow channels (COLREGs rule 9): keep to the starboard side, meet port to port, slow first.

A channel is a centreline and a width in the local frame (marked on the chart). While the
boat is in one (or within `approach_m` of an end, heading in), three things change:

* **Lane.** The field steers for a virtual goal on the *lane line*, the centreline offset to
  our starboard by `lane_fraction` x width, `lookahead_m` ahead along it (line-of-sight
  guidance), instead of the real goal. Being near, the virtual goal also keeps the banks'
  repulsion (which grows with the goal distance, d^n) from pushing the boat back onto the
  centreline. Within `lookahead_m` of the goal (along the channel) the real goal is used.
* **Channel traffic.** A vessel in the channel moving along it (within `along_deg` of its axis)
  is met in the lanes, port to port, not by the open-water give-way manoeuvre (whose
  alterations of 30 degrees or more do not fit between banks): the seamanship layer is not
  asked about it. The other vessels (crossing the channel, say) stay with that layer.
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

Pure: shapely and floats, no I/O, no clock.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

import shapely
from shapely.geometry import LineString, Point, Polygon
from shapely.ops import substring

from papf_companion.planning.obstacles import ObstacleSet
from papf_companion.planning.traffic import Traffic, TrafficContact

_DS_M = 1.0  # the tangent is taken over this much centreline either side
LANE_SLACK_M = 2.0  # the lane target stays this far outside a margin or grown outline
VESSEL_RANGE_M = LANE_SLACK_M  # a channel vessel's field reaches this far beyond its margin
MIN_GAP_M = 4.0  # a gap across the channel narrower than this is not aimed for
OVERTAKE_STEP_M = 5.0  # the room for an overtaking is measured every this along its stretch
MIN_BANK_RANGE_M = 3.0  # the chart outlines' repulsive range in a channel is at least this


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
class _Frame:
    """The channel seen from one point: arc length, centre point, unit tangent (travel way)."""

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


def _frame(line: LineString, s_m: float, way: int) -> _Frame:
    s_m = min(max(s_m, 0.0), line.length)
    c = line.interpolate(s_m)
    a = line.interpolate(max(0.0, s_m - _DS_M))
    b = line.interpolate(min(line.length, s_m + _DS_M))
    dx, dy = b.x - a.x, b.y - a.y
    n = math.hypot(dx, dy) or 1.0
    return _Frame(s_m, c.x, c.y, way * dx / n, way * dy / n)


def _bank_m(f: _Frame, from_m: float, to_m: float, obstacles: ObstacleSet) -> float:
    """Lateral offset (starboard +) of the first outline met going starboard from `from_m`
    across the section at f, or `to_m` (the channel's edge) when none is met before it."""
    if to_m <= from_m or not len(obstacles):
        return to_m
    sx, sy = f.starboard
    ray = LineString([(f.cx + from_m * sx, f.cy + from_m * sy),
                      (f.cx + to_m * sx, f.cy + to_m * sy)])
    start = Point(ray.coords[0])
    best = to_m
    hits = shapely.intersection(ray, list(obstacles.polygons))
    for hit in hits:
        if hit.is_empty:
            continue
        best = min(best, from_m + start.distance(hit))
    return best


def _hull_edge_m(f: _Frame, footprint: Polygon | None, c: TrafficContact,
                 margin_m: float) -> float:
    """The vessel hull's edge toward our starboard side, as a lateral offset at frame f."""
    if footprint is None:
        return f.lateral(c.x_m, c.y_m) + c.half_diagonal_m
    return max(f.lateral(x, y) for x, y in footprint.exterior.coords) - margin_m


@dataclass(frozen=True)
class _Meeting:
    contact: TrafficContact
    t_s: float  # time to meet (or to come up with it)
    overtaking: bool  # we come up on it from astern
    along_mps: float  # its speed along our way (+ = our way)


def _channel_traffic(traffic: Traffic | None, zone: Polygon, f: _Frame, line: LineString,
                     way: int, params: ChannelParams, own_along_mps: float
                     ) -> tuple[list[str], list[_Meeting]]:
    """(the vessels in the channel moving along it, those met or come up with in time)."""
    if traffic is None:
        return [], []
    cos_along = math.cos(math.radians(params.along_deg))
    handled, meetings = [], []
    for c in traffic.contacts:
        speed = c.speed_mps
        if speed < traffic.params.slow_contact_mps or not zone.contains(Point(c.x_m, c.y_m)):
            continue
        along = (c.vx_mps * f.tx + c.vy_mps * f.ty)
        if abs(along) < cos_along * speed:
            continue  # crossing the channel: the seamanship layer's
        handled.append(c.contact_id)
        ahead = (line.project(Point(c.x_m, c.y_m)) - f.s_m) * way
        closing = own_along_mps - along
        if ahead > 0.0 and closing > 1e-6:
            t = ahead / closing
            if t <= params.meet_tcpa_s:
                meetings.append(_Meeting(c, t, along > 0.0, along))
        elif ahead <= 0.0 and along > own_along_mps + 1e-6:
            t = -ahead / (along - own_along_mps)  # it comes up on us from astern
            if t <= params.meet_tcpa_s:
                meetings.append(_Meeting(c, t, False, along))
        elif abs(ahead) <= c.half_diagonal_m + traffic.params.safety_margin_m:
            meetings.append(_Meeting(c, 0.0, False, along))  # alongside now
    return handled, meetings


def channel_advice(x_m: float, y_m: float, heading_enu_rad: float, speed_mps: float,
                   goal_xy_m: tuple[float, float], channels: ChannelSet,
                   obstacles: ObstacleSet, moving: ObstacleSet, traffic: Traffic | None,
                   cruise_speed_mps: float) -> ChannelAdvice:
    """Rule 9 for one step (see the module docstring). `obstacles` are the static outlines
    as planned on (grown by the chart margin), `moving` the vessels' footprints now."""
    p = channels.params
    if not p.enabled or not channels.channels:
        return ChannelAdvice()
    q = Point(x_m, y_m)
    inside = [i for i in range(len(channels.channels)) if channels.zone(i)[1].contains(q)]
    if not inside:
        return ChannelAdvice()
    ch = channels.channels[inside[0]]
    line, zone = channels.zone(inside[0])
    s_own, s_goal = line.project(q), line.project(Point(goal_xy_m))
    if abs(s_goal - s_own) > 1e-6:
        way = 1 if s_goal > s_own else -1
    else:
        f0 = _frame(line, s_own, 1)
        way = 1 if math.cos(heading_enu_rad) * f0.tx + math.sin(heading_enu_rad) * f0.ty >= 0 \
            else -1
    f = _frame(line, s_own, way)
    half_w = 0.5 * ch.width_m
    lane_m = (ch.lane_fraction if ch.lane_fraction is not None else p.lane_fraction) \
        * ch.width_m
    lateral = f.lateral(x_m, y_m)
    own_along = max(speed_mps, cruise_speed_mps) * max(
        0.0, math.cos(heading_enu_rad) * f.tx + math.sin(heading_enu_rad) * f.ty)
    own_along = max(own_along, 0.5 * cruise_speed_mps)  # we are making way along it
    handled, meetings = _channel_traffic(traffic, zone, f, line, way, p, own_along)
    cap = ch.speed_mps
    margins: list[tuple[str, float]] = []
    notes: list[str] = []
    waiting = False
    full = traffic.params.safety_margin_m if traffic is not None else 0.0
    prints = dict(zip(moving.names, moving.polygons, strict=True))
    target = lane_m  # where across the channel we want to be (+ = starboard)
    for m in sorted(meetings, key=lambda m: m.t_s):
        c = m.contact
        fv = _frame(line, line.project(Point(c.x_m, c.y_m)), way)
        edge = _hull_edge_m(fv, prints.get(c.contact_id), c, full)

        def bank_at(speed: float, t_s: float = m.t_s, edge: float = edge) -> float:
            """The first outline starboard of its hull where we meet it going at speed."""
            fm = _frame(line, s_own + way * speed * t_s, way)
            return _bank_m(fm, max(edge, -half_w), half_w, obstacles)

        bank = bank_at(own_along)
        if m.overtaking:  # the whole stretch we would be alongside it in, not one section
            reach = own_along * m.t_s + 2.0 * (c.half_diagonal_m + full)
            steps = max(1, math.ceil(reach / OVERTAKE_STEP_M))
            bank = min(_bank_m(_frame(line, s_own + way * reach * k / steps, way),
                               max(edge, -half_w), half_w, obstacles)
                       for k in range(steps + 1))
        if bank - edge >= full + LANE_SLACK_M:
            target = max(target, min(edge + full + LANE_SLACK_M, bank - LANE_SLACK_M))
            continue  # the full margin fits at the meeting place: be outside it by then
        if m.overtaking:  # slowing only delays the passing place: follow until it fits
            waiting = True
            cap = max(0.0, m.along_mps) if cap is None else min(cap, max(0.0, m.along_mps))
            notes.append(f"not overtaking {c.contact_id} here: its {full:.0f} m margin does "
                         f"not fit beside it ({bank - edge - LANE_SLACK_M:.1f} m); following")
            continue
        slow = min(p.meeting_speed_mps, own_along)
        bank_s = bank_at(slow)
        cap = slow if cap is None else min(cap, slow)
        if bank_s - edge >= full + LANE_SLACK_M:
            target = max(target, min(edge + full + LANE_SLACK_M, bank_s - LANE_SLACK_M))
            notes.append(f"slowing to {slow:.1f} m/s to meet {c.contact_id} where its "
                         f"{full:.0f} m margin fits")
            continue
        fits = max(bank, bank_s) - edge - LANE_SLACK_M
        if fits >= p.min_vessel_margin_m:
            margin = min(full, fits)
            margins.append((c.contact_id, margin))
            target = max(target, edge + margin)
            notes.append(f"margin to {c.contact_id} reduced to {margin:.1f} m (the chart "
                         f"margin leaves {fits:.1f} m beside its hull, not {full:.0f} m)")
            continue
        margins.append((c.contact_id, p.min_vessel_margin_m))
        target = max(target, max(bank, bank_s) - LANE_SLACK_M)
        waiting, cap = True, 0.0
        notes.append(f"waiting for {c.contact_id}: {fits:.1f} m beside it, below the "
                     f"{p.min_vessel_margin_m:.0f} m minimum")
    lane_goal = None
    # Far off the target the virtual goal is further ahead (at most ~18 deg off the axis),
    # so the boat slants across instead of turning square onto a bank's corner.
    ahead_m = max(p.lookahead_m, 3.0 * abs(target - lateral))
    if abs(s_goal - s_own) > ahead_m:
        # Clear of the outlines from here to twice the virtual goal's distance ahead.
        target = _free_offset(line, s_own, s_own + way * 2.0 * ahead_m, f, target, half_w,
                              obstacles)
        g = _frame(line, s_own + way * ahead_m, way)
        sx, sy = g.starboard
        lane_goal = (g.cx + target * sx, g.cy + target * sy)
    side = "starboard" if lateral >= 0.0 else "port"
    reason = f"channel {ch.name}: keeping to the starboard side ({lateral:+.1f} m, {side})"
    if notes:
        reason += "; " + "; ".join(notes)
    # The outlines repel only between the target and the bank beside it, so the boat settles
    # on the target rather than where the bank's far-reaching field would put it.
    bank = _bank_m(f, target, half_w, obstacles)
    bank_range = max(MIN_BANK_RANGE_M, min(half_w - lane_m, bank - target))
    return ChannelAdvice(ch.name, lane_goal, cap, tuple(margins), tuple(handled), lateral,
                         target, waiting, bank_range, VESSEL_RANGE_M, reason)


def _free_offset(line: LineString, s_from: float, s_to: float, f: _Frame, target_m: float,
                 half_w: float, obstacles: ObstacleSet) -> float:
    """`target_m`, or the nearest offset across the channel (frame f) that stays clear of
    every grown outline in the stretch from s_from to s_to by LANE_SLACK_M: a buoy in the
    lane is passed on whichever side has room, preferring our starboard half."""
    if not len(obstacles):
        return target_m
    a_s, b_s = sorted((min(max(s_from, 0.0), line.length), min(max(s_to, 0.0), line.length)))
    if b_s - a_s < 1e-6:
        return target_m
    strip = substring(line, a_s, b_s).buffer(half_w, cap_style="flat")
    blocked = []
    for hit in shapely.intersection(strip, list(obstacles.polygons)):
        if hit.is_empty:
            continue
        offsets = [f.lateral(x, y) for x, y in shapely.get_coordinates(hit)]
        blocked.append((min(offsets) - LANE_SLACK_M, max(offsets) + LANE_SLACK_M))
    if not blocked:
        return target_m
    spans, edge = [], -half_w
    for lo, hi in sorted(blocked):
        if lo - edge >= MIN_GAP_M:
            spans.append((edge, lo))
        edge = max(edge, hi)
    if half_w - edge >= MIN_GAP_M:
        spans.append((edge, half_w))
    if not spans or any(a <= target_m <= b for a, b in spans):
        return target_m
    starboard = [(a, b) for a, b in spans if b > 0.0] or spans
    a, b = min(starboard, key=lambda ab: min(abs(ab[0] - target_m), abs(ab[1] - target_m)))
    return min(max(target_m, a + 0.5), b - 0.5)  # the spans already keep the slack


def lateral_offset_m(channel: Channel, x_m: float, y_m: float, heading_enu_rad: float
                     ) -> float | None:
    """Our offset from the centreline (+ = our starboard side, for the way we are heading
    along it), or None outside the channel: the measure of rule 9 in the suites and tests."""
    q = Point(x_m, y_m)
    if not channel.polygon.contains(q):
        return None
    f = _frame(channel.line, channel.line.project(q), 1)
    way = 1 if math.cos(heading_enu_rad) * f.tx + math.sin(heading_enu_rad) * f.ty >= 0 else -1
    return _frame(channel.line, f.s_m, way).lateral(x_m, y_m)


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

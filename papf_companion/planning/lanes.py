"""The rule 9 step (`channel_advice`): the lane target, the channel traffic and its room.

See `channel.py` for what it does and why; docs/planner.md "Narrow channels" for the numbers.
Pure: shapely and floats, no I/O, no clock.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import shapely
from shapely.geometry import LineString, Point, Polygon
from shapely.ops import substring

from papf_companion.planning.channel import (
    ChannelAdvice,
    ChannelParams,
    ChannelSet,
    Frame,
    frame_at,
)
from papf_companion.planning.obstacles import ObstacleSet
from papf_companion.planning.traffic import Traffic, TrafficContact

LANE_SLACK_M = 2.0  # the lane target stays this far outside a margin or grown outline
VESSEL_RANGE_M = LANE_SLACK_M  # a channel vessel's field reaches this far beyond its margin
MIN_GAP_M = 4.0  # a gap across the channel narrower than this is not aimed for
OVERTAKE_STEP_M = 5.0  # the room for an overtaking is measured every this along its stretch
MIN_BANK_RANGE_M = 3.0  # the chart outlines' repulsive range in a channel is at least this


def _bank_m(f: Frame, from_m: float, to_m: float, obstacles: ObstacleSet) -> float:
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


def _hull_edge_m(f: Frame, footprint: Polygon | None, c: TrafficContact,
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


def _channel_traffic(traffic: Traffic | None, zone: Polygon, f: Frame, line: LineString,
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
            continue  # outside the channel: the seamanship layer's
        s_v = line.project(Point(c.x_m, c.y_m))
        fv = frame_at(line, s_v, way)
        along = (c.vx_mps * fv.tx + c.vy_mps * fv.ty)
        if abs(along) < cos_along * speed:
            continue  # crossing the channel: the seamanship layer's
        handled.append(c.contact_id)
        ahead = (s_v - f.s_m) * way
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
        f0 = frame_at(line, s_own, 1)
        way = 1 if math.cos(heading_enu_rad) * f0.tx + math.sin(heading_enu_rad) * f0.ty >= 0 \
            else -1
    f = frame_at(line, s_own, way)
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
        fv = frame_at(line, line.project(Point(c.x_m, c.y_m)), way)
        edge = _hull_edge_m(fv, prints.get(c.contact_id), c, full)

        def bank_at(speed: float, t_s: float = m.t_s, edge: float = edge) -> float:
            """The first outline starboard of its hull where we meet it going at speed."""
            fm = frame_at(line, s_own + way * speed * t_s, way)
            return _bank_m(fm, max(edge, -half_w), half_w, obstacles)

        bank = bank_at(own_along)
        if m.overtaking:  # the whole stretch we would be alongside it in, not one section
            reach = own_along * m.t_s + 2.0 * (c.half_diagonal_m + full)
            steps = max(1, math.ceil(reach / OVERTAKE_STEP_M))
            bank = min(_bank_m(frame_at(line, s_own + way * reach * k / steps, way),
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
        g = frame_at(line, s_own + way * ahead_m, way)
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


def _free_offset(line: LineString, s_from: float, s_to: float, f: Frame, target_m: float,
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

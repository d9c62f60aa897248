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
# Neither a vessel's field nor the outlines' reaches within this of the lane target: the lane
# goal alone holds the boat there. A field whose edge sits on the target is a stiff spring
# (tens of degrees per metre) against the lane goal's few; with the turn-rate limit the two
# make a limit cycle of heading reversals, most of all between a bank and a passing hull.
DEAD_BAND_M = 1.0
VESSEL_RANGE_M = LANE_SLACK_M - DEAD_BAND_M  # a channel vessel's field beyond its margin
MIN_GAP_M = 4.0  # a gap across the channel narrower than this is not aimed for
OVERTAKE_STEP_M = 5.0  # the room for an overtaking is measured every this along its stretch
MIN_BANK_RANGE_M = 3.0  # the chart outlines' repulsive range in a channel is at least this
# A target beside an outline in the lane keeps this much more than LANE_SLACK_M off it when
# the gap allows, so that the outline's (shortest) field stops short of the target too.
OUTLINE_PAD_M = MIN_BANK_RANGE_M + DEAD_BAND_M - LANE_SLACK_M
BEHIND_M = MIN_BANK_RANGE_M + DEAD_BAND_M  # outlines just abeam or astern count too
MEETING_LOOKAHEAD_M = 9.0  # the shortest lookahead of a move out for a vessel met
SLANT_OUT = 3.0  # lookahead per metre still to go across, moving out of the lane (~18 deg)
SLANT_LANE = 5.0  # ... onto the lane line or back to it (~11 deg)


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


def _along_m(line: LineString, x_m: float, y_m: float) -> float:
    """Arc length of (x, y) along the line, carried on straight beyond either end (a vessel
    still outside the channel, coming into it along the axis)."""
    s = line.project(Point(x_m, y_m))
    if 0.0 < s < line.length:
        return s
    f = frame_at(line, s, 1)
    return s + (x_m - f.cx) * f.tx + (y_m - f.cy) * f.ty


def _entering(c: TrafficContact, zone: Polygon, horizon_s: float) -> bool:
    """Whether the vessel, outside the channel now, comes into it on its course within
    `horizon_s`: it will be met there, in the lanes, and an open-water give-way manoeuvre
    begun for it now would have to be fought back against the banks."""
    end = (c.x_m + c.vx_mps * horizon_s, c.y_m + c.vy_mps * horizon_s)
    return LineString([(c.x_m, c.y_m), end]).intersects(zone)


def _beside(margin_edge_m: float, bank_m: float) -> float:
    """The target beside a vessel met with its full margin (edge at margin_edge_m) and the
    first outline starboard of it (bank_m): LANE_SLACK_M outside the margin, at most
    LANE_SLACK_M inside the bank, and where that leaves the two fields' edges (the vessel's
    VESSEL_RANGE_M out, the outline's MIN_BANK_RANGE_M in) less than DEAD_BAND_M each side,
    midway between them."""
    target = min(margin_edge_m + LANE_SLACK_M, bank_m - LANE_SLACK_M)
    lo, hi = margin_edge_m + VESSEL_RANGE_M, bank_m - MIN_BANK_RANGE_M
    if hi >= lo:
        pad = min(DEAD_BAND_M, 0.5 * (hi - lo))
        target = min(max(target, lo + pad), hi - pad)
    return target


def _channel_traffic(traffic: Traffic | None, zone: Polygon, f: Frame, line: LineString,
                     way: int, params: ChannelParams, own_along_mps: float
                     ) -> tuple[list[str], list[_Meeting]]:
    """(the vessels in or coming into the channel moving along it, those met or come up with
    in time)."""
    if traffic is None:
        return [], []
    cos_along = math.cos(math.radians(params.along_deg))
    handled, meetings = [], []
    for c in traffic.contacts:
        speed = c.speed_mps
        if speed < traffic.params.slow_contact_mps:
            continue
        if not zone.contains(Point(c.x_m, c.y_m)) and not _entering(c, zone,
                                                                     params.meet_tcpa_s):
            continue  # outside the channel and staying out: the seamanship layer's
        s_v = _along_m(line, c.x_m, c.y_m)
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
    # Our speed along the channel, on its axis while we head within along_deg of it: a
    # slant across the lane (its cosine) must not move a meeting in and out of meet_tcpa_s
    # and so the target out and back, step after step.
    heading_along = math.cos(heading_enu_rad) * f.tx + math.sin(heading_enu_rad) * f.ty
    if heading_along < math.cos(math.radians(p.along_deg)):
        heading_along = max(0.0, heading_along)
    else:
        heading_along = 1.0
    own_along = max(speed_mps, cruise_speed_mps) * heading_along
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
            target = max(target, _beside(edge + full, bank))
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
            target = max(target, _beside(edge + full, bank_s))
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
    # Far off the target the virtual goal is further ahead, so the boat slants across
    # instead of turning square onto a bank's corner: a move out of the lane (for a vessel
    # met, round a buoy) at most ~18 deg off the axis (SLANT_OUT), the way onto the lane line
    # or back to it, which nothing hurries, at most ~11 deg (SLANT_LANE): each such turn
    # and its straightening is a heading reversal of its size. A move out to starboard for
    # an oncoming vessel is made at the full slant even when short (the lookahead shortened
    # to 3 x the move, not below MEETING_LOOKAHEAD_M): an alteration readily apparent to the
    # other vessel (rule 8(b)), not a drift across the lane.
    floor_m = p.lookahead_m
    if target > lane_m and any(m.along_mps < 0.0 for m in meetings):
        floor_m = min(floor_m, max(MEETING_LOOKAHEAD_M, SLANT_OUT * (target - lane_m)))
    ahead_m = max(floor_m, _slant(target, lane_m) * abs(target - lateral))
    blocked: list[tuple[float, float]] = []
    if abs(s_goal - s_own) > ahead_m:
        # Clear of the outlines in the stretch ahead: long enough to slant over to the far
        # side of a buoy in the lane (3 x the lane offset at the slant), so the shift is
        # begun early and gently rather than when the buoy is already close.
        scan_m = 2.0 * max(ahead_m, SLANT_OUT * lane_m)
        blocked = _blocked(line, s_own - way * BEHIND_M, s_own + way * scan_m, f, half_w,
                           obstacles)
        target = _free_offset(blocked, target, half_w)
        # The slant is set by the offset finally steered for, not the one before a buoy
        # moved it (a 15 m lookahead to an 8 m shift would be a 30 degree turn).
        ahead_m = min(max(floor_m, _slant(target, lane_m) * abs(target - lateral)),
                      abs(s_goal - s_own))
        g = frame_at(line, s_own + way * ahead_m, way)
        sx, sy = g.starboard
        lane_goal = (g.cx + target * sx, g.cy + target * sy)
    side = "starboard" if lateral >= 0.0 else "port"
    reason = f"channel {ch.name}: keeping to the starboard side ({lateral:+.1f} m, {side})"
    if notes:
        reason += "; " + "; ".join(notes)
    bank_range = _outline_range(f, target, lateral, half_w - lane_m, half_w, blocked,
                                obstacles)
    return ChannelAdvice(ch.name, lane_goal, cap, tuple(margins), tuple(handled), lateral,
                         target, waiting, bank_range, VESSEL_RANGE_M, reason)


def _slant(target_m: float, lane_m: float) -> float:
    """The lookahead per metre across: SLANT_LANE to the lane line, SLANT_OUT off it."""
    return SLANT_LANE if abs(target_m - lane_m) < 1e-6 else SLANT_OUT


def _outline_range(f: Frame, target_m: float, lateral_m: float, most_m: float, half_w: float,
                   blocked: list[tuple[float, float]], obstacles: ObstacleSet) -> float:
    """The chart outlines' repulsive range in the channel.

    They repel only across the water between the target and the outline beside it (here,
    or on either side of the target in the stretch ahead), less DEAD_BAND_M, so the boat
    settles on the target rather than where their far-reaching field would put it. Beside a
    bank we are further out than the target, the gap is measured from the boat: when the
    target moves in (a vessel passed, its margin no longer wanted), the bank's field does not
    reach out at once to where the boat still is and throw it across the channel.
    """
    bank = _bank_m(f, target_m, half_w, obstacles)
    gap = bank - target_m
    if bank < half_w and lateral_m > target_m:  # an outline beside us, the boat outside
        gap = bank - min(lateral_m, bank)
    for lo, hi in blocked:  # the outlines about us, with LANE_SLACK_M taken off again
        near, far = lo + LANE_SLACK_M, hi - LANE_SLACK_M
        if near >= target_m:  # starboard of the target; from the boat if it passes inside
            gap = min(gap, near - (max(target_m, lateral_m) if lateral_m < near else target_m))
        elif far <= target_m:
            gap = min(gap, (min(target_m, lateral_m) if lateral_m > far else target_m) - far)
    return max(MIN_BANK_RANGE_M, min(most_m, gap) - DEAD_BAND_M)


def _blocked(line: LineString, s_from: float, s_to: float, f: Frame, half_w: float,
             obstacles: ObstacleSet) -> list[tuple[float, float]]:
    """The lateral spans (frame f, widened by LANE_SLACK_M) of the grown outlines in the
    channel from s_from to s_to."""
    if not len(obstacles):
        return []
    a_s, b_s = sorted((min(max(s_from, 0.0), line.length), min(max(s_to, 0.0), line.length)))
    if b_s - a_s < 1e-6:
        return []
    strip = substring(line, a_s, b_s).buffer(half_w, cap_style="flat")
    blocked = []
    for hit in shapely.intersection(strip, list(obstacles.polygons)):
        if hit.is_empty:
            continue
        offsets = [f.lateral(x, y) for x, y in shapely.get_coordinates(hit)]
        blocked.append((min(offsets) - LANE_SLACK_M, max(offsets) + LANE_SLACK_M))
    return blocked


def _free_offset(blocked: list[tuple[float, float]], target_m: float, half_w: float) -> float:
    """`target_m`, or the nearest offset across the channel that stays clear of every
    blocked span: a buoy in the lane is passed on whichever side has room, preferring our
    starboard half, and OUTLINE_PAD_M further off it where the gap allows."""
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
    pad = min(OUTLINE_PAD_M, 0.5 * (b - a))  # the spans already keep the slack
    return min(max(target_m, a + pad), b - pad)

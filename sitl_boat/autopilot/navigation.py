"""Waypoint following and boat loiter as pure functions of the position estimate.

These stand in for ArduRover's AR_WPNav (an L1-like pursuit of a point ahead on the track) and
ModeLoiter (a P controller on the distance outside LOIT_RADIUS that may drive astern). They
return a heading and a signed speed; the world's heading and speed controllers do the rest.
Local ENU metres; headings are NED compass radians (0 = north, clockwise).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

TWO_PI = 2.0 * math.pi
LOOKAHEAD_S = 2.5
"""Look-ahead distance along the track, in seconds of travel at the commanded speed."""
LOOKAHEAD_MIN_M = 3.0
LOOKAHEAD_MAX_M = 30.0
STOP_DECEL_MPS2 = 0.5
"""Deceleration assumed when slowing for the last waypoint."""


def wrap_pi(angle_rad: float) -> float:
    """Wrap to (-pi, pi]."""
    a = math.fmod(angle_rad + math.pi, TWO_PI)
    if a <= 0.0:
        a += TWO_PI
    return a - math.pi


def bearing_rad(from_x: float, from_y: float, to_x: float, to_y: float) -> float:
    """Compass bearing (NED, [0, 2pi)) from one local ENU point to another."""
    return math.atan2(to_x - from_x, to_y - from_y) % TWO_PI


@dataclass(frozen=True, slots=True)
class NavOutput:
    """A steering demand plus what NAV_CONTROLLER_OUTPUT reports about it."""

    heading_rad: float
    speed_mps: float
    reached: bool
    wp_bearing_rad: float
    wp_distance_m: float
    crosstrack_m: float


def follow_track(x: float, y: float, origin: tuple[float, float], dest: tuple[float, float],
                 speed_mps: float, radius_m: float, slow_at_end: bool) -> NavOutput:
    """Pursue a point ahead on the segment origin->dest; ``reached`` within radius or past it."""
    ox, oy = origin
    dx, dy = dest
    sx, sy = dx - ox, dy - oy
    seg_len2 = sx * sx + sy * sy
    dist = math.hypot(dx - x, dy - y)
    wp_bearing = bearing_rad(x, y, dx, dy)
    if seg_len2 < 1e-6:
        passed = False
        xtrack = 0.0
        aim_x, aim_y = dx, dy
    else:
        seg_len = math.sqrt(seg_len2)
        along = ((x - ox) * sx + (y - oy) * sy) / seg_len
        passed = along >= seg_len
        xtrack = ((x - ox) * sy - (y - oy) * sx) / seg_len
        lookahead = min(max(LOOKAHEAD_S * abs(speed_mps), LOOKAHEAD_MIN_M), LOOKAHEAD_MAX_M)
        aim_along = min(max(along, 0.0) + lookahead, seg_len)
        aim_x = ox + sx * aim_along / seg_len
        aim_y = oy + sy * aim_along / seg_len
    reached = dist <= radius_m or passed
    speed = speed_mps
    if slow_at_end:
        speed = min(speed, math.sqrt(2.0 * STOP_DECEL_MPS2 * max(dist - 0.5 * radius_m, 0.0)))
    heading = bearing_rad(x, y, aim_x, aim_y) if (aim_x, aim_y) != (x, y) else wp_bearing
    return NavOutput(heading, 0.0 if reached else speed, reached, wp_bearing, dist, xtrack)


def loiter(x: float, y: float, heading_rad: float, held_heading_rad: float,
           centre: tuple[float, float], radius_m: float, speed_gain: float,
           max_speed_mps: float, forward_only: bool) -> NavOutput:
    """ArduRover boat loiter: drift inside the radius, drive back (maybe astern) outside it."""
    cx, cy = centre
    dist = math.hypot(cx - x, cy - y)
    to_centre = bearing_rad(x, y, cx, cy)
    if dist <= radius_m:
        return NavOutput(held_heading_rad, 0.0, True, to_centre, dist, 0.0)
    speed = min((dist - radius_m) * speed_gain, max_speed_mps)
    desired = to_centre
    error = wrap_pi(desired - heading_rad)
    if abs(error) > math.pi / 2.0 and not forward_only:
        desired = (desired + math.pi) % TWO_PI
        error = wrap_pi(error + math.pi)
        speed = -speed
    # 45 deg of heading error reduces the speed to 75 %, 90 deg to 50 % (ModeLoiter::update).
    speed *= 1.0 - min(abs(error) / (math.pi / 2.0), 1.0) * 0.5
    return NavOutput(desired, speed, False, to_centre, dist, 0.0)

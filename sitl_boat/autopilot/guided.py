"""ArduRover's reading of the guided-mode target messages, as pure functions.

Mirrors Rover/GCS_MAVLink_Rover.cpp (handle_set_attitude_target and
handle_set_position_target_*) of the current firmware: the position-target type_mask is read in
2-D pairs (x/y, vx/vy, afx/afy), setting either bit of a pair ignores the pair; acceleration
must be ignored or the target is refused with a STATUSTEXT; with velocity plus yaw or yaw rate
the *sign of vx* selects forward or astern. Callers check the mode (GUIDED only) first.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from sitl_boat.autopilot.navigation import TWO_PI

# SET_ATTITUDE_TARGET type_mask bits (Rover/defines.h)
ATT_YAW_RATE_IGNORE = 1 << 2
ATT_THROTTLE_IGNORE = 1 << 6

# SET_POSITION_TARGET_* type_mask bit pairs (Rover/defines.h)
POS_IGNORE = (1 << 0) | (1 << 1)
VEL_IGNORE = (1 << 3) | (1 << 4)
ACC_IGNORE = (1 << 6) | (1 << 7)
YAW_IGNORE = 1 << 10
YAW_RATE_IGNORE = 1 << 11

# MAV_FRAME values
FRAME_GLOBAL = 0
FRAME_LOCAL_NED = 1
FRAME_GLOBAL_RELATIVE_ALT = 3
FRAME_GLOBAL_INT = 5
FRAME_GLOBAL_RELATIVE_ALT_INT = 6
FRAME_LOCAL_OFFSET_NED = 7
FRAME_BODY_NED = 8
FRAME_BODY_OFFSET_NED = 9
FRAME_GLOBAL_TERRAIN_ALT = 10
FRAME_GLOBAL_TERRAIN_ALT_INT = 11
LOCAL_FRAMES = frozenset({FRAME_LOCAL_NED, FRAME_LOCAL_OFFSET_NED, FRAME_BODY_NED,
                          FRAME_BODY_OFFSET_NED})
GLOBAL_FRAMES = frozenset({FRAME_GLOBAL, FRAME_GLOBAL_INT, FRAME_GLOBAL_RELATIVE_ALT,
                           FRAME_GLOBAL_RELATIVE_ALT_INT, FRAME_GLOBAL_TERRAIN_ALT,
                           FRAME_GLOBAL_TERRAIN_ALT_INT})


@dataclass(frozen=True, slots=True)
class HeadingSpeed:
    """set_desired_heading_and_speed: compass heading (rad) and signed speed (m/s)."""

    heading_rad: float
    speed_mps: float


@dataclass(frozen=True, slots=True)
class TurnRateSpeed:
    """set_desired_turn_rate_and_speed: turn rate (rad/s, + clockwise) and signed speed."""

    turn_rate_radps: float
    speed_mps: float


@dataclass(frozen=True, slots=True)
class PositionTarget:
    """set_desired_location: a waypoint in local ENU metres or as lat/lon (degE7)."""

    x_east_m: float | None = None
    y_north_m: float | None = None
    lat_e7: int | None = None
    lon_e7: int | None = None


@dataclass(frozen=True, slots=True)
class Refused:
    """The target was refused with this STATUSTEXT (INFO severity)."""

    text: str


GuidedTarget = HeadingSpeed | TurnRateSpeed | PositionTarget | Refused


def quaternion_yaw_rad(w: float, x: float, y: float, z: float) -> float:
    """Euler yaw of a (w, x, y, z) quaternion, as Quaternion::get_euler_yaw."""
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def from_attitude_target(type_mask: int, q: tuple[float, float, float, float],
                         body_yaw_rate_radps: float, thrust: float,
                         wp_speed_mps: float) -> GuidedTarget | None:
    """SET_ATTITUDE_TARGET -> heading or turn rate, speed = WP_SPEED x clamp(thrust, -1, 1)."""
    if type_mask & ATT_THROTTLE_IGNORE:
        return None
    if not all(math.isfinite(v) for v in (*q, body_yaw_rate_radps, thrust)):
        return None
    speed = wp_speed_mps * min(max(thrust, -1.0), 1.0)
    if type_mask & ATT_YAW_RATE_IGNORE:
        return HeadingSpeed(quaternion_yaw_rad(*q) % TWO_PI, speed)
    return TurnRateSpeed(body_yaw_rate_radps, speed)


def _velocity_and_yaw(type_mask: int, vx: float, vy: float, yaw: float, yaw_rate: float,
                      body_frame: bool, vehicle_yaw_rad: float, speed_max_mps: float,
                      msgname: str, position: PositionTarget | None) -> GuidedTarget | None:
    pos_ignore = bool(type_mask & POS_IGNORE)
    vel_ignore = bool(type_mask & VEL_IGNORE)
    acc_ignore = bool(type_mask & ACC_IGNORE)
    yaw_ignore = bool(type_mask & YAW_IGNORE)
    yaw_rate_ignore = bool(type_mask & YAW_RATE_IGNORE)
    speed = 0.0
    heading = 0.0
    if not vel_ignore:
        speed = min(math.hypot(vx, vy), speed_max_mps)
        heading = math.atan2(vy, vx)
        if body_frame:
            heading += vehicle_yaw_rad
    if not yaw_ignore:
        heading = yaw + (vehicle_yaw_rad if body_frame else 0.0)
    turn_rate = 0.0 if yaw_rate_ignore else yaw_rate
    direction = 1.0
    if not vel_ignore and (not yaw_ignore or not yaw_rate_ignore) and vx < 0.0:
        direction = -1.0
    if not acc_ignore:
        return Refused(f"Ignoring {msgname}; set ACC_IGNORE in mask")
    if not pos_ignore:
        return position
    heading %= TWO_PI
    if not vel_ignore and yaw_rate_ignore:
        return HeadingSpeed(heading, direction * speed)
    if not vel_ignore:
        if yaw_ignore:
            return TurnRateSpeed(turn_rate, direction * speed)
        return None  # velocity with both yaw and yaw rate: ArduRover consumes nothing
    if not yaw_ignore and yaw_rate_ignore:
        return HeadingSpeed(heading, 0.0)
    if yaw_ignore and not yaw_rate_ignore:
        return TurnRateSpeed(turn_rate, 0.0)
    return None


def from_position_target_local(type_mask: int, frame: int, x: float, y: float, vx: float,
                               vy: float, yaw: float, yaw_rate: float, vehicle_x_east_m: float,
                               vehicle_y_north_m: float, vehicle_yaw_rad: float,
                               origin_xy: tuple[float, float] | None,
                               speed_max_mps: float) -> GuidedTarget | None:
    """SET_POSITION_TARGET_LOCAL_NED; needs an EKF origin (``origin_xy``, local ENU metres)."""
    if origin_xy is None or frame not in LOCAL_FRAMES:
        return None
    if not all(math.isfinite(v) for v in (x, y, vx, vy, yaw, yaw_rate)):
        return None
    body = frame in (FRAME_BODY_NED, FRAME_BODY_OFFSET_NED)
    position: PositionTarget | None = None
    if not type_mask & POS_IGNORE:
        if body:
            c, s = math.cos(vehicle_yaw_rad), math.sin(vehicle_yaw_rad)
            north, east = x * c - y * s, x * s + y * c
            position = PositionTarget(vehicle_x_east_m + east, vehicle_y_north_m + north)
        elif frame == FRAME_LOCAL_OFFSET_NED:
            position = PositionTarget(vehicle_x_east_m + y, vehicle_y_north_m + x)
        else:
            position = PositionTarget(origin_xy[0] + y, origin_xy[1] + x)
    return _velocity_and_yaw(type_mask, vx, vy, yaw, yaw_rate, body, vehicle_yaw_rad,
                             speed_max_mps, "SET_POSITION_TARGET_LOCAL_NED", position)


def valid_latlon_e7(lat_e7: int, lon_e7: int) -> bool:
    """check_latlng: |lat| <= 90 deg and |lon| <= 180 deg."""
    return abs(lat_e7) <= 900_000_000 and abs(lon_e7) <= 1_800_000_000


def from_position_target_global(type_mask: int, frame: int, lat_e7: int, lon_e7: int,
                                vx: float, vy: float, yaw: float, yaw_rate: float,
                                speed_max_mps: float) -> GuidedTarget | None:
    """SET_POSITION_TARGET_GLOBAL_INT."""
    if frame not in GLOBAL_FRAMES:
        return None
    if not all(math.isfinite(v) for v in (vx, vy, yaw, yaw_rate)):
        return None
    position: PositionTarget | None = None
    if not type_mask & POS_IGNORE:
        if not valid_latlon_e7(lat_e7, lon_e7):
            return None
        position = PositionTarget(lat_e7=lat_e7, lon_e7=lon_e7)
    return _velocity_and_yaw(type_mask, vx, vy, yaw, yaw_rate, False, 0.0, speed_max_mps,
                             "SET_POSITION_TARGET_GLOBAL_INT", position)

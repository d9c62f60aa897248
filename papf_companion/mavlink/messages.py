"""Pure builders for the messages the companion sends, with SI inputs.

This is the MAVLink edge: ENU radians become compass/NED radians here and nowhere else. The
guided targets follow what a real ArduRover does with them (see ``Rover/GCS_Mavlink.cpp``):
they are only read in GUIDED, silently dropped otherwise (no ack), and expire after
``GUID_TIMEOUT`` (3 s of vehicle time), so the caller re-sends them at >= 1 Hz of vehicle
time. Stopping the boat is a mode change to HOLD, not a zero-speed target.
"""

from __future__ import annotations

import math
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from papf_companion.planning.angles import wrap_pi

FORCE_ARM_MAGIC = 21196
"""COMPONENT_ARM_DISARM param2 that skips the pre-arm checks (ArduPilot's magic number)."""

ROVER_MODES: dict[int, str] = {
    mavlink.ROVER_MODE_MANUAL: "MANUAL",
    mavlink.ROVER_MODE_ACRO: "ACRO",
    mavlink.ROVER_MODE_STEERING: "STEERING",
    mavlink.ROVER_MODE_HOLD: "HOLD",
    mavlink.ROVER_MODE_LOITER: "LOITER",
    mavlink.ROVER_MODE_FOLLOW: "FOLLOW",
    mavlink.ROVER_MODE_SIMPLE: "SIMPLE",
    mavlink.ROVER_MODE_DOCK: "DOCK",
    mavlink.ROVER_MODE_CIRCLE: "CIRCLE",
    mavlink.ROVER_MODE_AUTO: "AUTO",
    mavlink.ROVER_MODE_RTL: "RTL",
    mavlink.ROVER_MODE_SMART_RTL: "SMART_RTL",
    mavlink.ROVER_MODE_GUIDED: "GUIDED",
    mavlink.ROVER_MODE_INITIALIZING: "INITIALISING",
}
"""ArduRover's custom_mode numbers (``Rover/mode.h``)."""

_MODE_NUMBERS = {name: number for number, name in ROVER_MODES.items()}

ATTITUDE_HEADING_THRUST_MASK = (mavlink.ATTITUDE_TARGET_TYPEMASK_BODY_ROLL_RATE_IGNORE
                                | mavlink.ATTITUDE_TARGET_TYPEMASK_BODY_PITCH_RATE_IGNORE
                                | mavlink.ATTITUDE_TARGET_TYPEMASK_BODY_YAW_RATE_IGNORE)
"""7: body rates ignored, attitude and thrust used. ArduRover reads only two bits: yaw-rate
ignored (4) selects heading from the quaternion, throttle ignored (64) drops the target. 39,
common in examples, adds bit 5 (thrust_body set), which Rover does not read."""

VELOCITY_YAW_MASK = (mavlink.POSITION_TARGET_TYPEMASK_X_IGNORE
                     | mavlink.POSITION_TARGET_TYPEMASK_Y_IGNORE
                     | mavlink.POSITION_TARGET_TYPEMASK_Z_IGNORE
                     | mavlink.POSITION_TARGET_TYPEMASK_AX_IGNORE
                     | mavlink.POSITION_TARGET_TYPEMASK_AY_IGNORE
                     | mavlink.POSITION_TARGET_TYPEMASK_AZ_IGNORE
                     | mavlink.POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE)
"""2503: velocity and yaw used. ArduRover refuses any target whose acceleration bits are
clear ("set ACC_IGNORE in mask"), so they are always set."""


def _finite(name: str, value: float) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(number):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return number


def _whole(name: str, value: int, low: int, high: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise ValueError(f"{name} must be a whole number in {low}..{high}, got {value!r}")
    return value


def _uint8(name: str, value: int) -> int:
    return _whole(name, value, 0, 255)


def _time_boot_ms(value: int) -> int:
    """The vehicle's boot clock as uint32 (ArduPilot's wraps after ~49.7 days)."""
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise ValueError(f"time_boot_ms must be a whole number >= 0, got {value!r}")
    return value % (1 << 32)


def enu_to_compass_rad(heading_enu_rad: float) -> float:
    """ENU heading (0 = east, counter-clockwise) -> compass/NED yaw (0 = north, clockwise)."""
    return wrap_pi(math.pi / 2.0 - _finite("heading_enu_rad", heading_enu_rad))


def yaw_quaternion(yaw_rad: float) -> list[float]:
    """[w, x, y, z] of a level attitude at a NED yaw: pymavlink's `QuaternionBase([0, 0,
    yaw]).q`, its Euler formula with roll = pitch = 0 written out (the same floats, signed
    zeros included), without the numpy arrays it builds for each call."""
    c_roll, s_roll, c_pitch, s_pitch = 1.0, 0.0, 1.0, 0.0
    c_yaw, s_yaw = math.cos(yaw_rad / 2), math.sin(yaw_rad / 2)
    return [c_roll * c_pitch * c_yaw + s_roll * s_pitch * s_yaw,
            s_roll * c_pitch * c_yaw - c_roll * s_pitch * s_yaw,
            c_roll * s_pitch * c_yaw + s_roll * c_pitch * s_yaw,
            c_roll * c_pitch * s_yaw - s_roll * s_pitch * c_yaw]


def compass_to_enu_rad(heading_compass_rad: float) -> float:
    """Compass/NED yaw (0 = north, clockwise) -> ENU heading (0 = east, counter-clockwise)."""
    return wrap_pi(math.pi / 2.0 - _finite("heading_compass_rad", heading_compass_rad))


def mode_number(name: str) -> int:
    """ArduRover custom_mode for a mode name (any case); ValueError listing the names."""
    number = _MODE_NUMBERS.get(str(name).strip().upper())
    if number is None:
        raise ValueError(f"unknown Rover mode '{name}'; use one of "
                         f"{', '.join(ROVER_MODES.values())}")
    return number


def mode_name(custom_mode: int) -> str:
    """The name of a Rover custom_mode; ``MODE_<n>`` for numbers this table does not know."""
    return ROVER_MODES.get(custom_mode, f"MODE_{custom_mode}")


# -- link housekeeping ------------------------------------------------------------------------
def companion_heartbeat() -> Any:
    """The companion's 1 Hz HEARTBEAT: an onboard controller, not an autopilot, so ground
    stations and the autopilot never mistake it for the vehicle."""
    return mavlink.MAVLink_heartbeat_message(
        mavlink.MAV_TYPE_ONBOARD_CONTROLLER, mavlink.MAV_AUTOPILOT_INVALID, 0, 0,
        mavlink.MAV_STATE_ACTIVE, 3)


def command_long(target_system: int, target_component: int, command: int,
                 *params: float) -> Any:
    """COMMAND_LONG with up to seven params (missing ones are 0), confirmation 0."""
    if len(params) > 7:
        raise ValueError(f"COMMAND_LONG takes at most 7 params, got {len(params)}")
    values = [_finite(f"param{i + 1}", p) for i, p in enumerate(params)]
    values += [0.0] * (7 - len(values))
    return mavlink.MAVLink_command_long_message(
        _uint8("target_system", target_system), _uint8("target_component", target_component),
        _whole("command", command, 0, 65535), 0, *values)


def set_message_interval(target_system: int, target_component: int, message_id: int,
                         rate_hz: float) -> Any:
    """MAV_CMD_SET_MESSAGE_INTERVAL: ``rate_hz`` > 0 sets the interval, 0 turns it off (-1)."""
    rate = _finite("rate_hz", rate_hz)
    if rate < 0.0:
        raise ValueError(f"rate_hz must be >= 0 (0 turns the message off), got {rate_hz!r}")
    interval_us = -1.0 if rate == 0.0 else round(1e6 / rate)
    return command_long(target_system, target_component, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL,
                        float(_whole("message_id", message_id, 0, 0xFFFFFF)), interval_us)


def request_data_stream(target_system: int, target_component: int, stream_id: int,
                        rate_hz: float) -> Any:
    """REQUEST_DATA_STREAM for one stream group, for firmware that ignores message intervals.

    ArduPilot stores the rate in that link's SRn_ parameter; rate 0 stops the group.
    """
    rate = _finite("rate_hz", rate_hz)
    if not 0.0 <= rate <= 65535.0:
        raise ValueError(f"rate_hz must be in 0..65535, got {rate_hz!r}")
    whole = max(round(rate), 1) if rate > 0.0 else 0
    return mavlink.MAVLink_request_data_stream_message(
        _uint8("target_system", target_system), _uint8("target_component", target_component),
        _uint8("stream_id", stream_id), whole, 1 if whole else 0)


def check_param_name(name: str) -> str:
    """A MAVLink parameter id is 1..16 ASCII characters; ValueError otherwise."""
    text = str(name)
    if not text.isascii() or not 1 <= len(text) <= 16:
        raise ValueError(f"parameter name must be 1..16 ASCII characters, got {name!r}")
    return text


def param_request_read(target_system: int, target_component: int, name: str) -> Any:
    """PARAM_REQUEST_READ by name (index -1); ArduPilot answers with one PARAM_VALUE."""
    text = check_param_name(name)
    return mavlink.MAVLink_param_request_read_message(
        _uint8("target_system", target_system), _uint8("target_component", target_component),
        text.encode("ascii"), -1)


def set_mode(target_system: int, target_component: int, custom_mode: int) -> Any:
    """MAV_CMD_DO_SET_MODE: param1 must carry MAV_MODE_FLAG_CUSTOM_MODE_ENABLED or ArduPilot
    answers DENIED; param2 is the Rover mode number."""
    return command_long(target_system, target_component, mavlink.MAV_CMD_DO_SET_MODE,
                        float(mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED), float(custom_mode))


def arm(target_system: int, target_component: int, arm: bool, *, force: bool = False) -> Any:
    """MAV_CMD_COMPONENT_ARM_DISARM; ``force`` skips pre-arm checks (use with care)."""
    return command_long(target_system, target_component, mavlink.MAV_CMD_COMPONENT_ARM_DISARM,
                        1.0 if arm else 0.0, float(FORCE_ARM_MAGIC) if force else 0.0)


# -- guided targets ---------------------------------------------------------------------------
def attitude_target_heading(target_system: int, target_component: int, heading_enu_rad: float,
                            speed_mps: float, wp_speed_mps: float, time_boot_ms: int) -> Any:
    """SET_ATTITUDE_TARGET holding a heading at a speed.

    ArduRover takes the heading from the quaternion's yaw (NED) and the speed as
    ``WP_SPEED x thrust``, so ``wp_speed_mps`` must be the vehicle's WP_SPEED as read from it
    (2 m/s in the firmware default, 5 in SITL's). Thrust is clamped to [0, 1]: never astern.
    """
    yaw = enu_to_compass_rad(heading_enu_rad)
    speed = _finite("speed_mps", speed_mps)
    wp_speed = _finite("wp_speed_mps", wp_speed_mps)
    if wp_speed <= 0.0:
        raise ValueError(f"wp_speed_mps must be > 0 (the vehicle's WP_SPEED), got "
                         f"{wp_speed_mps!r}")
    thrust = min(max(speed / wp_speed, 0.0), 1.0)
    q = yaw_quaternion(yaw)
    return mavlink.MAVLink_set_attitude_target_message(
        _time_boot_ms(time_boot_ms), _uint8("target_system", target_system),
        _uint8("target_component", target_component), ATTITUDE_HEADING_THRUST_MASK, q,
        0.0, 0.0, 0.0, thrust)


def position_target_velocity_yaw(target_system: int, target_component: int,
                                 heading_enu_rad: float, speed_mps: float,
                                 time_boot_ms: int) -> Any:
    """SET_POSITION_TARGET_GLOBAL_INT with a velocity and a yaw: heading and speed.

    With yaw given, a real ArduRover steers to the yaw and runs at ``|v|`` (capped at
    WP_SPEED) in the direction of the *sign of vx*: a true NED velocity pointing south would
    make the boat reverse. So vx = +speed, vy = 0. Negative speeds are clamped to 0.
    """
    yaw = enu_to_compass_rad(heading_enu_rad)
    speed = max(_finite("speed_mps", speed_mps), 0.0)
    return mavlink.MAVLink_set_position_target_global_int_message(
        _time_boot_ms(time_boot_ms), _uint8("target_system", target_system),
        _uint8("target_component", target_component), mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
        VELOCITY_YAW_MASK, 0, 0, 0.0, speed, 0.0, 0.0, 0.0, 0.0, 0.0, yaw, 0.0)


# -- mission download -------------------------------------------------------------------------
def mission_request_list(target_system: int, target_component: int,
                         mission_type: int = mavlink.MAV_MISSION_TYPE_MISSION) -> Any:
    return mavlink.MAVLink_mission_request_list_message(
        _uint8("target_system", target_system), _uint8("target_component", target_component),
        mission_type)


def mission_request_int(target_system: int, target_component: int, seq: int,
                        mission_type: int = mavlink.MAV_MISSION_TYPE_MISSION) -> Any:
    """MISSION_REQUEST_INT: ArduPilot answers the legacy MISSION_REQUEST with float
    MISSION_ITEMs and a warning, this one with MISSION_ITEM_INT (degE7, no rounding)."""
    return mavlink.MAVLink_mission_request_int_message(
        _uint8("target_system", target_system), _uint8("target_component", target_component),
        _whole("seq", seq, 0, 65535), mission_type)


def mission_ack(target_system: int, target_component: int,
                result: int = mavlink.MAV_MISSION_ACCEPTED,
                mission_type: int = mavlink.MAV_MISSION_TYPE_MISSION) -> Any:
    return mavlink.MAVLink_mission_ack_message(
        _uint8("target_system", target_system), _uint8("target_component", target_component),
        result, mission_type)


def timesync(tc1_ns: int, ts1_ns: int) -> Any:
    """TIMESYNC: a request has tc1 = 0 and ts1 = the sender's time; the answer carries the
    answerer's time as tc1 and the request's ts1 unchanged (the MAVLink timesync protocol)."""
    return mavlink.MAVLink_timesync_message(int(tc1_ns), int(ts1_ns))

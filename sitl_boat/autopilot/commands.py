"""The commands: COMMAND_LONG / COMMAND_INT and SET_MODE, each answered with one COMMAND_ACK.

COMMAND_LONG and COMMAND_INT share one handler and every command gets exactly one COMMAND_ACK
on the link it came from, UNSUPPORTED for anything ArduRover would not act on (e.g.
CONDITION_YAW). The other messages' handlers, and the table of all of them, are in `handlers`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from sitl_boat.autopilot import guided, telemetry
from sitl_boat.autopilot.modes import Mode
from sitl_boat.autopilot.streams import REQUESTABLE, SCHEDULABLE

if TYPE_CHECKING:
    from sitl_boat.autopilot.state import AutopilotSurface as Autopilot

# MAV_RESULT
ACCEPTED = 0
TEMPORARILY_REJECTED = 1
DENIED = 2
UNSUPPORTED = 3
FAILED = 4

FORCE_ARM_MAGIC = 21196
CUSTOM_MODE_ENABLED = 1

# MAV_CMD
CMD_NAV_RETURN_TO_LAUNCH = 20
CMD_CONDITION_YAW = 115
CMD_DO_SET_MODE = 176
CMD_DO_CHANGE_SPEED = 178
CMD_DO_SET_HOME = 179
CMD_DO_REPOSITION = 192
CMD_DO_SET_REVERSE = 194
CMD_NAV_SET_YAW_SPEED = 213
CMD_DO_SET_MISSION_CURRENT = 224
CMD_MISSION_START = 300
CMD_COMPONENT_ARM_DISARM = 400
CMD_GET_HOME_POSITION = 410
CMD_GET_MESSAGE_INTERVAL = 510
CMD_SET_MESSAGE_INTERVAL = 511
CMD_REQUEST_MESSAGE = 512
CMD_REQUEST_AUTOPILOT_CAPABILITIES = 520

LOCATION_COMMANDS = frozenset({CMD_DO_SET_HOME, CMD_DO_REPOSITION})


@dataclass(frozen=True, slots=True)
class Command:
    """COMMAND_LONG or COMMAND_INT in one shape (x/y in degE7 for location commands)."""

    command: int
    params: tuple[float, float, float, float, float, float, float]
    x_e7: int
    y_e7: int
    frame: int
    is_int: bool

    @property
    def p1(self) -> float:
        return self.params[0]

    @property
    def p2(self) -> float:
        return self.params[1]


def _command_from(msg: Any) -> Command:
    if msg.get_type() == "COMMAND_INT":
        return Command(msg.command, (msg.param1, msg.param2, msg.param3, msg.param4,
                                     float(msg.x), float(msg.y), msg.z),
                       int(msg.x), int(msg.y), msg.frame, True)
    x = msg.param5 if math.isfinite(msg.param5) else 0.0
    y = msg.param6 if math.isfinite(msg.param6) else 0.0
    return Command(msg.command, (msg.param1, msg.param2, msg.param3, msg.param4, msg.param5,
                                 msg.param6, msg.param7),
                   round(x * 1e7), round(y * 1e7), 0, False)


def _ack(ap: Autopilot, link: int, msg: Any, command: int, result: int) -> None:
    ap._send(link, mavlink.MAVLink_command_ack_message(
        command, result, 0, 0, msg.get_srcSystem(), msg.get_srcComponent()))


def handle_command(ap: Autopilot, msg: Any, link: int) -> None:
    cmd = _command_from(msg)
    start = len(ap.outbox)
    try:
        result = _dispatch(ap, cmd, link, msg)
    except (ValueError, OverflowError, TypeError):
        result = DENIED
    # ArduPilot sends the ACK at once; STATUSTEXTs raised while handling (e.g. "Arm: ...",
    # "Throttle armed") wait in its text queue and the requested messages for the next send
    # slot, so both follow the ACK (a real ArduRover tlog has "Throttle armed" after it)
    produced = ap.outbox[start:]
    del ap.outbox[start:]
    _ack(ap, link, msg, cmd.command, result)
    ap.outbox.extend(produced)


def _as_int(value: float) -> int:
    if not math.isfinite(value):
        raise ValueError("not a finite number")
    return int(value)


def _dispatch(ap: Autopilot, cmd: Command, link: int, msg: Any) -> int:
    c = cmd.command
    if c == CMD_COMPONENT_ARM_DISARM:
        force = round(cmd.p2) == FORCE_ARM_MAGIC if math.isfinite(cmd.p2) else False
        if cmd.p1 == 1.0:
            return ACCEPTED if ap.arm(force) else FAILED
        if cmd.p1 == 0.0:
            return ACCEPTED if ap.disarm() else FAILED
        return UNSUPPORTED
    if c == CMD_DO_SET_MODE:
        return set_mode_common(ap, _as_int(cmd.p1), _as_int(cmd.p2))
    if c == CMD_NAV_RETURN_TO_LAUNCH:
        return ACCEPTED if ap.set_mode(Mode.RTL) else FAILED
    if c == CMD_MISSION_START:
        if cmd.p1 != 0.0 or cmd.p2 != 0.0:
            return DENIED
        return ACCEPTED if ap.set_mode(Mode.AUTO) else FAILED
    if c == CMD_DO_CHANGE_SPEED:
        if _as_int(cmd.p1) in (2, 3):  # climb / descent speed
            return DENIED
        return ACCEPTED if ap.set_desired_speed(cmd.p2) else FAILED
    if c == CMD_DO_REPOSITION:
        return _do_reposition(ap, cmd)
    if c == CMD_DO_SET_REVERSE:
        return ACCEPTED
    if c == CMD_DO_SET_HOME:
        return _do_set_home(ap, cmd)
    if c == CMD_DO_SET_MISSION_CURRENT:
        return ACCEPTED if ap.set_mission_current(_as_int(cmd.p1)) else FAILED
    if c == CMD_SET_MESSAGE_INTERVAL:
        return _set_message_interval(ap, link, _as_int(cmd.p1), cmd.p2)
    if c == CMD_GET_MESSAGE_INTERVAL:
        return _get_message_interval(ap, link, _as_int(cmd.p1))
    if c == CMD_REQUEST_MESSAGE:
        return _request_message(ap, link, _as_int(cmd.p1))
    if c == CMD_REQUEST_AUTOPILOT_CAPABILITIES:
        ap._send(link, telemetry.autopilot_version(ap))
        return ACCEPTED
    if c == CMD_GET_HOME_POSITION:
        # GCS_MAVLINK::handle_command_get_home_position: MSG_HOME, then MSG_ORIGIN
        if ap.home is None:
            return FAILED
        ap._send(link, telemetry.home_position(ap))
        origin = telemetry.gps_global_origin(ap)
        if origin is not None:
            ap._send(link, origin)
        return ACCEPTED
    # CONDITION_YAW (115) has no Rover handler and NAV_SET_YAW_SPEED (213) is compiled out of
    # the default firmware: both, and everything else, are UNSUPPORTED.
    return UNSUPPORTED


def set_mode_common(ap: Autopilot, base_mode: int, custom_mode: int) -> int:
    """GCS_MAVLINK::_set_mode_common."""
    if base_mode & CUSTOM_MODE_ENABLED:
        return ACCEPTED if ap.set_mode(custom_mode) else FAILED
    return DENIED


def _do_reposition(ap: Autopilot, cmd: Command) -> int:
    change_mode = _as_int(cmd.p2) & 1 if math.isfinite(cmd.p2) else 0
    if ap.mode != Mode.GUIDED and not change_mode:
        return DENIED
    if not guided.valid_latlon_e7(cmd.x_e7, cmd.y_e7) or (cmd.x_e7 == 0 and cmd.y_e7 == 0):
        return DENIED
    if ap.mode != Mode.GUIDED and not ap.set_mode(Mode.GUIDED):
        return FAILED
    if math.isfinite(cmd.p1) and cmd.p1 > 0.0:
        ap.guided_speed_mps = cmd.p1
    ap.guided_goto(guided.PositionTarget(lat_e7=cmd.x_e7, lon_e7=cmd.y_e7))
    return ACCEPTED


def _do_set_home(ap: Autopilot, cmd: Command) -> int:
    if cmd.p1 == 1.0:
        if not ap.est.position_ok:
            return FAILED
        ap.set_home(ap.est.location())
        return ACCEPTED
    if not guided.valid_latlon_e7(cmd.x_e7, cmd.y_e7) or (cmd.x_e7 == 0 and cmd.y_e7 == 0):
        return DENIED
    alt = cmd.params[6] if math.isfinite(cmd.params[6]) else 0.0
    ap.set_home(ap.est.location_from_geodetic(cmd.x_e7 * 1e-7, cmd.y_e7 * 1e-7, alt))
    return ACCEPTED


def _set_message_interval(ap: Autopilot, link: int, msg_id: int, interval_us: float) -> int:
    state = ap.links.get(link)
    if state is None or msg_id not in SCHEDULABLE or not math.isfinite(interval_us):
        return DENIED
    state.streams.set_interval(msg_id, interval_us)
    return ACCEPTED


def _get_message_interval(ap: Autopilot, link: int, msg_id: int) -> int:
    state = ap.links.get(link)
    if state is None or msg_id not in SCHEDULABLE:
        ap._send(link, mavlink.MAVLink_message_interval_message(msg_id, 0))
        return ACCEPTED
    interval = state.streams.interval_s(msg_id)
    interval_us = -1 if interval is None else round(interval * 1e6)
    ap._send(link, mavlink.MAVLink_message_interval_message(msg_id, interval_us))
    return ACCEPTED


def _request_message(ap: Autopilot, link: int, msg_id: int) -> int:
    if msg_id not in REQUESTABLE:
        return FAILED
    if msg_id == telemetry.AIS_VESSEL:
        msg = ap.ais_sender.next_message(ap.ais, ap.now_s)
    else:
        msg = ap.build(msg_id)
    if msg is not None:
        ap._send(link, msg)
    return ACCEPTED


def handle_set_mode(ap: Autopilot, msg: Any, link: int) -> None:
    start = len(ap.outbox)
    result = set_mode_common(ap, msg.base_mode, msg.custom_mode)
    produced = ap.outbox[start:]  # e.g. "Flight mode change failed": after the ACK
    del ap.outbox[start:]
    _ack(ap, link, msg, mavlink.MAVLINK_MSG_ID_SET_MODE, result)
    ap.outbox.extend(produced)

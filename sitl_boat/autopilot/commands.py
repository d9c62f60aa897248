"""Handlers for incoming MAVLink messages: commands, mode, params, missions, guided targets.

COMMAND_LONG and COMMAND_INT share one handler and every command gets exactly one COMMAND_ACK
on the link it came from, UNSUPPORTED for anything ArduRover would not act on (e.g.
CONDITION_YAW). Guided targets are silently dropped outside GUIDED, as on ArduRover.
"""

from __future__ import annotations

import math
from collections.abc import Callable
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


# ---------------------------------------------------------------------------------------------
# message handlers
# ---------------------------------------------------------------------------------------------
def handle_set_mode(ap: Autopilot, msg: Any, link: int) -> None:
    start = len(ap.outbox)
    result = set_mode_common(ap, msg.base_mode, msg.custom_mode)
    produced = ap.outbox[start:]  # e.g. "Flight mode change failed": after the ACK
    del ap.outbox[start:]
    _ack(ap, link, msg, mavlink.MAVLINK_MSG_ID_SET_MODE, result)
    ap.outbox.extend(produced)


def handle_request_data_stream(ap: Autopilot, msg: Any, link: int) -> None:
    ap.request_data_stream(link, msg.req_stream_id, msg.req_message_rate, msg.start_stop)


NO_INDEX = 65535
"""PARAM_VALUE.param_index when ArduPilot does not know or say it (-1 as uint16)."""


def _send_param(ap: Autopilot, link: int | None, name: str, index: int = NO_INDEX) -> None:
    """One PARAM_VALUE. ArduPilot puts the real index only in PARAM_REQUEST_LIST replies and
    in answers to a read *by index* (GCS_Param.cpp: reply.param_index = req.param_index);
    a read by name and every PARAM_SET reply carry 65535 (seen in a real ArduRover tlog)."""
    params = ap.params
    ap._send(link, mavlink.MAVLink_param_value_message(
        name.encode("ascii"), params.get(name), int(params.spec(name).ptype), len(params),
        index))


def handle_param_request_list(ap: Autopilot, msg: Any, link: int) -> None:
    telemetry.send_banner(ap, link)
    for index, name in enumerate(ap.params.names):
        _send_param(ap, link, name, index)


def _param_id(msg: Any) -> str:
    raw = msg.param_id
    if isinstance(raw, bytes):
        raw = raw.decode("ascii", "replace")
    return str(raw).split("\x00", 1)[0].strip()


def handle_param_request_read(ap: Autopilot, msg: Any, link: int) -> None:
    if msg.param_index >= 0:
        name = ap.params.name_at(msg.param_index)
        if name is not None:
            _send_param(ap, link, name, msg.param_index)
        return
    name = _param_id(msg)
    if name in ap.params:
        _send_param(ap, link, name)


def handle_param_set(ap: Autopilot, msg: Any, link: int) -> None:
    name = _param_id(msg)
    if name not in ap.params or not math.isfinite(msg.param_value):
        return
    if ap.params.spec(name).read_only:
        ap.statustext(4, f"Param write denied ({name})")
        _send_param(ap, link, name)
        return
    ap.params.set(name, msg.param_value)
    _send_param(ap, None, name)


def handle_set_attitude_target(ap: Autopilot, msg: Any, link: int) -> None:
    if ap.mode != Mode.GUIDED:
        ap.counters.dropped_guided += 1
        return
    ap.apply_guided(guided.from_attitude_target(
        msg.type_mask, tuple(msg.q), msg.body_yaw_rate, msg.thrust, ap.wp_speed_mps))


def handle_set_position_target_local_ned(ap: Autopilot, msg: Any, link: int) -> None:
    if ap.mode != Mode.GUIDED:
        ap.counters.dropped_guided += 1
        return
    origin = ap.est.origin
    origin_xy = (origin.x_east_m, origin.y_north_m) if origin is not None else None
    ap.apply_guided(guided.from_position_target_local(
        msg.type_mask, msg.coordinate_frame, msg.x, msg.y, msg.vx, msg.vy, msg.yaw,
        msg.yaw_rate, ap.est.x_east_m, ap.est.y_north_m, ap.est.heading_rad, origin_xy,
        ap.wp_speed_mps))


def handle_set_position_target_global_int(ap: Autopilot, msg: Any, link: int) -> None:
    if ap.mode != Mode.GUIDED:
        ap.counters.dropped_guided += 1
        return
    ap.apply_guided(guided.from_position_target_global(
        msg.type_mask, msg.coordinate_frame, msg.lat_int, msg.lon_int, msg.vx, msg.vy,
        msg.yaw, msg.yaw_rate, ap.wp_speed_mps))


def handle_mission_count(ap: Autopilot, msg: Any, link: int) -> None:
    ap.mission.handle_count(msg, link, ap.now_s)


def handle_mission_item(ap: Autopilot, msg: Any, link: int) -> None:
    if ap.mission.handle_item(msg, link, ap.now_s):
        return
    if msg.current == 2 and getattr(msg, "mission_type", 0) == 0:
        # "guided mode" waypoint (GCS fly-to-here), accepted only in GUIDED
        result = 1  # MAV_MISSION_ERROR
        if ap.mode == Mode.GUIDED:
            x, y = (msg.x, msg.y) if msg.get_type() == "MISSION_ITEM_INT" else \
                (round(msg.x * 1e7), round(msg.y * 1e7))
            if guided.valid_latlon_e7(x, y):
                ap.guided_goto(guided.PositionTarget(lat_e7=int(x), lon_e7=int(y)))
                result = 0
        ap._send(link, mavlink.MAVLink_mission_ack_message(
            msg.get_srcSystem(), msg.get_srcComponent(), result, 0))
        return
    ap.counters.ignored += 1


def handle_mission_request_list(ap: Autopilot, msg: Any, link: int) -> None:
    ap.mission.handle_request_list(msg, link)


def handle_mission_request(ap: Autopilot, msg: Any, link: int) -> None:
    ap.mission.handle_request(msg, link)


def handle_mission_clear_all(ap: Autopilot, msg: Any, link: int) -> None:
    ap.mission.handle_clear_all(msg, link)


def handle_mission_set_current(ap: Autopilot, msg: Any, link: int) -> None:
    if not ap.set_mission_current(msg.seq):
        ap._send(link, telemetry.mission_current(ap))


def handle_mission_ack(ap: Autopilot, msg: Any, link: int) -> None:
    """The end of a download; nothing to do."""


def handle_heartbeat(ap: Autopilot, msg: Any, link: int) -> None:
    """Ground-station heartbeats keep links alive; the autopilot has no GCS failsafe here."""


def handle_timesync(ap: Autopilot, msg: Any, link: int) -> None:
    """GCS_MAVLINK::handle_timesync: a request (tc1 == 0) is answered on its link with the
    vehicle's boot time in nanoseconds as tc1 and the request's ts1 echoed; a response to a
    request of ours carries nothing the autopilot uses."""
    if int(msg.tc1) != 0:
        return
    # tc1 0 would read as another request: at boot time 0 the answer says 1 ns
    now_ns = max(1, round(ap.now_s * 1e9))
    ap._send(link, mavlink.MAVLink_timesync_message(now_ns, int(msg.ts1)))


Handler = Callable[["Autopilot", Any, int], None]

HANDLERS: dict[str, Handler] = {
    "COMMAND_LONG": handle_command,
    "COMMAND_INT": handle_command,
    "SET_MODE": handle_set_mode,
    "REQUEST_DATA_STREAM": handle_request_data_stream,
    "PARAM_REQUEST_LIST": handle_param_request_list,
    "PARAM_REQUEST_READ": handle_param_request_read,
    "PARAM_SET": handle_param_set,
    "SET_ATTITUDE_TARGET": handle_set_attitude_target,
    "SET_POSITION_TARGET_LOCAL_NED": handle_set_position_target_local_ned,
    "SET_POSITION_TARGET_GLOBAL_INT": handle_set_position_target_global_int,
    "MISSION_COUNT": handle_mission_count,
    "MISSION_ITEM_INT": handle_mission_item,
    "MISSION_ITEM": handle_mission_item,
    "MISSION_REQUEST_LIST": handle_mission_request_list,
    "MISSION_REQUEST_INT": handle_mission_request,
    "MISSION_REQUEST": handle_mission_request,
    "MISSION_CLEAR_ALL": handle_mission_clear_all,
    "MISSION_SET_CURRENT": handle_mission_set_current,
    "MISSION_ACK": handle_mission_ack,
    "HEARTBEAT": handle_heartbeat,
    "TIMESYNC": handle_timesync,
}

"""Handlers for the incoming MAVLink messages other than commands: data-stream requests,
params, guided targets, missions, heartbeats and TIMESYNC; and `HANDLERS`, the table of every
handler by message name (commands and SET_MODE from `commands`).

Each handler gets the autopilot as `state.AutopilotSurface` with the message and its link, so
none imports `core`. Guided targets are silently dropped outside GUIDED, as on ArduRover.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from sitl_boat.autopilot import guided, telemetry
from sitl_boat.autopilot.commands import handle_command, handle_set_mode
from sitl_boat.autopilot.modes import Mode

if TYPE_CHECKING:
    from sitl_boat.autopilot.state import AutopilotSurface as Autopilot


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

"""Asking a new link for the telemetry guidance needs: SET_MESSAGE_INTERVAL one message at a
time (an ack names only the command, so the next waits for it), REQUEST_DATA_STREAM for a
message the autopilot refuses (older firmware), and HOME_POSITION. Pure.
"""

from __future__ import annotations

from typing import Any

from papf_companion.guidance.outputs import Outbox
from papf_companion.mavlink import messages as mm
from papf_companion.mavlink.vehicle import VehicleLink
from papf_companion.service.config import TelemetryConfig

# MAVLink message ids the service asks for (ardupilotmega dialect).
MSG_GLOBAL_POSITION_INT = 33
MSG_ATTITUDE = 30
MSG_VFR_HUD = 74
MSG_GPS_RAW_INT = 24
MSG_AIS_VESSEL = 301
MSG_HOME_POSITION = 242
MSG_SYS_STATUS = 1
MSG_EKF_STATUS_REPORT = 193
MSG_MISSION_CURRENT = 42
MSG_NAV_CONTROLLER_OUTPUT = 62
MSG_POSITION_TARGET_GLOBAL_INT = 87
OVERRIDE_EVIDENCE_RATE_HZ = 2.0
CMD_REQUEST_MESSAGE = 512
# REQUEST_DATA_STREAM fallback: the stream group (MAV_DATA_STREAM_*) carrying each message.
# AIS_VESSEL has no standard group (ArduPilot sends it in its ADSB group): no fallback.
STREAM_OF_MESSAGE = {
    MSG_GLOBAL_POSITION_INT: 6,  # POSITION
    MSG_ATTITUDE: 10,  # EXTRA1
    MSG_VFR_HUD: 11,  # EXTRA2
    MSG_GPS_RAW_INT: 2,  # EXTENDED_STATUS
    MSG_SYS_STATUS: 2,  # EXTENDED_STATUS
    MSG_EKF_STATUS_REPORT: 12,  # EXTRA3
    MSG_MISSION_CURRENT: 2,  # EXTENDED_STATUS
}
READINESS_RATE_HZ = 1.0
"""EKF_STATUS_REPORT rate under takeover: what says when the vehicle can arm."""
MISSION_CURRENT_RATE_HZ = 1.0
"""With goals from the mission: MISSION_CURRENT.total tells an edit in the ground station."""


class TelemetryRequests:
    def __init__(self, link: VehicleLink, cfg: TelemetryConfig, out: Outbox, *,
                 readiness: bool, mission: bool = False) -> None:
        self.link = link
        self.cfg = cfg
        self.out = out
        self.readiness = readiness
        """Also ask for SYS_STATUS and EKF_STATUS_REPORT (takeover: when can it arm)."""
        self.mission = mission
        """Also ask for MISSION_CURRENT (goals from the mission: notice edits)."""
        self._queue: list[tuple[int, float]] = []
        self._current: tuple[int, float] | None = None

    def wanted(self) -> list[tuple[int, float]]:
        t = self.cfg
        wanted = [(MSG_GLOBAL_POSITION_INT, t.position_rate_hz),
                  (MSG_ATTITUDE, t.attitude_rate_hz),
                  (MSG_VFR_HUD, t.vfr_hud_rate_hz), (MSG_GPS_RAW_INT, t.gps_raw_rate_hz)]
        if t.ais:
            wanted.append((MSG_AIS_VESSEL, t.ais_rate_hz))
        # what the vehicle navigates on: evidence of someone else's targets (override)
        wanted += [(MSG_NAV_CONTROLLER_OUTPUT, OVERRIDE_EVIDENCE_RATE_HZ),
                   (MSG_POSITION_TARGET_GLOBAL_INT, OVERRIDE_EVIDENCE_RATE_HZ)]
        if self.readiness:
            # SYS_STATUS shares GPS_RAW_INT's stream group
            wanted += [(MSG_SYS_STATUS, t.gps_raw_rate_hz),
                       (MSG_EKF_STATUS_REPORT, READINESS_RATE_HZ)]
        if self.mission:
            wanted.append((MSG_MISSION_CURRENT, MISSION_CURRENT_RATE_HZ))
        return wanted

    def start(self, now_s: float) -> None:
        """A new link (or a rebooted vehicle): ask for everything again, then HOME."""
        ts, tc = self.link.target_system, self.link.target_component
        assert ts is not None and tc is not None
        self._queue = self.wanted()
        self._current = None
        self._next(now_s)
        self.out.send(mm.command_long(ts, tc, CMD_REQUEST_MESSAGE, MSG_HOME_POSITION))

    def _next(self, now_s: float) -> None:
        ts, tc = self.link.target_system, self.link.target_component
        if ts is None or tc is None or not self._queue:
            self._current = None
            return
        msg_id, rate = self._queue.pop(0)
        self._current = (msg_id, rate)
        self.out.send_all(self.link.send_command(
            mm.set_message_interval(ts, tc, msg_id, rate), now_s))

    def on_result(self, accepted: bool, now_s: float) -> None:
        """SET_MESSAGE_INTERVAL answered (or timed out): fall back for that message only."""
        current = self._current
        if current is not None and not accepted:
            self._fallback(*current, now_s)
        self._next(now_s)

    def _fallback(self, msg_id: int, rate_hz: float, now_s: float) -> None:
        ts, tc = self.link.target_system, self.link.target_component
        if ts is None or tc is None:
            return
        stream_id = STREAM_OF_MESSAGE.get(msg_id)
        if stream_id is None:
            self.out.log(now_s, "warning", text=f"message {msg_id} could not be requested: "
                         "the autopilot refused SET_MESSAGE_INTERVAL for it")
            return
        msg: Any = mm.request_data_stream(ts, tc, stream_id, rate_hz)
        self.out.send(msg)
        self.out.log(now_s, "telemetry", fallback="REQUEST_DATA_STREAM", message_id=msg_id,
                     stream_id=stream_id)

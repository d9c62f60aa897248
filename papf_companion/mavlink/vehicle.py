"""The autopilot as the service sees it: a sans-IO state machine over decoded messages.

Fed ``(message, now_s)`` and ticked with ``now_s``; it never reads a clock, so ``now_s`` may be
simulated time running faster than the wall clock (the vehicle's own timeouts, such as
GUID_TIMEOUT, run on vehicle time too). It answers "which component is the autopilot, is it
alive, what mode, armed or not", and keeps commands and parameter reads alive across a lossy
link. It can also pace the companion's 1 Hz heartbeat (``heartbeat_interval_s``) for callers
that do not send their own.

The autopilot is picked as ArduPilot presents itself: component 1 (MAV_COMP_ID_AUTOPILOT1),
autopilot MAV_AUTOPILOT_ARDUPILOTMEGA and a vehicle type (not a ground station, onboard
computer, gimbal, camera, ...); `autopilot_component` and `autopilot_ids` override that for
other firmware. Behind MAVProxy or mavlink-router the link also carries ground-station
heartbeats and our own echo. After that only the target's messages count, and every one of
its heartbeats is checked again: one from the target's ids that does not name the same kind
of autopilot (a spoofed or mis-routed frame) is counted as ``bad_identity`` and changes
nothing. A reboot is what the vehicle's time stream confirms (`boottime.BootTimeJudge`, with
ArduPilot's firmware banner as evidence), never one message stamped in the past.
"""

from __future__ import annotations

import math
from collections import Counter, deque
from dataclasses import dataclass
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from papf_companion.mavlink import messages
from papf_companion.mavlink.boottime import LATE, REBOOTED, BootTimeJudge
from papf_companion.mavlink.codec import COMPANION_COMPONENT_ID, COMPANION_SYSTEM_ID
from papf_companion.mavlink.events import (
    ArmedChanged,
    CommandResult,
    Event,
    LinkLost,
    LinkUp,
    ModeChanged,
    ParamReceived,
    ParamRequestFailed,
    StatusText,
    VehicleRebooted,
)

NOT_AUTOPILOT_TYPES = frozenset({
    mavlink.MAV_TYPE_GENERIC, mavlink.MAV_TYPE_GCS, mavlink.MAV_TYPE_ANTENNA_TRACKER,
    mavlink.MAV_TYPE_ONBOARD_CONTROLLER, mavlink.MAV_TYPE_GIMBAL, mavlink.MAV_TYPE_ADSB,
    mavlink.MAV_TYPE_CAMERA, mavlink.MAV_TYPE_CHARGING_STATION, mavlink.MAV_TYPE_FLARM,
    mavlink.MAV_TYPE_SERVO, mavlink.MAV_TYPE_ODID, mavlink.MAV_TYPE_BATTERY,
    mavlink.MAV_TYPE_PARACHUTE, mavlink.MAV_TYPE_LOG, mavlink.MAV_TYPE_OSD, mavlink.MAV_TYPE_IMU,
    mavlink.MAV_TYPE_GPS, mavlink.MAV_TYPE_WINCH})
"""Heartbeat types that are components or ground equipment, not a vehicle to steer."""
ARDUPILOT_COMPONENT = mavlink.MAV_COMP_ID_AUTOPILOT1
ARDUPILOT_IDS = frozenset({mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA})
BANNER_PREFIXES = ("ArduRover V", "ArduPilot V", "ArduCopter V", "ArduPlane V", "ArduSub V",
                   "APM:Rover V")
"""STATUSTEXTs ArduPilot sends as its firmware banner (at boot, and on a parameter fetch)."""
PARAM_RANGES: dict[str, tuple[float, float, str, bool]] = {
    "WP_SPEED": (0.0, 50.0, "m/s", False),
    "GUID_TIMEOUT": (0.0, 3600.0, "s", True),
    "CRUISE_SPEED": (0.0, 50.0, "m/s", False),
    "CRUISE_THROTTLE": (0.0, 100.0, "%", True),
}
"""Plausible ranges (low, high, unit, whether low itself is allowed) of the parameters the
service reads. A value outside is kept as NaN (callers already treat a non-finite value as
unusable), counted as ``bad_param`` and explained in ``param_problems``: WP_SPEED = 1e30
must not scale thrust to 2e-30 silently."""


def check_param(name: str, value: float) -> str | None:
    """Why this parameter value is implausible, or None when it is fine (or unknown)."""
    limits = PARAM_RANGES.get(name)
    if not math.isfinite(value):
        return f"{name} is {value!r}, not a finite number"
    if limits is None:
        return None
    low, high, unit, low_ok = limits
    if low < value <= high or (low_ok and value == low):
        return None
    bracket = "[" if low_ok else "("
    return f"{name} = {value:g} {unit} is outside the plausible {bracket}{low:g}, {high:g}]"
STATUSTEXT_CHUNK_LEN = 50
"""STATUSTEXT.text is 50 characters; ArduPilot splits longer texts into chunks sharing an id
and ends with a shorter (NUL-terminated) chunk."""
STATUSTEXT_CHUNK_TIMEOUT_S = 2.0
STATUSTEXT_HISTORY = 100
EKF_POSITION_NEEDED = (mavlink.EKF_ATTITUDE | mavlink.EKF_VELOCITY_HORIZ
                       | mavlink.EKF_POS_HORIZ_ABS)
"""EKF_STATUS_REPORT flags a Rover needs before GUIDED and arming can work: attitude,
horizontal velocity and an absolute horizontal position (not constant-position mode)."""


def _positive(name: str, value: float) -> float:
    number = float(value)
    if not math.isfinite(number) or number <= 0.0:
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    return number


def _retries(name: str, value: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise ValueError(f"{name} must be a whole number >= 0, got {value!r}")
    return value


def _check_now(now_s: float) -> float:
    if not math.isfinite(now_s):
        raise ValueError(f"now_s must be finite, got {now_s!r}")
    return float(now_s)


def _text(value: Any) -> str:
    if isinstance(value, bytes | bytearray):
        value = bytes(value).decode("ascii", "replace")
    return str(value).split("\x00", 1)[0]


@dataclass(frozen=True, slots=True)
class Readiness:
    """Whether the autopilot reports itself able to arm and navigate now.

    ``ready`` is None while it has reported neither EKF_STATUS_REPORT nor the SYS_STATUS
    pre-arm bit (an autopilot that sends neither can only be asked).
    """

    ready: bool | None
    reason: str


def ekf_problem(flags: int) -> str | None:
    """Why these EKF_STATUS_REPORT flags cannot navigate, or None when they can."""
    if flags & mavlink.EKF_UNINITIALIZED:
        return "EKF not initialised"
    missing = EKF_POSITION_NEEDED & ~flags
    if missing or flags & mavlink.EKF_CONST_POS_MODE:
        return f"EKF has no absolute position yet (EKF_STATUS_REPORT flags {flags})"
    return None


@dataclass(slots=True)
class _PendingCommand:
    msg: Any
    sent_s: float
    sends: int = 1
    in_progress: bool = False


@dataclass(slots=True)
class _PendingParam:
    retries: int
    sent_s: float | None = None
    sends: int = 0


@dataclass(slots=True)
class _TextChunks:
    severity: int
    parts: list[str]
    started_s: float


class VehicleLink:
    """Autopilot discovery, liveness, mode/arming state, commands and parameter reads."""

    def __init__(self, *, system_id: int = COMPANION_SYSTEM_ID,
                 component_id: int = COMPANION_COMPONENT_ID, target_system: int | None = None,
                 link_timeout_s: float = 3.0, command_timeout_s: float = 1.0,
                 command_retries: int = 3, param_timeout_s: float = 1.0,
                 param_retries: int = 5, heartbeat_interval_s: float | None = None,
                 reboot_threshold_s: float = 5.0,
                 autopilot_component: int | None = ARDUPILOT_COMPONENT,
                 autopilot_ids: frozenset[int] | None = ARDUPILOT_IDS) -> None:
        self.system_id = system_id
        self.component_id = component_id
        self.wanted_system = target_system
        """Accept only the autopilot of this system id (None: the first one heard)."""
        self.link_timeout_s = _positive("link_timeout_s", link_timeout_s)
        self.command_timeout_s = _positive("command_timeout_s", command_timeout_s)
        self.command_retries = _retries("command_retries", command_retries)
        self.param_timeout_s = _positive("param_timeout_s", param_timeout_s)
        self.param_retries = _retries("param_retries", param_retries)
        self.heartbeat_interval_s = None if heartbeat_interval_s is None else \
            _positive("heartbeat_interval_s", heartbeat_interval_s)
        """When set, ``tick`` emits the companion HEARTBEAT at this interval."""
        self.reboot_threshold_ms = round(_positive("reboot_threshold_s",
                                                   reboot_threshold_s) * 1000)
        self.autopilot_component = autopilot_component
        """Only this component id is taken for the autopilot (None: any)."""
        self.autopilot_ids = autopilot_ids
        """HEARTBEAT.autopilot values taken for the autopilot (None: any but INVALID)."""
        self.boot_times = BootTimeJudge(late_s=reboot_threshold_s / 2.5,
                                        max_step_s=max(10.0, 2 * reboot_threshold_s))
        """Judges the target's time_boot_ms; its confirmed step back is the reboot."""

        self.target_system: int | None = None
        self.target_component: int | None = None
        self.connected = False
        self.last_heartbeat_s: float | None = None
        self.mode: int | None = None
        self.mode_name: str | None = None
        self.armed: bool | None = None
        self.system_status: int | None = None
        self.vehicle_type: int | None = None
        self.time_boot_ms: int | None = None
        self.params: dict[str, float] = {}
        self.param_problems: dict[str, str] = {}
        self.raw_params: dict[str, float] = {}
        """Every parameter as the vehicle reported it, implausible ones too (for preflight,
        which must name the bad value and its fix; `params` holds NaN for those)."""
        """Why a parameter's value was refused (see PARAM_RANGES), by name."""
        self.ekf_flags: int | None = None
        """The newest EKF_STATUS_REPORT.flags (None until one arrives)."""
        self.prearm_ok: bool | None = None
        """SYS_STATUS's pre-arm check bit (None until a SYS_STATUS that carries it)."""
        self.statustexts: deque[StatusText] = deque(maxlen=STATUSTEXT_HISTORY)
        self.counters: Counter[str] = Counter()
        """``other_source`` (not the autopilot), ``bad_identity`` (a heartbeat from the
        target's ids that is not the autopilot's), ``bad_boot_time`` (time_boot_ms off the
        stream), ``ack_not_for_us``, ``ack_unexpected``."""
        self._commands: dict[int, _PendingCommand] = {}
        self._params: dict[str, _PendingParam] = {}
        self._chunks: dict[int, _TextChunks] = {}
        self._next_heartbeat_s: float | None = None

    # -- queries ------------------------------------------------------------------------------
    @property
    def target(self) -> tuple[int, int] | None:
        if self.target_system is None or self.target_component is None:
            return None
        return self.target_system, self.target_component

    @property
    def pending_commands(self) -> tuple[int, ...]:
        return tuple(self._commands)

    @property
    def pending_params(self) -> tuple[str, ...]:
        return tuple(self._params)

    def readiness(self) -> Readiness:
        """What the autopilot's own reports say about arming now: the EKF flags and the
        pre-arm check bit ArduPilot keeps in SYS_STATUS (healthy while armed)."""
        reasons = []
        if self.ekf_flags is not None:
            problem = ekf_problem(self.ekf_flags)
            if problem is not None:
                reasons.append(problem)
        if self.prearm_ok is False:
            reasons.append("pre-arm checks failing (SYS_STATUS)")
        if reasons:
            return Readiness(False, "; ".join(reasons))
        if self.ekf_flags is None and self.prearm_ok is None:
            return Readiness(None, "no EKF_STATUS_REPORT or SYS_STATUS pre-arm report")
        return Readiness(True, "ready to arm")

    # -- input --------------------------------------------------------------------------------
    def on_message(self, msg: Any, now_s: float) -> list[Event]:
        """Update the state from one decoded message; the events it caused."""
        now_s = _check_now(now_s)
        kind = msg.get_type()
        source = (msg.get_srcSystem(), msg.get_srcComponent())
        if kind == "HEARTBEAT":
            return self._on_heartbeat(msg, source, now_s)
        if source != self.target:
            self.counters["other_source"] += 1
            return []
        events = self._on_boot_time(msg)
        if kind == "COMMAND_ACK":
            events += self._on_command_ack(msg, now_s)
        elif kind == "PARAM_VALUE":
            name = _text(msg.param_id)
            value = float(msg.param_value)
            self.raw_params[name] = value
            problem = check_param(name, value)
            if problem is not None:
                self.counters["bad_param"] += 1
                self.param_problems[name] = problem
                value = math.nan
            else:
                self.param_problems.pop(name, None)
            self.params[name] = value
            self._params.pop(name, None)
            events.append(ParamReceived(name, value))
        elif kind == "STATUSTEXT":
            events += self._on_statustext(msg, now_s)
        elif kind == "EKF_STATUS_REPORT":
            self.ekf_flags = int(msg.flags)
        elif kind == "SYS_STATUS" and (msg.onboard_control_sensors_present
                                       & mavlink.MAV_SYS_STATUS_PREARM_CHECK):
            self.prearm_ok = bool(msg.onboard_control_sensors_health
                                  & mavlink.MAV_SYS_STATUS_PREARM_CHECK)
        return events

    def is_autopilot_heartbeat(self, msg: Any) -> bool:
        """Does this HEARTBEAT say "an autopilot of the kind we steer" (ids aside)?"""
        if msg.autopilot == mavlink.MAV_AUTOPILOT_INVALID or msg.type in NOT_AUTOPILOT_TYPES:
            return False
        return self.autopilot_ids is None or msg.autopilot in self.autopilot_ids

    def _is_autopilot(self, msg: Any, source: tuple[int, int]) -> bool:
        if not self.is_autopilot_heartbeat(msg):
            return False
        if source == (self.system_id, self.component_id):
            return False
        if self.autopilot_component is not None and source[1] != self.autopilot_component:
            return False
        return self.wanted_system is None or source[0] == self.wanted_system

    def _on_heartbeat(self, msg: Any, source: tuple[int, int], now_s: float) -> list[Event]:
        if self.target is None:
            if not self._is_autopilot(msg, source):
                self.counters["other_source"] += 1
                return []
            self.target_system, self.target_component = source
        elif source != self.target:
            self.counters["other_source"] += 1
            return []
        elif not self.is_autopilot_heartbeat(msg) or (
                self.vehicle_type is not None and msg.type != self.vehicle_type):
            self.counters["bad_identity"] += 1
            return []
        events: list[Event] = []
        self.last_heartbeat_s = now_s
        if not self.connected:
            self.connected = True
            events.append(LinkUp(source[0], source[1]))
        self.vehicle_type = msg.type
        self.system_status = msg.system_status
        booting = msg.custom_mode == mavlink.ROVER_MODE_INITIALIZING or msg.system_status in (
            mavlink.MAV_STATE_UNINIT, mavlink.MAV_STATE_BOOT)
        restarted = booting and self.mode is not None \
            and self.mode != mavlink.ROVER_MODE_INITIALIZING
        if restarted:
            self.boot_times.boot_banner()  # its time going back next is the new boot's
        if msg.custom_mode != self.mode:
            old = self.mode_name
            self.mode = msg.custom_mode
            self.mode_name = messages.mode_name(msg.custom_mode)
            events.append(ModeChanged(old, self.mode_name, reboot=restarted))
        armed = bool(msg.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
        if armed != self.armed:
            was_armed = self.armed
            self.armed = armed
            events.append(ArmedChanged(armed, reboot=restarted and bool(was_armed)))
        return events

    def _on_boot_time(self, msg: Any) -> list[Event]:
        boot_ms = getattr(msg, "time_boot_ms", None)
        if not isinstance(boot_ms, int):
            return []
        verdict = self.boot_times.judge_ms(boot_ms)
        if not verdict.usable:
            self.counters["bad_boot_time"] += 1
            return []
        if verdict.kind != LATE:
            self.time_boot_ms = boot_ms  # the newest on the stream
        if verdict.kind == REBOOTED:
            self.ekf_flags = self.prearm_ok = None  # the new boot reports afresh
            return [VehicleRebooted()]
        return []

    def _on_command_ack(self, msg: Any, now_s: float) -> list[Event]:
        # the autopilot addresses its ack to the command's sender; behind a router we also
        # see acks meant for ground stations
        if msg.target_system not in (0, self.system_id) or \
                msg.target_component not in (0, self.component_id):
            self.counters["ack_not_for_us"] += 1
            return []
        pending = self._commands.get(msg.command)
        if pending is None:
            # e.g. the second ack when both the first send and a retry got through
            self.counters["ack_unexpected"] += 1
            return []
        if msg.result == mavlink.MAV_RESULT_IN_PROGRESS:
            # resending would restart it: wait for the final ack instead
            pending.in_progress = True
            pending.sent_s = now_s
            return []
        del self._commands[msg.command]
        return [CommandResult(msg.command, msg.result,
                              msg.result == mavlink.MAV_RESULT_ACCEPTED, False)]

    def _on_statustext(self, msg: Any, now_s: float) -> list[Event]:
        text = _text(msg.text)
        if text.startswith(BANNER_PREFIXES):
            self.boot_times.boot_banner()
        chunk_id = int(getattr(msg, "id", 0) or 0)
        if chunk_id == 0:
            return [self._text_event(msg.severity, text)]
        chunks = self._chunks.get(chunk_id)
        if chunks is None:
            chunks = self._chunks[chunk_id] = _TextChunks(msg.severity, [], now_s)
        chunks.parts.append(text)
        if len(text) < STATUSTEXT_CHUNK_LEN:
            del self._chunks[chunk_id]
            return [self._text_event(chunks.severity, "".join(chunks.parts))]
        return []

    def _text_event(self, severity: int, text: str) -> StatusText:
        event = StatusText(int(severity), text)
        self.statustexts.append(event)
        return event

    # -- output -------------------------------------------------------------------------------
    def send_command(self, msg: Any, now_s: float) -> list[Any]:
        """Send a COMMAND_LONG/COMMAND_INT and keep it until its COMMAND_ACK or timeout.

        Pending commands are keyed by command id because that is all an ack carries: a new
        command with the same id replaces the pending one.
        """
        now_s = _check_now(now_s)
        if msg.get_type() not in ("COMMAND_LONG", "COMMAND_INT"):
            raise ValueError(f"send_command takes COMMAND_LONG or COMMAND_INT, got "
                             f"{msg.get_type()}")
        self._commands[msg.command] = _PendingCommand(msg, now_s)
        return [msg]

    def cancel_command(self, command: int) -> bool:
        """Withdraw a pending command: no more resends, no CommandResult. For a request
        whose cause has cleared (a HOLD asked for during an outage that is over), which
        must not be delivered late. True if one was pending."""
        return self._commands.pop(command, None) is not None

    def request_params(self, names: list[str] | tuple[str, ...], now_s: float, *,
                       retries: int | None = None) -> list[Any]:
        """Read parameters by name; ``tick`` re-requests those that have not arrived.

        Before the autopilot is known the requests wait; while the link is down no attempt
        is spent. Values land in ``params`` with a ParamReceived each. ``retries`` (default
        ``param_retries``) 0 asks once: for a parameter the firmware may not have at all,
        where silence is the answer and re-asking only loads the link.
        """
        now_s = _check_now(now_s)
        retries = self.param_retries if retries is None else _retries("retries", retries)
        checked = [messages.check_param_name(name) for name in names]
        for name in checked:
            self._params[name] = _PendingParam(retries)
        return self._param_requests(now_s, checked)[1]

    def tick(self, now_s: float) -> tuple[list[Event], list[Any]]:
        """Time-driven work: link timeout, command retries, parameter re-reads (and the
        companion heartbeat if ``heartbeat_interval_s`` is set)."""
        now_s = _check_now(now_s)
        events: list[Event] = []
        out: list[Any] = []
        if self.heartbeat_interval_s is not None and (
                self._next_heartbeat_s is None or now_s >= self._next_heartbeat_s):
            out.append(messages.companion_heartbeat())
            self._next_heartbeat_s = now_s + self.heartbeat_interval_s
        if self.connected and self.last_heartbeat_s is not None:
            silence = now_s - self.last_heartbeat_s
            if silence > self.link_timeout_s:
                self.connected = False
                events.append(LinkLost(silence))
        # Nothing pending is the usual case, and a tick comes with every lockstep frame.
        if self._commands:
            command_events, resends = self._command_retries(now_s)
            events += command_events
            out += resends
        if self._params:
            param_events, requests = self._param_requests(now_s, list(self._params))
            events += param_events
            out += requests
        if self._chunks:
            events += self._stale_chunks(now_s)
        return events, out

    def _command_retries(self, now_s: float) -> tuple[list[Event], list[Any]]:
        events: list[Event] = []
        out: list[Any] = []
        for command, pending in list(self._commands.items()):
            waited = now_s - pending.sent_s
            if pending.in_progress:
                give_up = waited >= self.command_timeout_s * (self.command_retries + 1)
            elif waited < self.command_timeout_s:
                continue
            else:
                give_up = pending.sends > self.command_retries
            if give_up:
                del self._commands[command]
                events.append(CommandResult(command, -1, False, True))
                continue
            if pending.in_progress:
                continue
            pending.msg = _retransmission(pending.msg)
            pending.sends += 1
            pending.sent_s = now_s
            out.append(pending.msg)
        return events, out

    def _param_requests(self, now_s: float, names: list[str]) -> tuple[list[Event], list[Any]]:
        if self.target is None or not self.connected:
            return [], []
        assert self.target_system is not None and self.target_component is not None
        events: list[Event] = []
        out: list[Any] = []
        for name in names:
            pending = self._params.get(name)
            if pending is None:
                continue
            if pending.sent_s is not None and now_s - pending.sent_s < self.param_timeout_s:
                continue
            if pending.sends > pending.retries:
                del self._params[name]
                events.append(ParamRequestFailed(name, pending.sends))
                continue
            pending.sends += 1
            pending.sent_s = now_s
            out.append(messages.param_request_read(self.target_system, self.target_component,
                                                   name))
        return events, out

    def _stale_chunks(self, now_s: float) -> list[Event]:
        """A chunked STATUSTEXT whose last chunk was lost still reaches the caller."""
        events: list[Event] = []
        for chunk_id, chunks in list(self._chunks.items()):
            if now_s - chunks.started_s > STATUSTEXT_CHUNK_TIMEOUT_S:
                del self._chunks[chunk_id]
                events.append(self._text_event(chunks.severity, "".join(chunks.parts)))
        return events


def _retransmission(msg: Any) -> Any:
    """COMMAND_LONG resends carry confirmation + 1, as the MAVLink command protocol asks, so
    the autopilot can tell a retry from a new command; COMMAND_INT has no such field."""
    if msg.get_type() != "COMMAND_LONG":
        return msg
    return mavlink.MAVLink_command_long_message(
        msg.target_system, msg.target_component, msg.command, min(msg.confirmation + 1, 255),
        msg.param1, msg.param2, msg.param3, msg.param4, msg.param5, msg.param6, msg.param7)

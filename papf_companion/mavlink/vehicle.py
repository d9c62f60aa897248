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

The parts with a job of their own are beside it: `commands` (resends until the ack),
`param_reads` (reads until the value, and its plausibility), `statustext` (chunk
reassembly) and `readiness` (what the EKF flags and the pre-arm bit say).
"""

from __future__ import annotations

import math
from collections import Counter
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from papf_companion.mavlink import messages
from papf_companion.mavlink.boottime import LATE, REBOOTED, BootTimeJudge
from papf_companion.mavlink.codec import COMPANION_COMPONENT_ID, COMPANION_SYSTEM_ID
from papf_companion.mavlink.commands import PendingCommands
from papf_companion.mavlink.events import (
    ArmedChanged,
    Event,
    LinkLost,
    LinkUp,
    ModeChanged,
    VehicleRebooted,
)
from papf_companion.mavlink.param_reads import ParamReads
from papf_companion.mavlink.readiness import Readiness, readiness
from papf_companion.mavlink.statustext import StatusTexts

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
        self.counters: Counter[str] = Counter()
        """``other_source`` (not the autopilot), ``bad_identity`` (a heartbeat from the
        target's ids that is not the autopilot's), ``bad_boot_time`` (time_boot_ms off the
        stream), ``ack_not_for_us``, ``ack_unexpected``, ``bad_param``."""
        self._commands = PendingCommands(self.command_timeout_s, self.command_retries,
                                         self.counters)
        self._param_reads = ParamReads(self.param_timeout_s, self.counters)
        self.params: dict[str, float] = self._param_reads.values
        """Each parameter read, NaN for an implausible value (see `param_reads`)."""
        self.param_problems: dict[str, str] = self._param_reads.problems
        """Why a parameter's value was refused (see PARAM_RANGES), by name."""
        self.raw_params: dict[str, float] = self._param_reads.raw
        """Every parameter as the vehicle reported it, implausible ones too (for preflight,
        which must name the bad value and its fix; `params` holds NaN for those)."""
        self.ekf_flags: int | None = None
        """The newest EKF_STATUS_REPORT.flags (None until one arrives)."""
        self.prearm_ok: bool | None = None
        """SYS_STATUS's pre-arm check bit (None until a SYS_STATUS that carries it)."""
        self._texts = StatusTexts()
        self.statustexts = self._texts.history
        self._next_heartbeat_s: float | None = None

    # -- queries ------------------------------------------------------------------------------
    @property
    def target(self) -> tuple[int, int] | None:
        if self.target_system is None or self.target_component is None:
            return None
        return self.target_system, self.target_component

    @property
    def pending_commands(self) -> tuple[int, ...]:
        return tuple(self._commands.pending)

    @property
    def pending_params(self) -> tuple[str, ...]:
        return tuple(self._param_reads.pending)

    def readiness(self) -> Readiness:
        """What the autopilot's own reports say about arming now: the EKF flags and the
        pre-arm check bit ArduPilot keeps in SYS_STATUS (healthy while armed)."""
        return readiness(self.ekf_flags, self.prearm_ok)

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
            events += self._commands.on_ack(msg, now_s, self.system_id, self.component_id)
        elif kind == "PARAM_VALUE":
            events.append(self._param_reads.on_value(_text(msg.param_id),
                                                     float(msg.param_value)))
        elif kind == "STATUSTEXT":
            text = _text(msg.text)
            if text.startswith(BANNER_PREFIXES):
                self.boot_times.boot_banner()
            events += self._texts.on_message(msg, text, now_s)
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

    # -- output -------------------------------------------------------------------------------
    def send_command(self, msg: Any, now_s: float) -> list[Any]:
        """Send a COMMAND_LONG/COMMAND_INT and keep it until its COMMAND_ACK or timeout.

        Pending commands are keyed by command id because that is all an ack carries: a new
        command with the same id replaces the pending one.
        """
        return self._commands.send(msg, _check_now(now_s))

    def cancel_command(self, command: int) -> bool:
        """Withdraw a pending command: no more resends, no CommandResult. For a request
        whose cause has cleared (a HOLD asked for during an outage that is over), which
        must not be delivered late. True if one was pending."""
        return self._commands.cancel(command)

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
        checked = self._param_reads.want(names, retries)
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
        if self._commands.pending:
            command_events, resends = self._commands.due(now_s)
            events += command_events
            out += resends
        if self._param_reads.pending:
            param_events, requests = self._param_requests(now_s, list(self._param_reads.pending))
            events += param_events
            out += requests
        if self._texts.pending:
            events += self._texts.stale(now_s)
        return events, out

    def _param_requests(self, now_s: float, names: list[str]) -> tuple[list[Event], list[Any]]:
        """Re-reads are spent only once the autopilot is known and while the link is up."""
        if self.target is None or not self.connected:
            return [], []
        assert self.target_system is not None and self.target_component is not None
        return self._param_reads.requests(now_s, names, self.target_system,
                                          self.target_component)

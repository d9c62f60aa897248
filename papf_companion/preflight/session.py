"""Gather what the pre-flight checks need from a live link, on the vehicle's clock.

Connects with the service's own MAVLink layer (transport, codec, VehicleLink), waits for the
autopilot's heartbeat, reads the parameters the checks name, asks for the messages the service
will ask for (SET_MESSAGE_INTERVAL, one at a time, as the service does) and then counts what
arrives over `window_s` of vehicle time (the newest time_boot_ms), so the rates measured do
not depend on how busy the companion is. Against `sitl-boat --lockstep` it joins the
simulator's TIMESYNC handshake, so simulated time advances only as it reads.
"""

from __future__ import annotations

import asyncio
import contextlib
import time
from dataclasses import dataclass

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from papf_companion.mavlink import messages as mm
from papf_companion.mavlink.codec import MavCodec
from papf_companion.mavlink.events import CommandResult, ParamRequestFailed
from papf_companion.mavlink.transport import TransportError, open_transport
from papf_companion.mavlink.urls import parse_url
from papf_companion.mavlink.vehicle import VehicleLink
from papf_companion.preflight.checks import Observed, Settings

PARAMS = ("FRAME_CLASS", "WP_SPEED", "FS_ACTION", "FS_TIMEOUT", "FS_GCS_ENABLE",
          "FS_EKF_ACTION", "SYSID_THISMAV")
OPTIONAL_PARAMS = ("GUID_TIMEOUT", "FS_THR_ENABLE", "AIS_TYPE")
"""Asked once each: a firmware without them (Rover has no GUID_TIMEOUT) simply says nothing."""
STATUS_RATES_HZ = {"EKF_STATUS_REPORT": 2.0, "SYS_STATUS": 1.0}
SETTLE_S = 1.0
"""Vehicle seconds after the last interval request before counting (the new rates start)."""


@dataclass
class SessionResult:
    observed: Observed
    connected: bool
    problem: str = ""
    """Why the session ended early (no heartbeat, link closed, wall-clock timeout)."""


def _message_id(name: str) -> int:
    return int(getattr(mavlink, f"MAVLINK_MSG_ID_{name}"))


class _Session:
    def __init__(self, settings: Settings, window_s: float, lockstep: bool,
                 system_id: int, component_id: int) -> None:
        self.settings = settings
        self.window_s = window_s
        self.lockstep = lockstep
        self.codec = MavCodec(system_id, component_id)
        self.link = VehicleLink(system_id=system_id, component_id=component_id,
                                heartbeat_interval_s=1.0, link_timeout_s=5.0)
        self.obs = Observed()
        self.now_s = 0.0
        self.intervals: list[tuple[int, float]] = []
        self.started = False
        self.count_from_s: float | None = None
        self.params_left: set[str] = set()
        self.required_params: set[str] = set(PARAMS)

    def outgoing(self, msgs: list) -> bytes:
        return b"".join(self.codec.encode(m) for m in msgs)

    def on_message(self, msg) -> list:
        """Update from one message; the messages to send in answer."""
        out: list = []
        t_ms = getattr(msg, "time_boot_ms", None)
        if isinstance(t_ms, int) and msg.get_srcComponent() != self.codec.component_id:
            self.now_s = max(self.now_s, t_ms / 1000.0)
        kind = msg.get_type()
        if self.lockstep and kind == "TIMESYNC" and msg.tc1 == 0:
            out.append(mm.timesync(max(1, time.monotonic_ns()), msg.ts1))
        for event in self.link.on_message(msg, self.now_s):
            if isinstance(event, ParamRequestFailed):
                self.params_left.discard(event.name)
            elif isinstance(event, CommandResult) and event.command == \
                    mavlink.MAV_CMD_SET_MESSAGE_INTERVAL:
                out += self._next_interval()
        if kind == "PARAM_VALUE":
            self.params_left.discard(str(msg.param_id).split("\x00")[0])
        if self.link.target is None:
            return out
        if kind == "HEARTBEAT" and (msg.get_srcSystem(), msg.get_srcComponent()) == \
                self.link.target:
            self.obs.autopilot, self.obs.vehicle_type = int(msg.autopilot), int(msg.type)
            if not self.started:
                out += self._start()
        if (msg.get_srcSystem(), msg.get_srcComponent()) != self.link.target:
            return out
        if kind == "GPS_RAW_INT":
            self.obs.gps_fix_type = int(msg.fix_type)
            sats = int(msg.satellites_visible)
            self.obs.gps_satellites = None if sats == 255 else sats
        elif kind == "AIS_VESSEL":
            self.obs.ais_mmsis.add(int(msg.MMSI))
        start = self.count_from_s
        if start is not None and start <= self.now_s < start + self.window_s:
            self.obs.counts[kind] = self.obs.counts.get(kind, 0) + 1
        return out

    def _start(self) -> list:
        self.started = True
        n = self.settings.serial_port
        self.required_params = {*PARAMS, f"SERIAL{n}_PROTOCOL", f"SERIAL{n}_BAUD"}
        out = self.link.request_params(sorted(self.required_params), self.now_s)
        out += self.link.request_params(list(OPTIONAL_PARAMS), self.now_s, retries=0)
        self.params_left = self.required_params | set(OPTIONAL_PARAMS)
        rates = dict(self.settings.rates_hz)
        rates.update(STATUS_RATES_HZ)
        if self.settings.ais_wanted:
            rates["AIS_VESSEL"] = 5.0
        self.intervals = [(_message_id(n), r) for n, r in rates.items() if r > 0]
        return out + self._next_interval()

    def _next_interval(self) -> list:
        ts, tc = self.link.target_system, self.link.target_component
        if ts is None or tc is None:
            return []
        if not self.intervals:
            if self.count_from_s is None:
                self.count_from_s = self.now_s + SETTLE_S
            return []
        msg_id, rate = self.intervals.pop(0)
        return self.link.send_command(mm.set_message_interval(ts, tc, msg_id, rate),
                                      self.now_s)

    def tick(self) -> list:
        events, out = self.link.tick(self.now_s)
        for event in events:
            if isinstance(event, ParamRequestFailed):
                self.params_left.discard(event.name)
            elif isinstance(event, CommandResult) and event.command == \
                    mavlink.MAV_CMD_SET_MESSAGE_INTERVAL:
                out += self._next_interval()
        return out

    @property
    def done(self) -> bool:
        start = self.count_from_s
        return start is not None and self.now_s >= start + self.window_s and \
            not (self.params_left & self.required_params)

    def finish(self) -> Observed:
        self.obs.params = dict(self.link.raw_params)
        self.obs.ekf_flags = self.link.ekf_flags
        self.obs.prearm_ok = self.link.prearm_ok
        self.obs.window_s = self.window_s
        return self.obs


async def gather(url: str, settings: Settings, *, window_s: float = 5.0,
                 timeout_s: float = 60.0, lockstep: bool = False, system_id: int = 1,
                 component_id: int = 191) -> SessionResult:
    """Connect, ask, listen for `window_s` vehicle seconds; give up after `timeout_s` wall."""
    session = _Session(settings, window_s, lockstep, system_id, component_id)
    try:
        transport = await open_transport(parse_url(url))
    except TransportError as exc:
        return SessionResult(session.finish(), False, str(exc))
    problem = ""
    deadline = time.monotonic() + timeout_s
    try:
        if lockstep:
            transport.send(session.outgoing([mm.timesync(0, max(1, time.monotonic_ns()))]))
        transport.send(session.outgoing(session.tick()))
        while not session.done:
            left = deadline - time.monotonic()
            if left <= 0:
                problem = (f"gave up after {timeout_s:g} s of wall time" if session.started
                           else f"no autopilot HEARTBEAT from {url} within {timeout_s:g} s")
                break
            try:
                data = await asyncio.wait_for(transport.recv(), min(left, 1.0))
            except TimeoutError:
                transport.send(session.outgoing(session.tick()))
                continue
            out: list = []
            for msg in session.codec.feed(data):
                out += session.on_message(msg)
            out += session.tick()
            if out:
                transport.send(session.outgoing(out))
    except ConnectionError as exc:
        problem = f"link closed: {exc}"
    finally:
        with contextlib.suppress(Exception):
            await transport.close()
    return SessionResult(session.finish(), session.started, problem)

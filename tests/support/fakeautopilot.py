"""A scripted fake autopilot: a loopback TCP server that speaks MAVLink through pymavlink.

It sends what its script says, when the script says (seconds after a client connects), from
whichever (system, component) each step names, so one script can play the autopilot, a ground
station and an impostor; it answers COMMAND_LONG/COMMAND_INT with an ACCEPTED ack when
`ack_commands` is set; and it records every message it receives, decoded, with the bytes it
came in. `send()` adds frames at any moment. With `signing_key` it signs what it sends (as
ArduPilot does once a key is set) and reports for each received frame whether it was signed.
"""

from __future__ import annotations

import contextlib
import socket
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

HEARTBEAT_INTERVAL_S = 1.0


@dataclass
class Step:
    """Send `msg` `at_s` seconds after the client connected, from (src_system, src_comp)."""

    at_s: float
    msg: Any
    src_system: int = 1
    src_component: int = 1


@dataclass
class Received:
    msg: Any
    wall_s: float
    signed: bool


@dataclass
class FakeAutopilot:
    script: list[Step] = field(default_factory=list)
    heartbeat: bool = True
    """Send ArduRover's heartbeat (system 1, component 1, GUIDED, armed) once a second."""
    ack_commands: bool = True
    signing_key: bytes | None = None
    on_message: Callable[[Any], list[Any]] | None = None
    """Called for each received message; what it returns is sent from (1, 1)."""
    received: list[Received] = field(default_factory=list)
    port: int = 0

    def __post_init__(self) -> None:
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self._sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self._sock.bind(("127.0.0.1", 0))
        self._sock.listen(4)
        self._sock.settimeout(0.1)  # so that closing never waits on a blocked accept
        self.port = self._sock.getsockname()[1]
        self._senders: dict[tuple[int, int], mavlink.MAVLink] = {}
        self._conn: socket.socket | None = None
        self._send_lock = threading.Lock()
        self._stop = threading.Event()
        self._parser = mavlink.MAVLink(None, 1, 1)
        self._parser.robust_parsing = True
        if self.signing_key is not None:
            self._parser.signing.secret_key = self.signing_key
        self._thread = threading.Thread(target=self._serve, daemon=True)

    # -- control ------------------------------------------------------------------------------
    def __enter__(self) -> FakeAutopilot:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join(5)
        self._sock.close()

    def send(self, msg: Any, src_system: int = 1, src_component: int = 1) -> None:
        """Encode and send one message now (dropped when no client is connected)."""
        key = (src_system, src_component)
        mav = self._senders.get(key)
        if mav is None:
            mav = self._senders[key] = mavlink.MAVLink(None, src_system, src_component)
            if self.signing_key is not None and key == (1, 1):
                mav.signing.secret_key = self.signing_key
                mav.signing.sign_outgoing = True
                mav.signing.link_id = 0
                mav.signing.timestamp = _signing_now()
        with self._send_lock:
            conn = self._conn
            if conn is None:
                return
            data = msg.pack(mav)
            with contextlib.suppress(OSError):
                conn.sendall(data)

    def of_type(self, kind: str) -> list[Any]:
        return [r.msg for r in self.received if r.msg.get_type() == kind]

    def wait_for(self, kind: str, timeout_s: float = 10.0,
                 predicate: Callable[[Any], bool] = lambda m: True) -> Any:
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            for r in list(self.received):
                if r.msg.get_type() == kind and predicate(r.msg):
                    return r.msg
            time.sleep(0.02)
        raise AssertionError(f"the fake autopilot received no matching {kind} in {timeout_s} s")

    # -- the server -----------------------------------------------------------------------------
    def _serve(self) -> None:
        while not self._stop.is_set():
            try:
                conn, _ = self._sock.accept()
            except TimeoutError:
                continue
            except OSError:
                return
            conn.settimeout(0.05)
            with self._send_lock:
                self._conn = conn
            self._session(conn)
            with self._send_lock:
                self._conn = None
            conn.close()

    def _session(self, conn: socket.socket) -> None:
        start = time.monotonic()
        pending = sorted(self.script, key=lambda s: s.at_s)
        next_heartbeat = start
        while not self._stop.is_set():
            now = time.monotonic()
            if self.heartbeat and now >= next_heartbeat:
                self.send(ardurover_heartbeat())
                next_heartbeat = now + HEARTBEAT_INTERVAL_S
            while pending and now - start >= pending[0].at_s:
                step = pending.pop(0)
                self.send(step.msg, step.src_system, step.src_component)
            try:
                data = conn.recv(65536)
            except TimeoutError:
                continue
            except OSError:
                return
            if not data:
                return
            for msg in self._parser.parse_buffer(data) or []:
                self._received(msg)

    def _received(self, msg: Any) -> None:
        if msg.get_type() == "BAD_DATA":
            return
        signed = bool(getattr(msg, "_signed", False))
        self.received.append(Received(msg, time.monotonic(), signed))
        if self.ack_commands and msg.get_type() in ("COMMAND_LONG", "COMMAND_INT"):
            self.send(mavlink.MAVLink_command_ack_message(
                msg.command, mavlink.MAV_RESULT_ACCEPTED, 0, 0,
                msg.get_srcSystem(), msg.get_srcComponent()))
        if self.on_message is not None:
            for reply in self.on_message(msg):
                self.send(reply)


def _signing_now() -> int:
    """MAVLink 2 signing timestamp: 10 us units since 2015-01-01 00:00:00 UTC."""
    return int((time.time() - 1420070400) * 100_000)


def ardurover_heartbeat(custom_mode: int = 15, armed: bool = True) -> Any:
    """The heartbeat ArduRover sends (GUIDED is custom mode 15)."""
    base = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | (
        mavlink.MAV_MODE_FLAG_SAFETY_ARMED if armed else 0)
    return mavlink.MAVLink_heartbeat_message(
        mavlink.MAV_TYPE_SURFACE_BOAT, mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA, base, custom_mode,
        mavlink.MAV_STATE_ACTIVE, 3)


def global_position(time_boot_ms: int, lat_deg: float = 47.0, lon_deg: float = 8.0,
                    vn_mps: float = 1.0, ve_mps: float = 0.0) -> Any:
    return mavlink.MAVLink_global_position_int_message(
        time_boot_ms, round(lat_deg * 1e7), round(lon_deg * 1e7), 0, 0,
        round(vn_mps * 100), round(ve_mps * 100), 0, 0)

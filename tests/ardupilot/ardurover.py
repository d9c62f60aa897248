"""ArduRover SITL as a subprocess, and a ground station that watches it from SERIAL0.

The SITL runs from a scratch folder (it writes eeprom.bin and its logs there) with the motorboat
frame and ArduPilot's motorboat defaults, paced at a speed-up against the wall clock: its
lockstep is for its own physics back-ends, not for a MAVLink client, so these runs are judged
by what happened (goals, clearance, final mode), never by how long they took.

SERIAL0 (TCP 5760 + 10 x instance) holds the boot until a client connects: the ground station
here is that client, and the service uses SERIAL1 (5762 + 10 x instance) as a companion on its
own telemetry port would. The ground station records the simulator's own state (SIM_STATE:
where the boat really is, not the EKF's belief), the vehicle's heartbeats and texts, each with
the vehicle time of the newest time_boot_ms before it.
"""

from __future__ import annotations

import contextlib
import os
import socket
import subprocess
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as mavlink

GCS_SERIAL, COMPANION_SERIAL = 0, 2
"""Port offsets of SERIAL0 and SERIAL1 from the instance's base port 5760."""
VEHICLE = (1, 1)
WALL_GUARD_S = 120.0
"""Wall seconds after which a wait is taken to hang: a guard, never what decides a result."""
STATE_RATE_HZ = 4.0
RATES_HZ = {
    mavlink.MAVLINK_MSG_ID_SIM_STATE: STATE_RATE_HZ,
    mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: STATE_RATE_HZ,
    mavlink.MAVLINK_MSG_ID_VFR_HUD: 2.0,
    mavlink.MAVLINK_MSG_ID_SYS_STATUS: 1.0,
    mavlink.MAVLINK_MSG_ID_EKF_STATUS_REPORT: 1.0,
    mavlink.MAVLINK_MSG_ID_GPS_RAW_INT: 1.0,
}


def port_of(instance: int, serial_offset: int) -> int:
    return 5760 + 10 * instance + serial_offset


def _free(port: int) -> bool:
    with socket.socket() as s:
        try:
            s.bind(("0.0.0.0", port))
        except OSError:
            return False
    return True


def free_instance(first: int = 0) -> int:
    """An instance number whose serial ports are all free (the SITL binds 0.0.0.0)."""
    worker = os.environ.get("PYTEST_XDIST_WORKER", "gw0")
    base = first + 5 * int(worker[2:] or 0) if worker.startswith("gw") else first
    for n in range(base, base + 200):
        if all(_free(port_of(n, k)) for k in range(4)):
            return n
    raise AssertionError("no free SITL instance ports")


@dataclass
class ArduRoverProcess:
    proc: subprocess.Popen[bytes]
    instance: int
    cwd: Path

    @property
    def gcs_port(self) -> int:
        return port_of(self.instance, GCS_SERIAL)

    @property
    def companion_port(self) -> int:
        return port_of(self.instance, COMPANION_SERIAL)

    def output(self) -> str:
        path = self.cwd / "ardurover.out"
        return path.read_text(errors="replace")[-3000:] if path.exists() else ""


def start_ardurover(binary: Path, defaults: tuple[Path, ...], home: dict[str, float],
                    cwd: Path, speedup: float, instance: int) -> ArduRoverProcess:
    """Start the motorboat SITL at `home` (lat_deg, lon_deg, alt_m, heading_deg), eeprom wiped."""
    cwd.mkdir(parents=True, exist_ok=True)
    cmd = [str(binary), "--model", "motorboat", "--defaults", ",".join(map(str, defaults)),
           f"-I{instance}", "-w", "--speedup", f"{speedup:g}", "--home",
           f"{home['lat_deg']},{home['lon_deg']},{home.get('alt_m', 0.0)},"
           f"{home.get('heading_deg', 0.0)}"]
    out = open(cwd / "ardurover.out", "wb")  # noqa: SIM115 - the child keeps it
    try:
        proc = subprocess.Popen(cmd, cwd=cwd, stdout=out, stderr=subprocess.STDOUT,
                                stdin=subprocess.DEVNULL)
    finally:
        out.close()
    return ArduRoverProcess(proc, instance, cwd)


@dataclass
class Record:
    t_s: float
    """Vehicle time: the newest time_boot_ms from the vehicle before this message."""
    msg: Any


@dataclass
class GroundStation:
    """A pymavlink client on SERIAL0, read in a thread for the whole run."""

    sitl: ArduRoverProcess
    records: list[Record] = field(default_factory=list)
    now_s: float = -1.0

    def __post_init__(self) -> None:
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self.m: Any = None
        self._thread: threading.Thread | None = None

    def connect(self, wall_guard_s: float = 60.0) -> None:
        """Connect (the SITL may still be starting: this connection lets its boot go on)."""
        end = time.monotonic() + wall_guard_s
        while True:
            if self.sitl.proc.poll() is not None:
                raise AssertionError(f"ardurover exited ({self.sitl.proc.returncode}):\n"
                                     f"{self.sitl.output()}")
            try:
                self.m = mavutil.mavlink_connection(
                    f"tcp:127.0.0.1:{self.sitl.gcs_port}", source_system=255,
                    source_component=190, autoreconnect=False, retries=0)
                break
            except OSError as exc:
                if time.monotonic() > end:
                    raise AssertionError(f"SERIAL0 never accepted ({exc}):\n"
                                         f"{self.sitl.output()}") from None
                time.sleep(0.2)
        if self.m.wait_heartbeat(timeout=wall_guard_s) is None:
            raise AssertionError(f"no heartbeat from ardurover:\n{self.sitl.output()}")
        for msg_id, hz in RATES_HZ.items():
            self.command(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, msg_id, 1e6 / hz)
        self._thread = threading.Thread(target=self._read, daemon=True)
        self._thread.start()

    def command(self, command: int, *params: float) -> None:
        p = [*params, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0][:7]
        self.m.mav.command_long_send(1, 1, command, 0, *p)

    def set_mode(self, mode: int) -> None:
        self.command(mavlink.MAV_CMD_DO_SET_MODE, mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, mode)

    def _read(self) -> None:
        next_hb = 0.0
        while not self._stop.is_set():
            if time.monotonic() >= next_hb:
                self.m.mav.heartbeat_send(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID,
                                          0, 0, 0)
                next_hb = time.monotonic() + 1.0
            try:
                msg = self.m.recv_match(blocking=True, timeout=0.2)
            except (OSError, ValueError):
                return
            if msg is None or msg.get_type() == "BAD_DATA":
                continue
            with self._lock:
                if (msg.get_srcSystem(), msg.get_srcComponent()) == VEHICLE and hasattr(
                        msg, "time_boot_ms"):
                    self.now_s = max(self.now_s, msg.time_boot_ms / 1000.0)
                self.records.append(Record(self.now_s, msg))

    def close(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(5.0)
        if self.m is not None:
            with contextlib.suppress(OSError):
                self.m.close()

    # --- reading what arrived ---------------------------------------------------------------
    def snapshot(self) -> list[Record]:
        with self._lock:
            return list(self.records)

    def from_vehicle(self, kind: str, since: int = 0) -> list[Record]:
        return [r for r in self.snapshot()[since:] if r.msg.get_type() == kind
                and (r.msg.get_srcSystem(), r.msg.get_srcComponent()) == VEHICLE]

    def wait_until(self, done: Callable[[], bool], what: str,
                   wall_guard_s: float = WALL_GUARD_S) -> float:
        """Poll `done` until true; the vehicle time then. The wall guard only catches hangs."""
        end = time.monotonic() + wall_guard_s
        while time.monotonic() < end:
            if done():
                return self.now_s
            if self.sitl.proc.poll() is not None:
                raise AssertionError(f"ardurover exited while waiting for {what}:\n"
                                     f"{self.sitl.output()}")
            time.sleep(0.05)
        raise AssertionError(f"hang: no {what} within {wall_guard_s:g} s of wall time "
                             f"(vehicle time {self.now_s:.1f} s)")

    def wait_vehicle_time(self, t_s: float, wall_guard_s: float = WALL_GUARD_S) -> float:
        return self.wait_until(lambda: self.now_s >= t_s, f"vehicle time {t_s:.1f} s",
                               wall_guard_s)

    def mode(self) -> tuple[int, bool] | None:
        """(custom_mode, armed) of the vehicle's newest heartbeat."""
        beats = self.from_vehicle("HEARTBEAT")
        if not beats:
            return None
        hb = beats[-1].msg
        return int(hb.custom_mode), bool(hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)

    def wait_mode(self, mode: int, wall_guard_s: float = WALL_GUARD_S) -> float:
        return self.wait_until(lambda: (self.mode() or (-1, False))[0] == mode,
                               f"mode {mode} in the vehicle's heartbeat", wall_guard_s)

    def ready(self) -> bool:
        """Armable as a ground station would judge it: 3-D fix, EKF horizontal position,
        pre-arm checks passing (SYS_STATUS health bit)."""
        gps = self.from_vehicle("GPS_RAW_INT")
        ekf = self.from_vehicle("EKF_STATUS_REPORT")
        sys = self.from_vehicle("SYS_STATUS")
        prearm = mavlink.MAV_SYS_STATUS_PREARM_CHECK
        return bool(gps and gps[-1].msg.fix_type >= 3 and ekf
                    and ekf[-1].msg.flags & mavlink.EKF_POS_HORIZ_ABS and sys
                    and sys[-1].msg.onboard_control_sensors_health & prearm)

    def texts(self) -> list[tuple[float, str]]:
        return [(r.t_s, r.msg.text) for r in self.from_vehicle("STATUSTEXT")]

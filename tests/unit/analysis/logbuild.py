"""Reading tlogs the plain pymavlink way, and building small tlogs byte by byte in tests.

The reference reading is exactly what a pymavlink user gets: `mavutil.mavlink_connection(path)`
iterated with `recv_match(blocking=False)` to the end, with the MAVLink 2 ardupilotmega dialect
(what `mavlogdump.py` selects).
"""

from __future__ import annotations

import os
import struct
from collections import Counter
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as mavlink

TLOG_DIR = Path(__file__).resolve().parents[2] / "data" / "tlogs"
"""The committed test logs: real autopilots' and the simulator's (see its README)."""
NOISY_MISSION = "sitl_boat_mission_gcs_noisy.tlog"
"""Built in the test run from the mission log by :func:`noisy_log`."""
FIXTURE_LOGS = sorted(p.name for p in TLOG_DIR.glob("*.tlog"))
LOGS = [*FIXTURE_LOGS, NOISY_MISSION]
KEPT_TYPES = frozenset({
    "HEARTBEAT", "GLOBAL_POSITION_INT", "GPS_RAW_INT", "ATTITUDE", "STATUSTEXT", "AIS_VESSEL",
    "SET_ATTITUDE_TARGET", "SET_POSITION_TARGET_GLOBAL_INT", "PARAM_VALUE", "AUTOPILOT_VERSION",
    "NAV_CONTROLLER_OUTPUT",
})
"""Types whose pymavlink objects the reference keeps for value checks."""
T0_US = 1_700_000_000_000_000


@contextmanager
def mavlink2_dialect() -> Iterator[None]:
    """pymavlink's module-level dialect switched to MAVLink 2 ardupilotmega, then restored."""
    old_env = os.environ.get("MAVLINK20")
    old_module, old_name = mavutil.mavlink, mavutil.current_dialect
    os.environ["MAVLINK20"] = "1"
    mavutil.set_dialect("ardupilotmega")
    try:
        yield
    finally:
        if old_env is None:
            os.environ.pop("MAVLINK20", None)
        else:
            os.environ["MAVLINK20"] = old_env
        mavutil.mavlink, mavutil.current_dialect = old_module, old_name


@dataclass
class Reference:
    counts: Counter[str] = field(default_factory=Counter)
    bad_reasons: Counter[str] = field(default_factory=Counter)
    kept: dict[str, list[Any]] = field(default_factory=dict)
    first_timestamp: float | None = None
    last_timestamp: float | None = None
    """tlog stamps of the first and last good message."""

    def of(self, name: str) -> list[Any]:
        return self.kept.get(name, [])


def pymavlink_read(path: Path) -> Reference:
    """The plain pymavlink iteration over a tlog."""
    ref = Reference()
    with mavlink2_dialect():
        conn = mavutil.mavlink_connection(str(path))
        try:
            while True:
                msg = conn.recv_match(blocking=False)
                if msg is None:
                    break
                kind = msg.get_type()
                if kind == "BAD_DATA":
                    ref.bad_reasons[msg.reason] += 1
                    continue
                ref.counts[kind] += 1
                if ref.first_timestamp is None:
                    ref.first_timestamp = msg._timestamp
                ref.last_timestamp = msg._timestamp
                if kind in KEPT_TYPES:
                    ref.kept.setdefault(kind, []).append(msg)
        finally:
            conn.close()
    return ref


# --- building tlogs in tests ---------------------------------------------------------------
def packer(system: int = 1, component: int = 1) -> mavlink.MAVLink:
    return mavlink.MAVLink(None, srcSystem=system, srcComponent=component)


def record(frame: bytes, t_us: int) -> bytes:
    """One tlog record: big-endian microseconds, then the frame."""
    return struct.pack(">Q", t_us) + frame


def heartbeat(mav: mavlink.MAVLink, custom_mode: int = 0, armed: bool = False,
              mav_type: int = mavlink.MAV_TYPE_SURFACE_BOAT, v1: bool = False) -> bytes:
    base = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    if armed:
        base |= mavlink.MAV_MODE_FLAG_SAFETY_ARMED
    msg = mavlink.MAVLink_heartbeat_message(mav_type, mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA, base,
                                            custom_mode, mavlink.MAV_STATE_ACTIVE, 3)
    return bytes(msg.pack(mav, force_mavlink1=v1))


def position(mav: mavlink.MAVLink, t_ms: int, lat_deg: float, lon_deg: float,
             vn_mps: float = 0.0, ve_mps: float = 0.0, hdg_cdeg: int = 0) -> bytes:
    msg = mavlink.MAVLink_global_position_int_message(
        t_ms, round(lat_deg * 1e7), round(lon_deg * 1e7), 0, 0, round(vn_mps * 100),
        round(ve_mps * 100), 0, hdg_cdeg)
    return bytes(msg.pack(mav))


def attitude(mav: mavlink.MAVLink, t_ms: int, yaw_ned_rad: float) -> bytes:
    msg = mavlink.MAVLink_attitude_message(t_ms, 0.0, 0.0, yaw_ned_rad, 0.0, 0.0, 0.0)
    return bytes(msg.pack(mav))


def simple_log(seconds: int = 10, rate_hz: int = 5, with_position: bool = True) -> bytes:
    """A clean boat log: 1 Hz heartbeats (GUIDED, armed), ATTITUDE and optionally positions.

    Vehicle time runs at the wall clock; the boat heads east at 1 m/s from 50 N, 1 W.
    """
    mav = packer()
    out = bytearray()
    for i in range(seconds * rate_hz):
        t_ms = 1000 + i * 1000 // rate_hz
        t_us = T0_US + t_ms * 1000
        if i % rate_hz == 0:
            out += record(heartbeat(mav, custom_mode=15, armed=True), t_us)
        out += record(attitude(mav, t_ms, 1.5707963), t_us + 10)
        if with_position:
            east_m = t_ms / 1000.0
            lon = -1.0 + east_m / (111_320.0 * 0.6427876)
            out += record(position(mav, t_ms, 50.0, lon, 0.0, 1.0, 9000), t_us + 20)
    return bytes(out)


def gcs_heartbeat(mav: mavlink.MAVLink) -> bytes:
    msg = mavlink.MAVLink_heartbeat_message(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID,
                                            0, 0, 0, 3)
    return bytes(msg.pack(mav))


def boat_log(
    n: int = 400,
    dt_s: float = 0.1,
    boot_ms: Callable[[int], int] | None = None,
    wall_s: Callable[[int], float] | None = None,
    vehicle: Callable[[int], bool] = lambda i: True,
    gcs_every: int = 0,
) -> bytes:
    """n samples dt_s apart of a boat going north at about 1.1 m/s from 50 N, 1.2 W.

    Each sample has the vehicle's GLOBAL_POSITION_INT and ATTITUDE, every tenth a vehicle
    heartbeat (GUIDED, armed) first; `boot_ms(i)` and `wall_s(i)` replace the sample's
    time_boot_ms and tlog stamp (default: both at 1x from 1 s / T0), `vehicle(i)` False leaves
    the vehicle out of sample i, and `gcs_every` adds a ground station heartbeat every so many
    samples (whether the vehicle is heard or not).
    """
    mav, gcs = packer(), packer(255, 190)
    out = bytearray()
    for i in range(n):
        t_ms = boot_ms(i) if boot_ms else 1000 + round(i * dt_s * 1000)
        t_us = round((wall_s(i) if wall_s else T0_US * 1e-6 + i * dt_s) * 1e6)
        if gcs_every and i % gcs_every == 0:
            out += record(gcs_heartbeat(gcs), t_us)
        if not vehicle(i):
            continue
        if i % 10 == 0:
            out += record(heartbeat(mav, custom_mode=15, armed=True), t_us)
        out += record(position(mav, t_ms, 50.0 + i * 1e-6, -1.2, 1.1, 0.0, 0), t_us)
        out += record(attitude(mav, t_ms, 0.0), t_us)
    return bytes(out)


def records(data: bytes) -> list[bytes]:
    """Split a clean tlog into its records (the frames' length bytes say where)."""
    out, pos = [], 0
    while pos < len(data):
        magic, length = data[pos + 8], data[pos + 9]
        size = 8 + length + (12 if magic == 0xFD else 8)
        if magic == 0xFD and data[pos + 10] & mavlink.MAVLINK_IFLAG_SIGNED:
            size += mavlink.MAVLINK_SIGNATURE_BLOCK_LEN
        out.append(data[pos : pos + size])
        pos += size
    return out


def v2_frame(msg_id: int, payload: bytes, flags: int = 0) -> bytes:
    """A MAVLink 2 frame with any id and flags (the CRC is not checked for unknown ids)."""
    header = struct.pack("<BBBBBBBHB", 0xFD, len(payload), flags, 0, 0, 1, 1, msg_id & 0xFFFF,
                         msg_id >> 16)
    return header + payload + b"\x12\x34"


# --- the warts of ArduPilot's autotest tlog, on a clean recorded log ------------------------
CONSOLE_TEXT = b"Init ArduRover\nFree RAM: 131072\nArduPilot Ready\n"
"""Console text logged one byte per record before the frames, as the autotest's tlog starts."""
UNSTAMPED_TEXT = b"AP: EKF3 IMU0 initialised\n" * 3
"""Text with no stamps at all: the reader has to slide over it to the next plausible stamp."""
JUNK = b"\x00\x01\x02 line noise \x03\x04"
"""Junk between records (no MAVLink start byte in it)."""
JUNK_EVERY = 500
UNKNOWN_IDS = (0xABCDE, 0xABCDF, 0xBCDEF)
"""Message ids outside the dialect, one frame each, before records 1250, 2250 and 3250."""


def noisy_log(data: bytes) -> bytes:
    """``data`` (a clean tlog) with console text and unstamped text before the first record,
    ``JUNK`` before every ``JUNK_EVERY``-th record and a frame of each ``UNKNOWN_IDS``."""
    recs = records(data)
    first_stamp = recs[0][:8]
    out = bytearray()
    for c in CONSOLE_TEXT:
        out += first_stamp + bytes([c])
    out += UNSTAMPED_TEXT
    unknown = {1250 + 1000 * k: msg_id for k, msg_id in enumerate(UNKNOWN_IDS)}
    for i, rec in enumerate(recs):
        if i and i % JUNK_EVERY == 0:
            out += JUNK
        if i in unknown:
            out += rec[:8] + v2_frame(unknown[i], b"\x01\x02\x03\x04")
        out += rec
    return bytes(out)

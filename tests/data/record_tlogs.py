"""Record the simulator's test logs into tests/data/tlogs/ (run once; the logs are committed).

    .venv/bin/python tests/data/record_tlogs.py [--out DIR]

Each log is one `sitl-boat` run on tests/data/boat_traffic.yaml, driven by a pymavlink ground
station (system 255, component 190) the way an operator and a companion drive a boat:

* ``sitl_boat_guided_ais.tlog``: the simulator's own ``--tlog`` (frames both ways, stamped in
  simulated time) at ``--speedup 5``: MANUAL, HOLD and arm, GUIDED heading + thrust
  (SET_ATTITUDE_TARGET), the targets stopped until the 3 s guided timeout fires, GUIDED
  velocity (SET_POSITION_TARGET_GLOBAL_INT), HOLD and disarm; AIS_VESSEL from six vessels.
* ``sitl_boat_mission_gcs.tlog``: the ground station's own log (pymavlink's
  ``setup_logfile``: frames received, stamped with the wall clock on arrival) at
  ``--speedup 25``, so vehicle time runs 25 times as fast as the stamps: MANUAL, a mission
  uploaded and driven in AUTO, MANUAL and disarm.

Commands are timed on the vehicle's clock (``time_boot_ms`` of the telemetry), so a run does
the same on a slow or a busy machine, to within a telemetry period. The plans below are what
the tests take as known inputs. Each run also writes the simulator's truth log and prints the
true distance travelled, which the logs' README states.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pymap3d
from pymavlink import mavutil, mavwp

HERE = Path(__file__).resolve().parent
SCENARIO = HERE / "boat_traffic.yaml"
OUT = HERE / "tlogs"
SITL_BOAT = Path(sys.executable).parent / "sitl-boat"
HOME = (50.78, -1.2)
"""The scenario's home (lat, lon degrees): the origin of the mission's local metres."""

GUIDED_LOG = "sitl_boat_guided_ais.tlog"
GUIDED_SPEEDUP = 5.0
GUIDED_SEED = 1
GUIDED_DURATION_S = 140.0
HOLD_AT_S = 35.0
GUIDED_AT_S = 45.0
ATTITUDE_LEGS = ((45.0, 70.0, 90.0, 0.5), (70.0, 90.0, 30.0, 0.75))
"""(from s, to s, heading deg, thrust): SET_ATTITUDE_TARGET, type_mask 39, every TARGET_S."""
TIMEOUT_WAIT_UNTIL_S = 100.0
"""No targets from the last attitude leg's end to here: GUID_TIMEOUT (3 s) fires once."""
VELOCITY_LEGS = ((100.0, 115.0, -1.5, 0.0), (115.0, 125.0, 0.0, 1.0))
"""(from s, to s, north m/s, east m/s): SET_POSITION_TARGET_GLOBAL_INT, type_mask 3527."""
FINAL_HOLD_AT_S = 125.0
DISARM_AT_S = 132.0
TARGET_S = 0.25
"""Re-send period of the guided targets in vehicle seconds (ArduRover needs >= 1 Hz)."""
AIS_INTERVAL_US = 200_000

MISSION_LOG = "sitl_boat_mission_gcs.tlog"
MISSION_SPEEDUP = 25.0
MISSION_SEED = 2
MISSION_DURATION_S = 260.0
MISSION_AT_S = 35.0
MISSION_EN_M = ((0.0, 150.0), (80.0, 150.0), (80.0, 0.0), (0.0, 0.0))
"""NAV_WAYPOINTs in local metres (east, north) from home, after item 0 (home)."""

MODES = {"MANUAL": 0, "HOLD": 4, "AUTO": 10, "GUIDED": 15}
STREAM_HZ = {  # MAV_DATA_STREAM id: rate
    mavutil.mavlink.MAV_DATA_STREAM_RAW_SENSORS: 1,
    mavutil.mavlink.MAV_DATA_STREAM_EXTENDED_STATUS: 2,
    mavutil.mavlink.MAV_DATA_STREAM_RC_CHANNELS: 1,
    mavutil.mavlink.MAV_DATA_STREAM_POSITION: 10,
    mavutil.mavlink.MAV_DATA_STREAM_EXTRA1: 10,
    mavutil.mavlink.MAV_DATA_STREAM_EXTRA2: 4,
    mavutil.mavlink.MAV_DATA_STREAM_EXTRA3: 2,
}


def route_length_m() -> float:
    """The mission's track from home through every waypoint (what AUTO drives)."""
    points = [(0.0, 0.0), *MISSION_EN_M]
    return sum(math.dist(a, b) for a, b in itertools.pairwise(points))


class Sitl:
    """One sitl-boat process on a free loopback port, stopped by its own duration."""

    def __init__(self, *args: str) -> None:
        cmd = [str(SITL_BOAT), "--listen", "tcp:127.0.0.1:0", "--scenario", str(SCENARIO), *args]
        print("+", " ".join(cmd), flush=True)
        self.proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                     text=True)
        assert self.proc.stdout is not None
        line = self.proc.stdout.readline()
        if "listening on tcp:127.0.0.1:" not in line:
            self.proc.kill()
            raise SystemExit(f"sitl-boat did not start: {line!r}")
        self.port = int(line.split("tcp:127.0.0.1:")[1].split()[0])

    def wait(self, timeout_s: float = 120.0) -> None:
        if self.proc.wait(timeout_s) != 0:
            err = self.proc.stderr.read() if self.proc.stderr else ""
            raise SystemExit(f"sitl-boat failed: {err}")


class Station:
    """A pymavlink ground station that keeps reading and does its work on vehicle time."""

    def __init__(self, port: int, logfile: Path | None = None) -> None:
        self.m = mavutil.mavlink_connection(f"tcp:127.0.0.1:{port}", source_system=255,
                                            source_component=190, autoreconnect=False)
        if logfile is not None:
            self.m.setup_logfile(str(logfile))
        self.t_s = 0.0
        """Vehicle time: the latest time_boot_ms heard."""
        self.texts: list[str] = []
        self.acks: list[Any] = []
        self._next_heartbeat_s = 0.0

    def _read(self) -> Any | None:
        msg = self.m.recv_match(blocking=True, timeout=0.01)
        if msg is None:
            return None
        kind = msg.get_type()
        if hasattr(msg, "time_boot_ms") and msg.get_srcSystem() == 1:
            self.t_s = max(self.t_s, msg.time_boot_ms / 1000.0)
        if kind == "STATUSTEXT":
            self.texts.append(msg.text)
        elif kind == "COMMAND_ACK":
            self.acks.append(msg)
        if self.t_s >= self._next_heartbeat_s:  # a ground station's 1 Hz heartbeat
            self.m.mav.heartbeat_send(mavutil.mavlink.MAV_TYPE_GCS,
                                      mavutil.mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
            self._next_heartbeat_s = self.t_s + 1.0
        return msg

    def until(self, done: Callable[[], bool], what: str, wall_timeout_s: float = 60.0,
              every_s: float | None = None, tick: Callable[[], None] | None = None) -> None:
        """Read until ``done()``, calling ``tick`` every ``every_s`` of vehicle time."""
        end = time.monotonic() + wall_timeout_s
        next_tick = self.t_s
        while not done():
            if time.monotonic() > end:
                raise SystemExit(f"timed out waiting for {what} (vehicle t={self.t_s:.1f} s)")
            if tick is not None and every_s is not None and self.t_s >= next_tick:
                tick()
                next_tick = self.t_s + every_s
            self._read()

    def until_time(self, t_s: float, every_s: float | None = None,
                   tick: Callable[[], None] | None = None) -> None:
        self.until(lambda: self.t_s >= t_s, f"t={t_s} s", every_s=every_s, tick=tick)

    def command(self, command: int, *params: float) -> None:
        """COMMAND_LONG, re-sent until ACCEPTED (a mode or arm fails until the EKF is ready)."""
        p = [*params, *[0.0] * (7 - len(params))]
        for _ in range(10):
            self.acks.clear()
            self.m.mav.command_long_send(1, 1, command, 0, *p)
            self.until(lambda: any(a.command == command for a in self.acks),
                       f"COMMAND_ACK {command}", wall_timeout_s=10.0)
            if any(a.command == command and a.result == 0 for a in self.acks):
                return
            self.until_time(self.t_s + 1.0)
        raise SystemExit(f"command {command} {params} refused")

    def mode(self, name: str) -> None:
        self.command(mavutil.mavlink.MAV_CMD_DO_SET_MODE,
                     mavutil.mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, MODES[name])

    def arm(self, armed: bool) -> None:
        self.command(mavutil.mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1.0 if armed else 0.0)

    def boot(self) -> None:
        """Streams at the test rates once the vehicle is up, then wait for a good EKF."""
        self.until(lambda: self.t_s >= 1.5, "the first telemetry")
        for stream, hz in STREAM_HZ.items():
            self.m.mav.request_data_stream_send(1, 1, stream, hz, 1)
        self.command(mavutil.mavlink.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES, 1.0)
        self.until(lambda: any("using GPS" in t for t in self.texts), "the EKF using GPS")

    def close(self) -> None:
        self.m.close()
        if self.m.logfile is not None:  # pymavlink leaves its log open
            self.m.logfile.close()


def _attitude_target(st: Station, heading_deg: float, thrust: float) -> Callable[[], None]:
    half = math.radians(heading_deg) / 2
    q = [math.cos(half), 0.0, 0.0, math.sin(half)]  # yaw about NED down: compass heading
    return lambda: st.m.mav.set_attitude_target_send(
        round(st.t_s * 1000), 1, 1, 39, q, 0.0, 0.0, 0.0, thrust)


def _velocity_target(st: Station, north_mps: float, east_mps: float) -> Callable[[], None]:
    def send() -> None:
        gpi = st.m.messages.get("GLOBAL_POSITION_INT")
        lat, lon = (gpi.lat, gpi.lon) if gpi is not None else (0, 0)
        st.m.mav.set_position_target_global_int_send(
            round(st.t_s * 1000), 1, 1, mavutil.mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
            3527, lat, lon, 0.0, north_mps, east_mps, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    return send


def record_guided(out: Path, truth: Path) -> None:
    sitl = Sitl("--speedup", f"{GUIDED_SPEEDUP:g}", "--seed", str(GUIDED_SEED),
                "--duration-s", f"{GUIDED_DURATION_S:g}", "--tlog", str(out / GUIDED_LOG),
                "--truth", str(truth))
    st = Station(sitl.port)
    st.boot()
    st.command(mavutil.mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, 301, AIS_INTERVAL_US)
    st.m.mav.param_request_list_send(1, 1)  # the banner and every parameter, WP_SPEED too
    st.until_time(HOLD_AT_S)
    st.mode("HOLD")
    st.arm(True)
    st.until_time(GUIDED_AT_S)
    st.mode("GUIDED")
    for _, end_s, heading_deg, thrust in ATTITUDE_LEGS:
        st.until_time(end_s, TARGET_S, _attitude_target(st, heading_deg, thrust))
    st.until_time(TIMEOUT_WAIT_UNTIL_S)
    if sum("target not received" in t for t in st.texts) != 1:
        raise SystemExit(f"expected one guided timeout, got {st.texts}")
    for _, end_s, north_mps, east_mps in VELOCITY_LEGS:
        st.until_time(end_s, TARGET_S, _velocity_target(st, north_mps, east_mps))
    st.until_time(FINAL_HOLD_AT_S)
    st.mode("HOLD")
    st.until_time(DISARM_AT_S)
    st.arm(False)
    st.until_time(GUIDED_DURATION_S - 2.0)
    st.close()
    sitl.wait()


def _upload_mission(st: Station) -> None:
    loader = mavwp.MAVWPLoader(target_system=1, target_component=1)
    points = [(0.0, 0.0), *MISSION_EN_M]  # item 0 is home
    for seq, (east_m, north_m) in enumerate(points):
        lat, lon, _ = pymap3d.enu2geodetic(east_m, north_m, 0.0, *HOME, 0.0)
        loader.add(mavutil.mavlink.MAVLink_mission_item_int_message(
            1, 1, seq, mavutil.mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
            mavutil.mavlink.MAV_CMD_NAV_WAYPOINT, 0, 1, 0, 0, 0, 0, round(lat * 1e7),
            round(lon * 1e7), 0))
    st.m.waypoint_count_send(loader.count())
    acked: list[Any] = []
    while not acked:
        msg = st._read()
        if msg is None:
            continue
        if msg.get_type() in ("MISSION_REQUEST", "MISSION_REQUEST_INT"):
            st.m.mav.send(loader.wp(msg.seq))
        elif msg.get_type() == "MISSION_ACK":
            acked.append(msg)
    if acked[0].type != mavutil.mavlink.MAV_MISSION_ACCEPTED:
        raise SystemExit(f"mission refused: {acked[0]}")


def record_mission(out: Path, truth: Path) -> None:
    sitl = Sitl("--speedup", f"{MISSION_SPEEDUP:g}", "--seed", str(MISSION_SEED),
                "--duration-s", f"{MISSION_DURATION_S:g}", "--truth", str(truth))
    st = Station(sitl.port, logfile=out / MISSION_LOG)
    st.boot()
    st.until_time(MISSION_AT_S)
    _upload_mission(st)
    st.arm(True)
    st.mode("AUTO")
    st.until(lambda: any("Mission Complete" in t for t in st.texts), "the mission's end",
             wall_timeout_s=120.0)
    st.until_time(st.t_s + 5.0)
    st.mode("MANUAL")
    st.arm(False)
    st.until_time(min(st.t_s + 10.0, MISSION_DURATION_S - 2.0))
    st.close()
    sitl.wait()


def true_distance_m(truth: Path) -> float:
    """Path length of the own ship's true positions in the simulator's truth log."""
    xy = [(r["own"]["x_m"], r["own"]["y_m"]) for r in map(json.loads, truth.open())
          if "own" in r]
    return sum(math.dist(a, b) for a, b in itertools.pairwise(xy))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=OUT, help=f"directory (default {OUT})")
    args = parser.parse_args(argv)
    os.environ["MAVLINK20"] = "1"  # the simulator speaks MAVLink 2: so does the station
    mavutil.set_dialect("ardupilotmega")
    args.out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        for name, record in ((GUIDED_LOG, record_guided), (MISSION_LOG, record_mission)):
            truth = Path(tmp) / f"{name}.truth.jsonl"
            record(args.out, truth)
            size = (args.out / name).stat().st_size
            print(f"{name}: {size} bytes, true distance {true_distance_m(truth):.1f} m")
    print(f"mission route {route_length_m():.1f} m")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Loop latency of the running service: a position report in, the guided target out.

The benchmark plays the autopilot. It listens on a loopback TCP port, starts
``papf-companion run`` as a subprocess that connects to it, and speaks ArduRover's MAVLink
(ardupilotmega dialect, system 1 component 1): HEARTBEAT of an armed surface boat,
PARAM_VALUE for the parameters the service reads, COMMAND_ACK for its commands (obeying mode
changes), and 10 AIS contacts (traffic within a few hundred metres, one AIS_VESSEL per cycle
in round-robin, as ArduPilot's AIS at 5 Hz sends them). The generated config has 10 static
obstacles beside a northbound route, engagement `wait`, and the tlog and event log on, as
deployed. The vehicle streams in HOLD for a few seconds first, then the operator selects
GUIDED (the service asks a vehicle it finds already in GUIDED for HOLD on its first cycle,
as WP_SPEED is not read yet).

Each cycle is one guidance period of vehicle time (0.2 s at 5 Hz) compressed into a wall
period (default 20 ms, so ``clock.time_scale`` = 10): vehicle time between cycles then agrees
with the messages' time_boot_ms as on a boat, and the service's own timer (heartbeat, command
retries, the no-telemetry cycle) keeps its true rate relative to the telemetry. A cycle writes
ATTITUDE + GLOBAL_POSITION_INT in one send() and times from it to the recv() that brings the
guided target (SET_ATTITUDE_TARGET, or SET_POSITION_TARGET_GLOBAL_INT for ``command:
velocity``): an upper bound of the service's latency, loopback and the wake-ups of both
processes included. Heartbeats (1 s of vehicle time apart) and AIS go out after the target,
in the gap, so they load the service as real traffic does without being timed.

Side by side: the time inside the service (from its own tlog stamps: chunk read -> target
sent) and the planner alone (`moving_obstacles` + `plan` on the same scene, in this process),
so the shares of planning, of the rest of the service and of the link are visible. The
service's events.jsonl is read back to check it planned with 10 contacts and 10 obstacles.

    .venv/bin/python bench/loop_latency.py                   # table
    .venv/bin/python bench/loop_latency.py --json            # one JSON object
    .venv/bin/python bench/loop_latency.py --cycles 3000 --command attitude
"""

from __future__ import annotations

import argparse
import json
import math
import os
import select
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from collections import Counter
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from papf_companion.geodesy import LocalFrame
from papf_companion.mavlink.messages import mode_name
from papf_companion.planning import Goal, OwnShip, PlannerInputs, PlannerMemory, plan
from papf_companion.planning.angles import wrap_pi
from papf_companion.planning.moving import moving_obstacles
from papf_companion.planning.moving_inputs import MovingContact, MovingParams
from papf_companion.service.config import chart_obstacles, load_service_config

TARGET_P99_LATENCY_US = 5000
ORIGIN_LAT_DEG, ORIGIN_LON_DEG = 50.78, -1.2
PERIOD_S = 0.2
"""One guidance period of vehicle time (guidance.rate_hz 5, telemetry position 5 Hz)."""
BOOT_S = 120.0
"""Vehicle time of the first cycle: the autopilot has been up for two minutes."""
OWN_SPEED_MPS = 2.0
WP_SPEED_MPS = 2.0
HEARTBEAT_EVERY_CYCLES = 5
PREROLL_CYCLES = 25
"""Periods of telemetry in HOLD before the operator selects GUIDED: the service has read its
parameters and has a fix by then, as it would on a boat."""
TARGET_TIMEOUT_S = 0.1
"""Wall time to wait for a target before the cycle counts as missed."""
MAX_CONSECUTIVE_MISSES = 5
CONNECT_TIMEOUT_S = 30.0
SHUTDOWN_TIMEOUT_S = 10.0
N_OBSTACLES = 10
LINK_TIMEOUT_S = 10.0
MAX_ESTIMATE_AGE_S = 5.0
"""Vehicle-time limits of the safety layer, widened from 3 s and 1 s: time-scaled, a 50 ms
stall of either process on a shared machine would read as a 1 s telemetry gap and end the run
in HOLD. They are thresholds only; no work on the measured path depends on them."""
GUIDED_MODE = mavlink.ROVER_MODE_GUIDED
TARGET_TYPES = {"attitude": "SET_ATTITUDE_TARGET", "velocity": "SET_POSITION_TARGET_GLOBAL_INT"}


class BenchError(RuntimeError):
    """The run is not a valid measurement (no targets, a service failure, a wrong scene)."""


# --- the scene: own ship, static obstacles and traffic, in local ENU metres -------------------
@dataclass(frozen=True)
class Contact:
    """One AIS vessel moving at constant velocity from (x0_m, y0_m) at BOOT_S."""

    mmsi: int
    x0_m: float
    y0_m: float
    speed_mps: float
    course_enu_rad: float
    length_m: float = 15.0
    beam_m: float = 5.0

    def velocity_mps(self) -> tuple[float, float]:
        return (self.speed_mps * math.cos(self.course_enu_rad),
                self.speed_mps * math.sin(self.course_enu_rad))

    def at(self, t_s: float) -> tuple[float, float]:
        vx, vy = self.velocity_mps()
        dt = t_s - BOOT_S
        return self.x0_m + vx * dt, self.y0_m + vy * dt


NORTH = math.pi / 2.0
CONTACTS = (
    Contact(235200001, 30.0, 120.0, 1.6, NORTH),  # slower, ahead: we overtake at 30 m
    Contact(235200002, -35.0, 260.0, 1.7, NORTH),
    Contact(235200003, 90.0, -60.0, 2.3, NORTH),  # overtaking us
    Contact(235200004, -110.0, 40.0, 2.0, NORTH),
    Contact(235200005, 150.0, 200.0, 1.9, NORTH),
    Contact(235200006, -170.0, -150.0, 2.2, NORTH),
    Contact(235200007, 220.0, 0.0, 2.0, NORTH + math.radians(8.0), 25.0, 7.0),  # converging
    Contact(235200008, -240.0, 300.0, 1.8, NORTH),
    Contact(235200009, 280.0, -250.0, 2.1, NORTH),
    Contact(235200010, -300.0, 100.0, 2.0, NORTH - math.radians(5.0), 40.0, 10.0),
)


def own_at(t_s: float) -> tuple[float, float]:
    """Own ship on its route: due north from the origin at OWN_SPEED_MPS."""
    return 0.0, OWN_SPEED_MPS * (t_s - BOOT_S)


def obstacle_polygons(route_m: float) -> list[list[list[float]]]:
    """Ten islets alternating either side of the route, inside the predictive range."""
    spacing = route_m / N_OBSTACLES
    out = []
    for i in range(N_OBSTACLES):
        cx, cy = (55.0 if i % 2 else -55.0), (i + 0.5) * spacing
        ring = []
        for k in range(10):
            a = 2.0 * math.pi * k / 10
            r = 12.0 if k % 2 else 9.0
            ring.append([round(cx + r * math.cos(a), 2), round(cy + r * math.sin(a), 2)])
        out.append(ring)
    return out


def service_config(command: str, time_scale: float, route_m: float) -> dict[str, Any]:
    """The service YAML as data: config/service.yaml's settings on the benchmark's scene."""
    return {
        "name": "loop_latency",
        "connection": {"url": "tcp:127.0.0.1:5760", "link_timeout_s": LINK_TIMEOUT_S},
        "clock": {"time_scale": time_scale},
        "guidance": {"rate_hz": 1.0 / PERIOD_S, "command": command, "engagement": "wait",
                     "max_estimate_age_s": MAX_ESTIMATE_AGE_S},
        "origin": {"lat_deg": ORIGIN_LAT_DEG, "lon_deg": ORIGIN_LON_DEG},
        "goals": {"acceptance_radius_m": 10.0,
                  "waypoints": [{"x_m": 0.0, "y_m": round(route_m + 300.0, 1)}]},
        "chart": {"margin_m": 3.0,
                  "obstacles": [{"name": f"islet_{i}", "polygon": ring}
                                for i, ring in enumerate(obstacle_polygons(route_m))]},
        "planner": {"variant": "papf", "cruise_speed_mps": 2.0, "max_speed_mps": 2.0,
                    "min_speed_mps": 0.8, "turn_rate_max_degps": 20.0},
        "logs": {"tlog": True, "events": True, "estimate_every_s": 1.0},
    }


# --- the autopilot's side of the link ---------------------------------------------------------
def _cdeg(heading_enu_rad: float) -> int:
    """ENU heading -> compass centidegrees in [0, 36000)."""
    return round(math.degrees(math.pi / 2.0 - heading_enu_rad) % 360.0 * 100.0) % 36000


@dataclass
class Autopilot:
    """Encodes the vehicle's messages and answers the companion's requests."""

    frame: LocalFrame
    sock: socket.socket
    mode: int = mavlink.ROVER_MODE_HOLD
    armed: bool = True
    mav: Any = field(init=False)
    parser: Any = field(init=False)
    mode_requests: list[int] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
        self.parser = mavlink.MAVLink(None)
        self.parser.robust_parsing = True

    def pack(self, msg: Any) -> bytes:
        data = bytes(msg.pack(self.mav))
        self.mav.seq = (self.mav.seq + 1) % 256  # only MAVLink.send advances it
        return data

    def heartbeat(self) -> bytes:
        base = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | (
            mavlink.MAV_MODE_FLAG_SAFETY_ARMED if self.armed else 0)
        return self.pack(mavlink.MAVLink_heartbeat_message(
            mavlink.MAV_TYPE_SURFACE_BOAT, mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA, base, self.mode,
            mavlink.MAV_STATE_ACTIVE, 3))

    def attitude(self, t_s: float) -> bytes:
        yaw_ned_rad = wrap_pi(math.pi / 2.0 - NORTH)
        return self.pack(mavlink.MAVLink_attitude_message(
            round(t_s * 1000.0), 0.0, 0.0, yaw_ned_rad, 0.0, 0.0, 0.0))

    def telemetry(self, t_s: float) -> bytes:
        """ATTITUDE then GLOBAL_POSITION_INT for vehicle time t_s, as one buffer."""
        x, y = own_at(t_s)
        lat, lon = self.frame.to_geodetic(x, y)
        gpi = mavlink.MAVLink_global_position_int_message(
            round(t_s * 1000.0), round(lat * 1e7), round(lon * 1e7), 0, 0,
            round(OWN_SPEED_MPS * 100.0), 0, 0, _cdeg(NORTH))
        return self.attitude(t_s) + self.pack(gpi)

    def ais(self, contact: Contact, t_s: float) -> bytes:
        x, y = contact.at(t_s)
        lat, lon = self.frame.to_geodetic(x, y)
        flags = (mavlink.AIS_FLAGS_POSITION_ACCURACY | mavlink.AIS_FLAGS_VALID_COG
                 | mavlink.AIS_FLAGS_VALID_VELOCITY | mavlink.AIS_FLAGS_VALID_DIMENSIONS
                 | mavlink.AIS_FLAGS_VALID_NAME)
        bow = round(contact.length_m * 0.6)
        port = round(contact.beam_m / 2.0)
        return self.pack(mavlink.MAVLink_ais_vessel_message(
            contact.mmsi, round(lat * 1e7), round(lon * 1e7), _cdeg(contact.course_enu_rad),
            _cdeg(contact.course_enu_rad), round(contact.speed_mps * 100.0), 0, 0, 70,
            bow, round(contact.length_m) - bow, port, round(contact.beam_m) - port, b"",
            f"VESSEL {contact.mmsi % 100}".encode(), 0, flags))

    def answer(self, msg: Any) -> bytes:
        """The vehicle's reply to one companion message (b"" when none is due)."""
        kind = msg.get_type()
        if kind == "PARAM_REQUEST_READ":
            name = msg.param_id.split("\x00", 1)[0] if isinstance(msg.param_id, str) else \
                msg.param_id.decode("ascii", "replace").split("\x00", 1)[0]
            # a Rover has no GUID_TIMEOUT (its guided timeout is fixed): no answer for it
            values = {"WP_SPEED": WP_SPEED_MPS}
            if name not in values:
                return b""
            return self.pack(mavlink.MAVLink_param_value_message(
                name.encode("ascii"), values[name], mavlink.MAV_PARAM_TYPE_REAL32,
                len(values), 65535))
        if kind == "COMMAND_LONG":
            out = self.pack(mavlink.MAVLink_command_ack_message(
                msg.command, mavlink.MAV_RESULT_ACCEPTED, 0, 0, msg.get_srcSystem(),
                msg.get_srcComponent()))
            if msg.command == mavlink.MAV_CMD_DO_SET_MODE:
                self.mode = int(msg.param2)
                self.mode_requests.append(self.mode)
                out += self.heartbeat()
            elif msg.command == mavlink.MAV_CMD_COMPONENT_ARM_DISARM:
                self.armed = msg.param1 > 0.5
                out += self.heartbeat()
            return out
        return b""


# --- one run against one service process ------------------------------------------------------
@dataclass
class RunResult:
    command: str
    latencies_us: list[float]
    missed: int
    unsolicited_targets: int
    first_measured_t_s: float
    run_dir: Path
    service_cpu_us_per_period: float | None
    """The service's CPU time per guidance period over the measured cycles: the cycle, the
    AIS and heartbeats in the gap, its timer."""
    internal_us: list[float] = field(default_factory=list)


def _stderr_tail(path: Path, lines: int = 15) -> str:
    try:
        return "\n".join(path.read_text(errors="replace").splitlines()[-lines:])
    except OSError:
        return ""


def _recv_messages(ap: Autopilot, data: bytes) -> list[Any]:
    return [m for m in (ap.parser.parse_buffer(data) or ()) if m.get_type() != "BAD_DATA"]


def _handle(ap: Autopilot, msgs: Iterable[Any], target_type: str) -> int:
    """Answer the companion's requests; the number of guided targets among `msgs`."""
    targets = 0
    replies = b""
    for msg in msgs:
        if msg.get_type() == target_type:
            targets += 1
        else:
            replies += ap.answer(msg)
    if replies:
        ap.sock.sendall(replies)
    return targets


def _drain(ap: Autopilot, target_type: str) -> int:
    """Read whatever is waiting without blocking; the number of targets in it."""
    targets = 0
    while select.select([ap.sock], [], [], 0.0)[0]:
        data = ap.sock.recv(65536)
        if not data:
            raise BenchError("the service closed the connection")
        targets += _handle(ap, _recv_messages(ap, data), target_type)
    return targets


def _await_target(ap: Autopilot, target_type: str, sent_ns: int) -> float | None:
    """Microseconds from `sent_ns` to the recv() that brought a target; None on timeout."""
    deadline = time.perf_counter() + TARGET_TIMEOUT_S
    while True:
        remaining = deadline - time.perf_counter()
        if remaining <= 0.0 or not select.select([ap.sock], [], [], remaining)[0]:
            return None
        data = ap.sock.recv(65536)
        arrived_ns = time.perf_counter_ns()  # before parsing: our decode is not the service's
        if not data:
            raise BenchError("the service closed the connection")
        if _handle(ap, _recv_messages(ap, data), target_type):
            return (arrived_ns - sent_ns) / 1000.0


def process_cpu_s(pid: int) -> float | None:
    """User + system CPU seconds of a process so far (Linux /proc; None elsewhere)."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except (OSError, IndexError):
        return None
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _modes(ap: Autopilot) -> str:
    return ", ".join(mode_name(m) for m in ap.mode_requests)


def _sleep_until(t_wall_s: float) -> None:
    """Sleep, never spin: a spinning client would take a core from the service it times."""
    if (left := t_wall_s - time.perf_counter()) > 0.0:
        time.sleep(left)


def run_service(command: str, cycles: int, warmup: int, wall_period_s: float,
                tmp: Path) -> RunResult:
    """Start the service, play the autopilot for warmup + cycles periods, stop it."""
    total = warmup + cycles
    route_m = OWN_SPEED_MPS * PERIOD_S * total
    time_scale = PERIOD_S / wall_period_s
    run_dir = tmp / command
    run_dir.mkdir()
    cfg_path = run_dir / "service.yaml"
    cfg_path.write_text(yaml.safe_dump(service_config(command, time_scale, route_m),
                                       sort_keys=False))
    target_type = TARGET_TYPES[command]
    listener = socket.create_server(("127.0.0.1", 0))
    port = listener.getsockname()[1]
    err_path = run_dir / "stderr.txt"
    with err_path.open("w") as err:
        proc = subprocess.Popen(
            [sys.executable, "-m", "papf_companion.cli", "run", "--config", str(cfg_path),
             "--connect", f"tcp:127.0.0.1:{port}", "--log-dir", str(run_dir), "--quiet"],
            stdout=subprocess.DEVNULL, stderr=err)
    try:
        listener.settimeout(CONNECT_TIMEOUT_S)
        try:
            sock, _ = listener.accept()
        except TimeoutError:
            raise BenchError(f"the service did not connect within {CONNECT_TIMEOUT_S:g} s:\n"
                             f"{_stderr_tail(err_path)}") from None
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        ap = Autopilot(LocalFrame(ORIGIN_LAT_DEG, ORIGIN_LON_DEG), sock)
        result = _play(ap, command, target_type, cycles, warmup, wall_period_s, run_dir,
                       proc.pid)
        _stop(proc, ap, target_type)
        sock.close()
    except (BenchError, OSError) as exc:
        try:  # a service that died closes the socket a moment before it can be reaped
            code = proc.wait(timeout=1.0)
        except subprocess.TimeoutExpired:
            raise BenchError(str(exc)) from None
        raise BenchError(f"{exc}; the service exited with {code}:\n"
                         f"{_stderr_tail(err_path)}") from None
    finally:
        listener.close()
        if proc.poll() is None:
            proc.kill()
        proc.wait()
    if proc.returncode != 0:
        raise BenchError(f"{command}: the service exited with {proc.returncode} after SIGINT:"
                         f"\n{_stderr_tail(err_path)}")
    return result


def _play(ap: Autopilot, command: str, target_type: str, cycles: int, warmup: int,
          wall_period_s: float, run_dir: Path, pid: int) -> RunResult:
    """Pre-roll in HOLD, the operator's switch to GUIDED, warm-up, then measured cycles.

    Period `slot` is vehicle time BOOT_S + slot x PERIOD_S and wall time start + (slot +
    PREROLL_CYCLES) x wall period; a cycle that overruns its slot skips the slots it used, so
    vehicle time and wall time never drift apart.
    """
    latencies: list[float] = []
    missed = unsolicited = consecutive = 0
    seen_target = False
    last_heartbeat_s = -math.inf
    slot = -PREROLL_CYCLES
    # The first heartbeat brings the link up before any timed message; a second one after an
    # ATTITUDE has set the service's clock to vehicle time keeps the link from looking stale.
    sync_s = BOOT_S + (slot - 1) * PERIOD_S
    ap.sock.sendall(ap.heartbeat() + ap.attitude(sync_s) + ap.heartbeat())
    start_wall_s = time.perf_counter()
    cpu_start_s: float | None = None
    measured_start_s = math.nan
    while len(latencies) + missed < cycles:
        t_s = BOOT_S + slot * PERIOD_S
        _sleep_until(start_wall_s + (slot + PREROLL_CYCLES) * wall_period_s)
        if slot >= warmup and math.isnan(measured_start_s):
            cpu_start_s, measured_start_s = process_cpu_s(pid), time.perf_counter()
        stray = _drain(ap, target_type)  # a target here came from the service's own timer
        unsolicited += stray if seen_target else 0
        payload = ap.telemetry(t_s)
        sent_ns = time.perf_counter_ns()
        ap.sock.sendall(payload)
        latency_us = _await_target(ap, target_type, sent_ns) if slot >= 0 else None
        if latency_us is not None:
            seen_target = True
            consecutive = 0
            if slot >= warmup:
                latencies.append(latency_us)
        elif seen_target:
            consecutive += 1
            missed += slot >= warmup
            if consecutive >= MAX_CONSECUTIVE_MISSES:
                why = f"; it requested {_modes(ap)}" if ap.mode_requests else ""
                raise BenchError(f"{command}: targets stopped arriving at cycle {slot} "
                                 f"({consecutive} periods without one){why}")
        elif slot >= warmup:
            why = f" (it requested {_modes(ap)})" if ap.mode_requests else ""
            raise BenchError(f"{command}: no guided target during the {warmup} warm-up "
                             f"cycles{why}")
        if slot == -1:  # the service is set up: the operator selects GUIDED
            ap.mode = GUIDED_MODE
            last_heartbeat_s = -math.inf
        gap, last_heartbeat_s = _gap_traffic(ap, slot, t_s, last_heartbeat_s)
        ap.sock.sendall(gap)
        behind = math.floor((time.perf_counter() - start_wall_s) / wall_period_s)
        slot = max(slot + 1, behind - PREROLL_CYCLES + 1)
    cpu_end_s = process_cpu_s(pid)
    periods = (time.perf_counter() - measured_start_s) / wall_period_s
    cpu_us = None if cpu_start_s is None or cpu_end_s is None else \
        (cpu_end_s - cpu_start_s) * 1e6 / periods
    return RunResult(command, latencies, missed, unsolicited, BOOT_S + warmup * PERIOD_S,
                     run_dir, cpu_us)


def _gap_traffic(ap: Autopilot, slot: int, t_s: float,
                 last_heartbeat_s: float) -> tuple[bytes, float]:
    """Between targets: the heartbeat at 1 Hz of vehicle time, AIS round-robin at 5 Hz (all
    contacts at once on the first period)."""
    gap = b""
    if t_s - last_heartbeat_s >= HEARTBEAT_EVERY_CYCLES * PERIOD_S - 1e-6:
        gap += ap.heartbeat()
        last_heartbeat_s = t_s
    contacts = CONTACTS if slot == -PREROLL_CYCLES else (CONTACTS[slot % len(CONTACTS)],)
    for contact in contacts:
        gap += ap.ais(contact, t_s)
    return gap, last_heartbeat_s


def _stop(proc: subprocess.Popen[bytes], ap: Autopilot, target_type: str) -> None:
    """SIGINT, and keep answering (its HOLD request) until the service has flushed and left."""
    proc.send_signal(signal.SIGINT)
    deadline = time.perf_counter() + SHUTDOWN_TIMEOUT_S
    while proc.poll() is None and time.perf_counter() < deadline:
        if select.select([ap.sock], [], [], 0.02)[0]:
            data = ap.sock.recv(65536)
            if not data:
                break
            _handle(ap, _recv_messages(ap, data), target_type)
    try:
        proc.wait(timeout=max(0.0, deadline - time.perf_counter()))
    except subprocess.TimeoutExpired:
        raise BenchError("the service did not exit after SIGINT") from None


# --- what the service says it did -------------------------------------------------------------
def planned_scene(events_path: Path, first_t_s: float) -> dict[str, Any]:
    """Obstacles in its chart; contacts, statuses and active encounters of measured plans."""
    chart_obstacles_n = 0
    per_plan: list[int] = []
    active: list[int] = []
    statuses: Counter[str] = Counter()
    failsafes = 0
    for line in events_path.read_text().splitlines():
        event = json.loads(line)
        kind = event["event"]
        if kind == "chart":
            chart_obstacles_n = len(event["obstacles"])
        elif kind == "failsafe" and event.get("state") == "start":
            failsafes += 1
        elif kind == "plan" and event["t_s"] >= first_t_s - 1e-3:
            per_plan.append(len(event["encounters"]))
            active.append(sum(bool(e["active"]) for e in event["encounters"]))
            statuses[event["status"]] += 1
    if not per_plan:
        raise BenchError(f"no plan events in {events_path} for the measured cycles")
    return {"static_obstacles": chart_obstacles_n, "plans": len(per_plan),
            "contacts_min": min(per_plan), "contacts_max": max(per_plan),
            "active_encounters_max": max(active), "statuses": dict(statuses),
            "failsafes": failsafes}


def service_internal_us(tlog_path: Path, target_type: str, first_t_s: float) -> list[float]:
    """Microseconds inside the service, from its own tlog: position report read -> target sent.

    The service stamps each received chunk before decoding it and each frame it sends as it
    sends it, so the difference leaves out the loopback and the wake-ups on both sides.
    """
    log = mavutil.mavlink_connection(str(tlog_path), dialect="ardupilotmega")
    out: list[float] = []
    received_s: float | None = None
    first_ms = round(first_t_s * 1000.0)
    try:
        while (msg := log.recv_msg()) is not None:
            kind = msg.get_type()
            if kind == "GLOBAL_POSITION_INT" and msg.get_srcComponent() == 1:
                received_s = msg._timestamp if msg.time_boot_ms >= first_ms else None
            elif kind == target_type and received_s is not None:
                out.append((msg._timestamp - received_s) * 1e6)
                received_s = None
    finally:
        log.close()
    return out


# --- the planner alone, in process ------------------------------------------------------------
def planner_alone(cfg_path: Path, cycles: int, warmup: int) -> tuple[list[float], list[float]]:
    """Wall and CPU microseconds per `moving_obstacles` + `plan` on the same route and traffic.

    The heading and speed references are carried from one output to the next as the service
    carries them, so the planner sees the state it sees in the loop. CPU time does not grow
    when other processes take the cores, so wall / CPU shows how contended the machine was.
    """
    cfg = load_service_config(cfg_path)
    static = chart_obstacles(cfg)
    moving_params = MovingParams(**cfg.contacts)
    goal_wp = cfg.goals.waypoints[0]
    goal = Goal(float(goal_wp.x_m), float(goal_wp.y_m), goal_wp.acceptance_radius_m)
    memory, encounters = PlannerMemory(), None
    ref_heading, ref_speed = NORTH, OWN_SPEED_MPS
    wall_us: list[float] = []
    cpu_us: list[float] = []
    for k in range(warmup + cycles):
        t_s = BOOT_S + k * PERIOD_S
        x, y = own_at(t_s)
        if abs(wrap_pi(ref_heading - NORTH)) > cfg.guidance.max_heading_lag_rad:
            ref_heading, ref_speed = NORTH, min(OWN_SPEED_MPS, cfg.planner.max_speed_mps)
        own = OwnShip(x, y, ref_heading, ref_speed)
        contacts = [MovingContact(str(c.mmsi), *c.at(t_s), *c.velocity_mps(), c.length_m,
                                  c.beam_m, c.course_enu_rad) for c in CONTACTS]
        start_cpu = time.thread_time_ns()
        start = time.perf_counter_ns()
        picture, encounters = moving_obstacles(own, (0.0, OWN_SPEED_MPS), contacts,
                                               moving_params, encounters)
        inputs = PlannerInputs(own, goal, static, moving=picture.current,
                               predicted=picture.predicted, traffic=picture.traffic)
        out, memory = plan(inputs, cfg.planner, memory)
        elapsed_us = (time.perf_counter_ns() - start) / 1000.0
        elapsed_cpu_us = (time.thread_time_ns() - start_cpu) / 1000.0
        ref_heading, ref_speed = out.heading_enu_rad, out.speed_mps
        if k >= warmup:
            wall_us.append(elapsed_us)
            cpu_us.append(elapsed_cpu_us)
    return wall_us, cpu_us


# --- the report -------------------------------------------------------------------------------
def percentiles_us(samples: list[float]) -> dict[str, float]:
    p50, p90, p99 = np.percentile(samples, [50.0, 90.0, 99.0])
    return {"p50": round(float(p50), 1), "p90": round(float(p90), 1),
            "p99": round(float(p99), 1), "max": round(max(samples), 1)}


def run(commands: list[str], cycles: int, warmup: int, wall_period_s: float) -> dict[str, Any]:
    """Measure each command kind, check the scene, time the planner; logs kept on failure."""
    load_1min = os.getloadavg()[0] if hasattr(os, "getloadavg") else None
    tmp = Path(tempfile.mkdtemp(prefix="loop_latency_"))
    try:
        runs = {c: run_service(c, cycles, warmup, wall_period_s, tmp) for c in commands}
        scenes = {}
        for c, r in runs.items():
            scenes[c] = planned_scene(r.run_dir / "events.jsonl", r.first_measured_t_s)
            r.internal_us = service_internal_us(r.run_dir / "companion.tlog", TARGET_TYPES[c],
                                                r.first_measured_t_s)
            if (scenes[c]["static_obstacles"] != N_OBSTACLES
                    or scenes[c]["contacts_min"] != len(CONTACTS)):
                raise BenchError(
                    f"{c}: the service planned with {scenes[c]['static_obstacles']} obstacles "
                    f"and {scenes[c]['contacts_min']}..{scenes[c]['contacts_max']} contacts, "
                    f"not {N_OBSTACLES} and {len(CONTACTS)}")
            if not r.internal_us:
                raise BenchError(f"{c}: no position report -> target pairs in its tlog")
        planner_us, planner_cpu_us = planner_alone(tmp / commands[0] / "service.yaml",
                                                   cycles, warmup)
    except BenchError as exc:
        raise BenchError(f"{exc}\n(config and logs kept in {tmp})") from None
    shutil.rmtree(tmp, ignore_errors=True)
    return {"runs": runs, "scenes": scenes, "planner_us": planner_us,
            "planner_cpu_us": planner_cpu_us,
            "wall_period_s": wall_period_s, "time_scale": PERIOD_S / wall_period_s,
            "cycles": cycles, "warmup": warmup, "load_1min": load_1min}


def _meets(r: RunResult) -> bool:
    return bool(percentiles_us(r.latencies_us)["p99"] <= TARGET_P99_LATENCY_US and not r.missed)


def to_json(result: dict[str, Any]) -> dict[str, Any]:
    runs: dict[str, RunResult] = result["runs"]
    doc: dict[str, Any] = {}
    for command, r in runs.items():
        prefix = "" if command == "attitude" else f"{command}_"
        doc.update({f"{prefix}{k}_latency_us": v
                    for k, v in percentiles_us(r.latencies_us).items()})
        doc.update({f"{prefix}service_internal_{k}_us": v
                    for k, v in percentiles_us(r.internal_us).items()})
        doc[f"{prefix}missed_targets"] = r.missed
        doc[f"{prefix}stray_targets"] = r.unsolicited_targets
        doc[f"{prefix}service_cpu_us_per_period"] = (
            None if r.service_cpu_us_per_period is None else round(r.service_cpu_us_per_period))
    doc.update({f"planner_{k}_us": v for k, v in percentiles_us(result["planner_us"]).items()})
    doc.update({f"planner_cpu_{k}_us": v
                for k, v in percentiles_us(result["planner_cpu_us"]).items()})
    first = next(iter(runs.values()))
    doc.update({
        "target_p99_latency_us": TARGET_P99_LATENCY_US,
        "meets_target": _meets(first),
        "cycles": result["cycles"],
        "warmup_cycles": result["warmup"],
        "static_obstacles": min(s["static_obstacles"] for s in result["scenes"].values()),
        "contacts_planned_min": min(s["contacts_min"] for s in result["scenes"].values()),
        "wall_period_ms": round(result["wall_period_s"] * 1000.0, 3),
        "time_scale": round(result["time_scale"], 3),
        "cpu_count": os.cpu_count(),
        "load_average_1min": result["load_1min"],
    })
    return doc


def print_table(result: dict[str, Any]) -> None:
    runs: dict[str, RunResult] = result["runs"]
    print(f"loop latency, {result['cycles']} cycles after {result['warmup']} warm-up; vehicle "
          f"period {PERIOD_S:g} s in {result['wall_period_s'] * 1e3:g} ms of wall time "
          f"(clock.time_scale {result['time_scale']:g}); {N_OBSTACLES} static obstacles, "
          f"{len(CONTACTS)} AIS contacts")
    print("socket: ATTITUDE + GLOBAL_POSITION_INT send() -> target recv() over loopback TCP, "
          "an upper bound")
    print("in service: its tlog, position report read -> target sent (no loopback, no wake-up)")
    print(f"{'case':<34}{'p50 us':>9}{'p90 us':>9}{'p99 us':>9}{'max us':>9}{'missed':>8}")
    print("-" * 78)
    rows = []
    for c, r in runs.items():
        rows.append((f"{c}: socket to socket", percentiles_us(r.latencies_us), str(r.missed)))
        rows.append((f"{c}: in service", percentiles_us(r.internal_us), ""))
    rows.append(("planner alone (in process)", percentiles_us(result["planner_us"]), ""))
    rows.append(("planner alone, CPU time", percentiles_us(result["planner_cpu_us"]), ""))
    for name, st, missed in rows:
        print(f"{name:<34}{st['p50']:>9.0f}{st['p90']:>9.0f}{st['p99']:>9.0f}{st['max']:>9.0f}"
              f"{missed:>8}")
    first = next(iter(runs.values()))
    loop = percentiles_us(first.latencies_us)
    inside = percentiles_us(first.internal_us)
    planner = percentiles_us(result["planner_us"])
    print(f"{first.command} p50: planning {planner['p50']:.0f} us, the rest of the service "
          f"{inside['p50'] - planner['p50']:.0f} us (decoding, estimation, contacts, logging), "
          f"loopback and wake-ups {loop['p50'] - inside['p50']:.0f} us")
    for c, scene in result["scenes"].items():
        r = runs[c]
        cpu = "?" if r.service_cpu_us_per_period is None else \
            f"{r.service_cpu_us_per_period:.0f} us"
        print(f"{c}: {scene['plans']} plans with {scene['static_obstacles']} obstacles and "
              f"{scene['contacts_min']}..{scene['contacts_max']} contacts (up to "
              f"{scene['active_encounters_max']} active), statuses {scene['statuses']}, "
              f"{scene['failsafes']} failsafes, {r.unsolicited_targets} timer-driven targets, "
              f"service CPU {cpu} per period")
    load = result["load_1min"]
    print(f"machine: {os.cpu_count()} CPUs, 1-min load average "
          f"{'?' if load is None else f'{load:.2f}'} at the start")
    verdict = "meets" if _meets(first) else "misses"
    print(f"{first.command}: socket-to-socket p99 {loop['p99']:.0f} us {verdict} the target of "
          f"<= {TARGET_P99_LATENCY_US} us")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--cycles", type=int, default=1500,
                        help="measured cycles per case, >= 1000 (default 1500)")
    parser.add_argument("--warmup", type=int, default=100,
                        help="warm-up cycles, >= 10 (default 100)")
    parser.add_argument("--command", choices=("attitude", "velocity", "both"), default="both",
                        help="guided target kind to measure (default both)")
    parser.add_argument("--wall-period-ms", type=float, default=20.0,
                        help="wall time per 0.2 s guidance period (default 20; 2..200)")
    args = parser.parse_args(argv)
    if args.cycles < 1000:
        parser.error("--cycles must be >= 1000 for a meaningful p99")
    if not 10 <= args.warmup <= 100000:
        parser.error("--warmup must be in 10..100000")
    if not 2.0 <= args.wall_period_ms <= 200.0:
        parser.error("--wall-period-ms must be in 2..200 (time_scale 100..1)")
    commands = ["attitude", "velocity"] if args.command == "both" else [args.command]
    try:
        result = run(commands, args.cycles, args.warmup, args.wall_period_ms / 1000.0)
    except BenchError as exc:
        print(f"loop_latency: error: {exc}", file=sys.stderr)
        return 1
    if args.json:
        print(json.dumps(to_json(result)))
    else:
        print_table(result)
    return 0


if __name__ == "__main__":
    sys.exit(main())

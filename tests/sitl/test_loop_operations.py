"""Operations: a ground-station mission, an operator taking over, a failing link, signals.

Both processes run as in test_loop_static.py, judged by the simulator's truth. Here the test
also plays the ground station (a pymavlink client on its own TCP connection to the simulator)
and, for the link faults, sits between the service and the simulator as a TCP relay that fails
on cue in vehicle time.
"""

from __future__ import annotations

import contextlib
import math
import os
import select
import signal
import socket
import subprocess
import threading
from pathlib import Path
from typing import Any

import pymap3d
import pytest
import yaml
from pymavlink import mavutil, mavwp
from pymavlink.dialects.v20 import ardupilotmega as mavlink
from sitl.limits import (
    GUIDANCE_PERIOD_S,
    SPEEDUP,
    assert_kept_up,
    assert_reached_in_order,
    assert_safe,
    first_reach_s,
    scenario_goals,
)
from support.loop import (
    SCENARIOS,
    LoopResult,
    deep_merge,
    gcs,
    run_loop,
    tlog_messages,
    vehicle_time_s,
    wait_vehicle_time,
)
from support.mavclient import wait_for
from support.processes import SitlProcess

from papf_companion.guidance.safety import SILENCE_GRACE_S

pytestmark = pytest.mark.sitl

COMPANION = (1, 191)
VEHICLE = (1, 1)
GUIDED, MANUAL, HOLD = (mavlink.ROVER_MODE_GUIDED, mavlink.ROVER_MODE_MANUAL,
                        mavlink.ROVER_MODE_HOLD)
ISLET = "ops_islet_ahead.yaml"
MAX_WALL_S = 90.0  # generous for a loaded machine; a passing run takes ~10 s
GUID_TIMEOUT_S = 3.0  # ArduRover's guided timeout (fixed in the firmware)
LINK_TIMEOUT_S = 3.0  # connection.link_timeout_s of config/service.yaml
MAX_ESTIMATE_AGE_S = 1.0  # guidance.max_estimate_age_s of config/service.yaml
SILENT_LIMIT_S = MAX_ESTIMATE_AGE_S + SILENCE_GRACE_S  # the age limit while nothing arrives
FAULT_START_S, FAULT_END_S = 40.0, 55.0  # vehicle time
PAUSE_TOLERANT = {"guidance": {"max_estimate_age_s": 2.5}, "filter": {"max_dead_reckoning_s": 3.0}}
"""For runs under `engagement: wait` whose subject is not stale data. At 30x a 35 ms pause of
the simulator process on a loaded machine is a second of vehicle time without a message, and
under `wait` the HOLD that follows is final (the operator must act), so these runs give the
position 2.5 s of vehicle time (still inside the 3 s link timeout) before it counts as stale."""


# --- reading the logs -------------------------------------------------------------------------
def who(msg: Any) -> tuple[int, int]:
    return msg.get_srcSystem(), msg.get_srcComponent()


def is_target(msg: Any) -> bool:
    """A guidance target the service sent (either kind)."""
    return who(msg) == COMPANION and msg.get_type() in ("SET_ATTITUDE_TARGET",
                                                         "SET_POSITION_TARGET_GLOBAL_INT")


def targets(msgs: list[Any]) -> list[Any]:
    return [m for m in msgs if is_target(m)]


def with_vehicle_time(msgs: list[Any]) -> list[tuple[float | None, Any]]:
    """Each message with the newest vehicle time_boot_ms before it in file order."""
    now_s: float | None = None
    out = []
    for m in msgs:
        if who(m) == VEHICLE and hasattr(m, "time_boot_ms"):
            now_s = m.time_boot_ms / 1000.0
        out.append((now_s, m))
    return out


def mode_segments(msgs: list[Any]) -> list[list[int]]:
    """[vehicle mode, targets sent while the service last saw that mode] in file order."""
    segments: list[list[int]] = []
    for m in msgs:
        if who(m) == VEHICLE and m.get_type() == "HEARTBEAT":
            if not segments or segments[-1][0] != m.custom_mode:
                segments.append([m.custom_mode, 0])
        elif is_target(m) and segments:
            segments[-1][1] += 1
    return segments


def in_window(times: list[float], t0_s: float, t1_s: float) -> list[float]:
    return [t for t in times if t0_s <= t < t1_s]


def event_times(result: LoopResult, kind: str, **match: Any) -> list[float]:
    return [e["t_s"] for e in result.events_of(kind)
            if all(e.get(k) == v for k, v in match.items())]


def truth_speeds(result: LoopResult, t0_s: float, t1_s: float) -> list[float]:
    return [s["own"]["speed_mps"] for s in result.states if t0_s <= s["t_s"] <= t1_s]


# --- the ground station -----------------------------------------------------------------------
def ground_station(port: int, *, lockstep: bool = True) -> mavutil.mavfile:
    """A GCS client with all its streams at 4 Hz, so it reads vehicle time to 0.25 s."""
    m = gcs(port, lockstep=lockstep)
    m.mav.request_data_stream_send(1, 1, mavlink.MAV_DATA_STREAM_ALL, 4, 1)
    return m


def from_vehicle(msg: Any) -> bool:
    """sitl-boat forwards the companion's heartbeat to the ground station, as ArduPilot does:
    a mode or arming state is read from the vehicle's own (component 1)."""
    return msg.get_srcComponent() == 1


def command_ok(m: mavutil.mavfile, command: int) -> None:
    ack = wait_for(m, lambda a: a.command == command, "COMMAND_ACK", 30.0)
    assert ack.result == mavlink.MAV_RESULT_ACCEPTED, ack


def select_mode(m: mavutil.mavfile, name: str, number: int) -> float:
    """Select a mode as an operator does; the vehicle time at which the vehicle reports it."""
    m.set_mode(name)
    command_ok(m, mavlink.MAV_CMD_DO_SET_MODE)
    wait_for(m, lambda hb: from_vehicle(hb) and hb.custom_mode == number, "HEARTBEAT", 30.0)
    return vehicle_time_s(m)


def hand_over(m: mavutil.mavfile) -> float:
    """Wait until armable, then GUIDED and arm; the vehicle time of the hand-over."""
    wait_for(m, lambda e: e.flags & mavlink.EKF_POS_HORIZ_ABS, "EKF_STATUS_REPORT", 30.0)
    t_s = select_mode(m, "GUIDED", GUIDED)
    m.arducopter_arm()
    command_ok(m, mavlink.MAV_CMD_COMPONENT_ARM_DISARM)
    wait_for(m, lambda hb: from_vehicle(hb) and hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED,
             "HEARTBEAT", 30.0)
    return t_s


def under_way(m: mavutil.mavfile) -> float:
    """Wait until the service has the boat going (the ground station sees its speed)."""
    wait_for(m, lambda v: v.groundspeed > 1.5, "VFR_HUD", 60.0)
    return vehicle_time_s(m)


def modes_until(m: mavutil.mavfile, t_end_s: float) -> list[tuple[float, int]]:
    """(vehicle time, custom_mode) of every vehicle HEARTBEAT until vehicle time `t_end_s`."""
    now_s, out = 0.0, []
    while now_s < t_end_s:
        msg = m.recv_match(type=["HEARTBEAT", "GLOBAL_POSITION_INT", "ATTITUDE", "SYSTEM_TIME"],
                           blocking=True, timeout=5.0)
        assert msg is not None, "the simulator went quiet"
        if msg.get_type() == "HEARTBEAT":
            if from_vehicle(msg):
                out.append((now_s, msg.custom_mode))
        else:
            now_s = msg.time_boot_ms / 1000.0
    return out


def upload_mission(port: int, home: dict[str, float], goals: list[dict[str, float]]) -> None:
    """NAV_WAYPOINTs in lat/lon (seq 0 is home), uploaded with pymavlink's mavwp."""
    m = gcs(port)
    try:
        loader = mavwp.MAVWPLoader(target_system=1, target_component=1)
        points = [(home["lat_deg"], home["lon_deg"], 0.0)]
        for g in goals:
            lat, lon, _ = pymap3d.enu2geodetic(g["x_m"], g["y_m"], 0.0, home["lat_deg"],
                                               home["lon_deg"], 0.0)
            points.append((float(lat), float(lon), g["acceptance_radius_m"]))
        for seq, (lat, lon, radius) in enumerate(points):
            frame = (mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT if seq
                     else mavlink.MAV_FRAME_GLOBAL_INT)
            loader.add(mavlink.MAVLink_mission_item_int_message(
                1, 1, seq, frame, mavlink.MAV_CMD_NAV_WAYPOINT, 0, 1, 0.0, radius, 0.0, 0.0,
                round(lat * 1e7), round(lon * 1e7), 0.0))
        m.waypoint_clear_all_send()
        wait_for(m, lambda a: a.type == mavlink.MAV_MISSION_ACCEPTED, "MISSION_ACK")
        m.waypoint_count_send(loader.count())
        for _ in range(loader.count()):
            req = wait_for(m, lambda r: True, ["MISSION_REQUEST", "MISSION_REQUEST_INT"])
            m.mav.send(loader.wp(req.seq))
        ack = wait_for(m, lambda a: True, "MISSION_ACK")
        assert ack.type == mavlink.MAV_MISSION_ACCEPTED, ack
    finally:
        m.close()


# --- a relay that fails on cue ----------------------------------------------------------------
class FaultyRelay:
    """A TCP relay between the service and sitl-boat that fails in a window of vehicle time.

    It holds one connection to the simulator for the whole run (a link that outlives the
    service's reconnects, as a telemetry router's does) and reads the vehicle's clock from the
    frames it relays. In the window it either drops every byte both ways with the sockets kept
    open (`blackhole`), hangs up on the service and stops listening (`hangup`), or withholds
    only the position reports (`no_position`); `none` only relays. `service_spoke` is set once
    the service's first bytes have reached the simulator, whose clock starts with them.
    """

    POSITION_REPORTS = ("GLOBAL_POSITION_INT", "GPS_RAW_INT")

    def __init__(self, kind: str, start_s: float, end_s: float) -> None:
        assert kind in ("none", "blackhole", "hangup", "no_position"), kind
        self.kind, self.start_s, self.end_s = kind, start_s, end_s
        self.vehicle_time_s = 0.0
        self.dropped_s: list[float] = []  # vehicle times at which frames were dropped
        self.dropped_to_vehicle_bytes = 0
        self.hangups = 0
        self.connections = 0
        self.service_spoke = threading.Event()
        self._port = 0
        self._sitl_port = 0
        self._upstream: socket.socket | None = None
        self._down: socket.socket | None = None
        self._lock = threading.Lock()
        self._closed = threading.Event()
        self._threads: list[threading.Thread] = []
        self._wake_r, self._wake_w = socket.socketpair()
        self._parser = mavlink.MAVLink(None)
        self._parser.robust_parsing = True

    def wait_for_service(self, service: subprocess.Popen[str], timeout_s: float = 30.0) -> None:
        """Block until the service's first bytes have reached the simulator."""
        if not self.service_spoke.wait(timeout_s):
            raise AssertionError(f"the service did not connect within {timeout_s} s (exit "
                                 f"status {service.poll()}, {self.connections} connections)")

    def in_fault(self) -> bool:
        return self.kind != "none" and self.start_s <= self.vehicle_time_s < self.end_s

    def start(self, sitl_port: int) -> int:
        """Listen on a free loopback port; returns it (the harness's `connect_port`)."""
        self._sitl_port = sitl_port
        listener = self._listen(0)
        self._port = listener.getsockname()[1]
        self._spawn(self._accept_loop, listener)
        return self._port

    def close(self) -> None:
        self._closed.set()
        self._wake_w.send(b"x")
        with self._lock:
            for s in (self._down, self._upstream):
                if s is not None:
                    s.close()
        for t in self._threads:
            t.join(5.0)
        self._wake_r.close()
        self._wake_w.close()

    def _spawn(self, target: Any, *args: Any) -> None:
        t = threading.Thread(target=target, args=args, daemon=True)
        self._threads.append(t)
        t.start()

    def _listen(self, port: int) -> socket.socket:
        s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        s.bind(("127.0.0.1", port))
        s.listen(4)
        return s

    def _accept_loop(self, first: socket.socket) -> None:
        """Accepts the service; in a hang-up window, hangs up and leaves the port unanswered
        (this thread owns the listener, so it is closed at once and connects are refused)."""
        listener: socket.socket | None = first
        while not self._closed.is_set():
            hung = self.kind == "hangup" and self.in_fault()
            if hung and listener is not None:
                listener.close()
                listener = None
                self._hang_up()
            elif not hung and listener is None:
                listener = self._listen(self._port)
            waits = [self._wake_r] + ([listener] if listener is not None else [])
            ready, _, _ = select.select(waits, [], [], 0.05)
            if self._wake_r in ready:
                self._wake_r.recv(4096)
            if listener is None or listener not in ready:
                continue
            sock, _ = listener.accept()
            sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            self.connections += 1
            if self._upstream is None:
                self._upstream = socket.create_connection(("127.0.0.1", self._sitl_port), 5.0)
                self._upstream.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
                self._spawn(self._from_vehicle, self._upstream)
            with self._lock:
                self._down = sock
            self._spawn(self._from_service, sock)
        if listener is not None:
            listener.close()

    def _hang_up(self) -> None:
        with self._lock:
            down, self._down = self._down, None
        if down is not None:
            self.hangups += 1
            with contextlib.suppress(OSError):
                down.shutdown(socket.SHUT_RDWR)

    def _from_vehicle(self, up: socket.socket) -> None:
        up.settimeout(0.05)
        was_in_fault = False
        while not self._closed.is_set():
            try:
                data = up.recv(65536)
            except TimeoutError:
                continue
            except OSError:
                return
            if not data:
                return
            for msg in self._parser.parse_buffer(data) or []:
                if who(msg) == VEHICLE and hasattr(msg, "time_boot_ms"):
                    self.vehicle_time_s = max(self.vehicle_time_s, msg.time_boot_ms / 1000.0)
                fault = self.in_fault()
                if fault != was_in_fault:  # the window opens or closes: tell the acceptor
                    was_in_fault = fault
                    self._wake_w.send(b"x")
                if fault and (self.kind != "no_position"
                              or msg.get_type() in self.POSITION_REPORTS):
                    self.dropped_s.append(self.vehicle_time_s)
                    continue
                with self._lock:
                    down = self._down
                if down is not None:
                    with contextlib.suppress(OSError):
                        down.sendall(msg.get_msgbuf())

    def _from_service(self, sock: socket.socket) -> None:
        sock.settimeout(0.05)
        while not self._closed.is_set():
            try:
                data = sock.recv(65536)
            except TimeoutError:
                continue
            except OSError:
                break
            if not data:
                break
            if self.kind == "blackhole" and self.in_fault():
                self.dropped_to_vehicle_bytes += len(data)
                continue
            assert self._upstream is not None
            with contextlib.suppress(OSError):
                self._upstream.sendall(data)
                self.service_spoke.set()
        with self._lock:
            if self._down is sock:
                self._down = None
        sock.close()


def run_with_relay(tmp_path: Path, relay: FaultyRelay, **kw: Any) -> LoopResult:
    """One run of the islet scenario with the service connected through `relay`."""
    try:
        return run_loop(tmp_path, ISLET, speedup=SPEEDUP, max_wall_s=MAX_WALL_S,
                        connect_port=relay.start, **kw)
    finally:
        relay.close()


def assert_voyage(result: LoopResult, scenario: str) -> None:
    assert result.service_rc == 0, result.service_stderr
    assert_reached_in_order(result, scenario_goals(SCENARIOS / scenario))
    assert_safe(result)
    assert_kept_up(result)


def assert_no_targets_between(result: LoopResult, t0_s: float, t1_s: float) -> None:
    """No guidance target stamped (service clock, vehicle time) within [t0, t1)."""
    sent = [m.time_boot_ms / 1000.0 for m in targets(tlog_messages(result.out /
                                                                   "companion.tlog"))]
    inside = [t for t in sent if t0_s <= t < t1_s]
    assert not inside, inside[:10]
    assert [t for t in sent if t < t0_s], "no target before"
    assert [t for t in sent if t >= t1_s], "no target after: guidance did not resume"


def vehicle_statustexts(result: LoopResult) -> list[tuple[float, str]]:
    """(vehicle time, text) of every STATUSTEXT the vehicle logged."""
    return [(t, m.text) for t, m in with_vehicle_time(tlog_messages(result.out / "vehicle.tlog"))
            if m.get_type() == "STATUSTEXT" and t is not None]


# --- the tests --------------------------------------------------------------------------------
def test_mission_uploaded_by_ground_station_is_followed(tmp_path) -> None:
    scenario = SCENARIOS / "ops_mission.yaml"
    goals = scenario_goals(scenario)
    home = yaml.safe_load(scenario.read_text())["home"]

    def before(sitl: SitlProcess) -> None:
        upload_mission(sitl.port, home, goals)

    result = run_loop(tmp_path, scenario, speedup=SPEEDUP, max_wall_s=MAX_WALL_S, before=before,
                      overrides={"goals": {"source": "mission", "waypoints": []}})
    assert_voyage(result, "ops_mission.yaml")
    # the service came up on a vehicle already running (the upload went first): the link came
    # up once and stayed up, and the mission was read once (then only re-read to compare)
    lost = [e for e in result.events if e["event"] == "link" and e.get("state") == "lost"]
    assert not lost, lost
    done = [e for e in result.events_of("mission") if e.get("state") == "downloaded"
            and e.get("reason") != "recheck"]
    assert len(done) == 1 and done[0]["items"] == 4 and done[0]["waypoints"] == 3, done
    planned = result.events_of("goals")[-1]["goals"]
    assert len(planned) == 3
    for got, want in zip(planned, goals, strict=True):
        assert got["x_m"] == pytest.approx(want["x_m"], abs=0.05)
        assert got["y_m"] == pytest.approx(want["y_m"], abs=0.05)
        assert got["acceptance_radius_m"] == pytest.approx(want["acceptance_radius_m"])


def test_operator_manual_mid_run_stops_commanding_and_guided_resumes(tmp_path) -> None:
    relay = FaultyRelay("none", 0.0, 0.0)

    def operator(sitl: SitlProcess, service: subprocess.Popen[str]) -> dict[str, Any]:
        relay.wait_for_service(service)
        m = ground_station(sitl.port)
        try:
            t_guided = hand_over(m)
            t_steering = under_way(m)
            wait_vehicle_time(m, t_steering + 30.0)
            t_manual = select_mode(m, "MANUAL", MANUAL)
            wait_vehicle_time(m, t_manual + 30.0)
            t_back = select_mode(m, "GUIDED", GUIDED)
        finally:
            m.close()
        return {"guided_s": t_guided, "steering_s": t_steering, "manual_s": t_manual,
                "back_s": t_back}

    result = run_with_relay(tmp_path, relay, during=operator, overrides=deep_merge(
        PAUSE_TOLERANT, {"guidance": {"engagement": "wait"}}))
    assert_voyage(result, ISLET)
    times = result.extra
    # judged by truth: guided away, idle in MANUAL (motors off: it slows), then on to the goal
    assert max(truth_speeds(result, times["steering_s"], times["manual_s"])) > 1.5
    assert min(truth_speeds(result, times["manual_s"], times["back_s"])) < 0.5
    goal = scenario_goals(SCENARIOS / ISLET)[0]
    assert first_reach_s(result.states, goal["x_m"], goal["y_m"], goal["acceptance_radius_m"],
                         times["back_s"]) is not None
    # on the wire, in the order the service handled it: no target while it knew of MANUAL
    msgs = tlog_messages(result.out / "companion.tlog")
    segments = mode_segments(msgs)
    first_guided = next(i for i, (mode, _) in enumerate(segments) if mode == GUIDED)
    assert all(n == 0 for _, n in segments[:first_guided]), segments
    modes = [mode for mode, _ in segments[first_guided:]]
    assert modes in ([GUIDED, MANUAL, GUIDED], [GUIDED, MANUAL, GUIDED, HOLD]), segments
    counts = [n for _, n in segments[first_guided:]] + [0]
    assert counts[0] > 50 and counts[1] == 0 and counts[2] > 50 and counts[3] == 0, segments
    # no mode change or arming of its own, except the HOLD at the last goal
    own_cmds = [(i, m) for i, m in enumerate(msgs) if who(m) == COMPANION and (
        m.get_type() == "SET_MODE" or (m.get_type() == "COMMAND_LONG" and m.command in (
            mavlink.MAV_CMD_DO_SET_MODE, mavlink.MAV_CMD_COMPONENT_ARM_DISARM)))]
    last_target = max(i for i, m in enumerate(msgs) if is_target(m))
    assert [(m.command, m.param2) for _, m in own_cmds] == [
        (mavlink.MAV_CMD_DO_SET_MODE, float(HOLD))], own_cmds
    assert own_cmds[0][0] > last_target
    by = [(e["new"], e["by"]) for e in result.events_of("mode")]
    assert ("MANUAL", "operator") in by and by.count(("GUIDED", "operator")) == 2, by


def test_service_started_after_the_operator_handed_over_steers_without_hold(tmp_path) -> None:
    """The vehicle is already GUIDED and armed when the service comes up (a restart, say):
    under `wait` it should start steering, not send the boat to HOLD while it is still
    reading its first messages."""

    def handed_over(sitl: SitlProcess) -> None:
        m = ground_station(sitl.port)
        try:
            hand_over(m)
        finally:
            m.close()

    result = run_loop(tmp_path, ISLET, speedup=SPEEDUP, max_wall_s=60.0, before=handed_over,
                      overrides=deep_merge(PAUSE_TOLERANT, {"guidance": {"engagement": "wait"}}))
    holds = [e for e in result.events_of("request") if e.get("mode") == "HOLD"]
    assert [h["reason"] for h in holds] in ([], ["last goal reached"]), holds
    assert_voyage(result, ISLET)


@pytest.mark.parametrize("kind", ["blackhole", "hangup"])
def test_link_outage_vehicle_loiters_and_guidance_resumes(tmp_path, kind: str) -> None:
    relay = FaultyRelay(kind, FAULT_START_S, FAULT_END_S)
    result = run_with_relay(tmp_path, relay)
    assert_voyage(result, ISLET)
    # the relay did cut the link for the whole window
    assert relay.dropped_s, "nothing was dropped"
    assert FAULT_START_S <= relay.dropped_s[0] < FAULT_START_S + 0.5
    assert FAULT_END_S - 0.5 < relay.dropped_s[-1] < FAULT_END_S
    # the service: steering stopped with the data, the link declared lost, then resumed (the
    # service's clock may lag the relay's by a report period: the window opens at 40.0 - 0.2)
    window = (FAULT_START_S - 0.2, FAULT_END_S)
    failsafes = in_window(event_times(result, "failsafe", state="start"), *window)
    assert failsafes and failsafes[0] <= FAULT_START_S + SILENT_LIMIT_S + 0.5, failsafes
    lost = in_window(event_times(result, "link", state="lost"), *window)
    assert lost and lost[0] <= FAULT_START_S + LINK_TIMEOUT_S + 1.0, lost
    assert in_window(event_times(result, "failsafe", state="clear"), FAULT_END_S, math.inf)
    assert_no_targets_between(result, FAULT_START_S + SILENT_LIMIT_S + 0.5, FAULT_END_S)
    resumed = [t for t in event_times(result, "plan") if t > FAULT_END_S]
    reconnect_s = 0.0
    if kind == "hangup":
        assert relay.hangups == 1 and relay.connections == 2
        closed = [e for e in result.events_of("transport") if e.get("state") == "closed"]
        assert len(closed) == 1 and window[0] <= closed[0]["t_s"] < FAULT_START_S + 1, closed
        # a closed connection is a lost link at once, not a second later as stale data
        first = next(e for e in result.events_of("failsafe") if e.get("state") == "start"
                     and window[0] <= e["t_s"] < window[1])
        assert first["reason"] == "link lost", first
        assert first["t_s"] <= closed[0]["t_s"] + 2 * GUIDANCE_PERIOD_S, (first, closed)
        # the service retries on a wall-clock back-off (at most 2 s); meanwhile the simulator
        # runs at the real rate (lockstep with a late client) or at the speed-up
        reconnect_s = 2.0 * (SPEEDUP or 1.0)
    else:
        assert relay.dropped_to_vehicle_bytes > 0 and relay.connections == 1
    assert resumed and resumed[0] < FAULT_END_S + 2.0 + reconnect_s, resumed[:3]
    # the vehicle: its guided timeout fired and it stopped, in the window, by truth
    timeouts = [(t, s) for t, s in vehicle_statustexts(result) if "target not received" in s]
    assert len(timeouts) == 1, timeouts
    t_timeout = timeouts[0][0]
    assert FAULT_START_S + GUID_TIMEOUT_S - 0.5 <= t_timeout <= FAULT_START_S + GUID_TIMEOUT_S + 1.5
    assert min(truth_speeds(result, t_timeout, FAULT_END_S)) < 0.3
    assert max(truth_speeds(result, FAULT_START_S - 5, FAULT_START_S)) > 1.5


def test_stale_position_stops_steering_and_holds(tmp_path) -> None:
    """Heartbeats flow but positions stop: no steering on a stale fix; HOLD; then resume."""
    relay = FaultyRelay("no_position", FAULT_START_S, FAULT_END_S)
    result = run_with_relay(tmp_path, relay)
    assert_voyage(result, ISLET)
    assert relay.dropped_s and relay.connections == 1
    assert not event_times(result, "link", state="lost")
    starts = [e for e in result.events_of("failsafe") if e.get("state") == "start"
              and FAULT_START_S - 0.2 <= e["t_s"] < FAULT_END_S]
    assert starts, "no failsafe"
    # the last fix got through up to one report period (0.2 s) before the window opened
    assert FAULT_START_S - 0.2 + MAX_ESTIMATE_AGE_S <= starts[0]["t_s"] <= FAULT_START_S + 3.0
    assert "position" in starts[0]["reason"], starts[0]
    assert_no_targets_between(result, FAULT_START_S + MAX_ESTIMATE_AGE_S + 0.5, FAULT_END_S)
    # HOLD was asked for and the vehicle went to it; once positions return, GUIDED is re-taken
    holds = [e["t_s"] for e in result.events_of("request") if e.get("mode") == "HOLD"]
    assert holds and holds[0] < FAULT_END_S, f"no HOLD asked for in the window: {holds}"
    modes = [(e["t_s"], e["new"]) for e in result.events_of("mode") if e["t_s"] > holds[0]]
    assert modes[0][1] == "HOLD" and modes[0][0] < FAULT_END_S, modes
    assert modes[1][1] == "GUIDED" and modes[1][0] >= FAULT_END_S, modes
    assert min(truth_speeds(result, modes[0][0], FAULT_END_S)) < 0.5


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_signal_mid_run_exits_zero_after_hold(tmp_path, sig: signal.Signals) -> None:
    relay = FaultyRelay("none", 0.0, 0.0)

    def stop_it(sitl: SitlProcess, service: subprocess.Popen[str]) -> dict[str, Any]:
        relay.wait_for_service(service)
        m = ground_station(sitl.port)
        try:
            signal_s = wait_vehicle_time(m, under_way(m) + 20.0)
            hb = wait_for(m, from_vehicle, "HEARTBEAT", 30.0)
            assert hb.custom_mode == GUIDED and hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED
            os.kill(service.pid, sig)
            # keep reading (this client is in the lockstep) while the service leaves
            modes = modes_until(m, signal_s + 30.0)
            rc = service.wait(timeout=30)
        finally:
            m.close()
        return {"rc": rc, "signal_s": signal_s, "modes": modes}

    result = run_with_relay(tmp_path, relay, during=stop_it, overrides=PAUSE_TOLERANT)
    assert result.extra["rc"] == 0 and result.service_rc == 0, result.service_stderr
    assert f"stopped by {sig.name}" in result.service_stderr
    assert result.collisions == 0
    # the vehicle went to HOLD and stayed there once the service had gone
    modes = result.extra["modes"]
    assert HOLD in [mode for _, mode in modes], modes
    hold_s = next(t for t, mode in modes if mode == HOLD)
    assert all(mode == HOLD for t, mode in modes if t >= hold_s), modes
    # HOLD stops the motors: by truth the boat comes to rest (drifting on the 0.05 m/s current)
    signal_s = result.extra["signal_s"]
    assert max(truth_speeds(result, signal_s - 10.0, signal_s)) > 1.5
    assert max(truth_speeds(result, signal_s + 25.0, signal_s + 30.0)) < 0.3
    # logs flushed to the end: the HOLD request, the vehicle's answer, the stop line last
    assert result.events[-1]["event"] == "stop", result.events[-3:]
    holds = [e for e in result.events_of("request") if e.get("mode") == "HOLD"]
    assert len(holds) == 1 and holds[0]["reason"] == "service stopping", holds
    msgs = tlog_messages(result.out / "companion.tlog")
    hold_cmd = next(i for i, m in enumerate(msgs) if who(m) == COMPANION
                    and m.get_type() == "COMMAND_LONG" and m.command == mavlink.MAV_CMD_DO_SET_MODE
                    and m.param2 == HOLD)
    assert any(who(m) == VEHICLE and m.get_type() == "HEARTBEAT" and m.custom_mode == HOLD
               for m in msgs[hold_cmd:]), "the service left before the vehicle was in HOLD"
    # it stopped steering, then asked for HOLD, and asked for nothing else after that
    assert any(is_target(m) for m in msgs[:hold_cmd])
    late = [m for m in msgs[hold_cmd + 1:] if who(m) == COMPANION and (
        is_target(m) or m.get_type() in ("COMMAND_LONG", "SET_MODE"))]
    assert not late, late[:5]

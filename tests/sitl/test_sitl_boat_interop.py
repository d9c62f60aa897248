"""sitl-boat as a real process driven by real MAVLink clients: pymavlink and MAVProxy."""

from __future__ import annotations

import ast
import json
import math
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest
from pymavlink import mavutil, mavwp
from support.mavclient import connect, wait_for

pytestmark = pytest.mark.sitl

ROOT = Path(__file__).resolve().parents[2]
BIN = Path(sys.executable).parent
GUARD_S = 60.0
"""Wall seconds a wait may take before the test counts as hung (never decides a result)."""


def wait_position_ok(m: mavutil.mavfile) -> None:
    wait_for(m, lambda e: e.flags & 16, "EKF_STATUS_REPORT", GUARD_S)


def command_ack(m: mavutil.mavfile, command: int) -> int:
    return wait_for(m, lambda a: a.command == command, "COMMAND_ACK", GUARD_S).result


def test_pymavlink_ground_station_modes_arming_and_heading_hold(sitl, vehicle) -> None:
    m = connect(sitl.port, lockstep=True)
    assert m.messages["HEARTBEAT"].type == 11
    m.mav.request_data_stream_send(1, 1, 0, 10, 1)
    wait_position_ok(m)
    m.set_mode("GUIDED")
    assert command_ack(m, 176) == 0
    wait_for(m, lambda hb: hb.custom_mode == 15, "HEARTBEAT", GUARD_S)
    assert m.flightmode == "GUIDED"
    m.arducopter_arm()
    assert command_ack(m, 400) == 0
    m.motors_armed_wait()
    # heading hold: 90 deg at half thrust, re-sent every 0.5 s of vehicle time, for 20 s of it
    yaw = math.radians(90.0)
    q = [math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)]
    headings: list[float] = []
    sent_ms: list[int] = []

    def hold(msg: Any, now_ms: int) -> None:
        if now_ms >= 0 and (not sent_ms or now_ms >= sent_ms[-1] + 500):
            m.mav.set_attitude_target_send(0, 1, 1, 39, q, 0, 0, 0, 0.5)
            sent_ms.append(now_ms)
        if msg.get_type() == "VFR_HUD":
            headings.append(msg.heading)

    vehicle.read_for(m, 20.0, hold)
    assert len(headings) > 20
    assert headings[0] < 45 or headings[0] > 315  # started north
    tail = headings[-10:]
    assert all(abs(h - 90) <= 5 for h in tail), tail
    assert m.messages["VFR_HUD"].groundspeed > 0.3
    m.close()


def test_pymavlink_mission_upload_and_download(sitl, vehicle) -> None:
    m = connect(sitl.port, lockstep=True)
    wait_position_ok(m)
    home = wait_for(m, lambda h: True, "HOME_POSITION", GUARD_S) if "HOME_POSITION" not in \
        m.messages else m.messages["HOME_POSITION"]
    lat0, lon0 = home.latitude * 1e-7, home.longitude * 1e-7
    loader = mavwp.MAVWPLoader(target_system=1, target_component=1)
    for i, (dlat, dlon) in enumerate([(0, 0), (0.0005, 0), (0.0005, 0.0005)]):
        loader.add(mavutil.mavlink.MAVLink_mission_item_int_message(
            1, 1, i, 6 if i else 0, 16, 0, 1, 0, 0, 0, 0, round((lat0 + dlat) * 1e7),
            round((lon0 + dlon) * 1e7), 0))
    m.waypoint_clear_all_send()
    wait_for(m, lambda a: a.type == 0, "MISSION_ACK", GUARD_S)
    m.waypoint_count_send(loader.count())
    for _ in range(loader.count()):
        req = m.recv_match(type=["MISSION_REQUEST", "MISSION_REQUEST_INT"], blocking=True,
                           timeout=GUARD_S)
        assert req is not None
        m.mav.send(loader.wp(req.seq))
    ack = wait_for(m, lambda a: True, "MISSION_ACK", GUARD_S)
    assert ack.type == 0
    # a second client (a companion, not joined) downloads it; the ground station goes on
    # reading, so simulated time runs, until the companion has the vehicle's heartbeat
    companion = mavutil.mavlink_connection(f"tcp:127.0.0.1:{sitl.port}", source_system=1,
                                           source_component=191, autoreconnect=False)
    vehicle.read_until(m, lambda *_: companion.recv_match(type="HEARTBEAT") is not None)
    companion.waypoint_request_list_send()
    count = wait_for(companion, lambda c: True, "MISSION_COUNT", GUARD_S).count
    assert count == 3
    got = []
    for seq in range(count):
        companion.mav.mission_request_int_send(1, 1, seq)
        got.append(wait_for(companion, lambda it, s=seq: it.seq == s, "MISSION_ITEM_INT",
                            GUARD_S))
    companion.mav.mission_ack_send(1, 1, 0)
    assert (got[2].x, got[2].y) == (loader.wp(2).x, loader.wp(2).y)
    companion.close()
    m.close()


def test_mavproxy_sets_guided_arms_and_holds_a_heading(sitl_paced, vehicle, tmp_path) -> None:
    """MAVProxy as the ground station: GUIDED, arm, then SET_ATTITUDE_TARGET (type_mask 39,
    heading in the quaternion) from its message module; its own VFR_HUD readout shows the
    boat turn to the heading and hold it. MAVProxy does not join a lockstep and its repeat
    timers run on the wall clock, so the simulator is paced (5x: the 0.05 s repeat is 0.25 s
    of vehicle time, far inside the 3 s guided timeout); how long to hold is vehicle time."""
    sitl = sitl_paced
    watcher = connect(sitl.port, source_system=254, timeout_s=GUARD_S)
    wait_position_ok(watcher)
    start_deg = wait_for(watcher, lambda m: True, "VFR_HUD", GUARD_S).heading
    target_deg = (start_deg + 90) % 360
    half = math.radians(target_deg) / 2
    quat = f"[{math.cos(half):.7f},0,0,{math.sin(half):.7f}]"
    cmds = (
        "module load message; mode GUIDED; arm throttle; "
        f"repeat add 0.05 message SET_ATTITUDE_TARGET 0 1 1 39 {quat} 0 0 0 0.5; "
        "repeat add 0.1 status VFR_HUD"
    )
    mavproxy = [sys.executable, str(BIN / "mavproxy.py"), f"--master=tcp:127.0.0.1:{sitl.port}",
                "--non-interactive", "--state-basedir", str(tmp_path), "--aircraft", "boat",
                "--cmd", cmds]
    proc = subprocess.Popen(mavproxy, cwd=tmp_path, stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        hb = wait_for(watcher, lambda h: h.custom_mode == 15 and h.base_mode & 128,
                      "HEARTBEAT", GUARD_S)
        assert mavutil.mode_string_v10(hb) == "GUIDED"
        vehicle.read_for(watcher, 30.0)  # ample for a 90 degree turn, then holding it
    finally:
        os.kill(proc.pid, signal.SIGTERM)
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            os.kill(proc.pid, signal.SIGKILL)
            proc.wait(5)
        out = proc.stdout.read() if proc.stdout else ""
    assert "DO_SET_MODE: ACCEPTED" in out
    assert "COMPONENT_ARM_DISARM: ACCEPTED" in out
    headings = [int(h) for h in re.findall(r"VFR_HUD \{.*?heading : (\d+)", out)]
    assert len(headings) >= 5, out[-2000:]
    errors = [abs((h - target_deg + 180) % 360 - 180) for h in headings]
    assert max(errors[-3:]) <= 5, headings  # turned to the heading and holding it
    watcher.close()


def test_lockstep_duration_truth_and_tlog(tmp_path, sitl_tools) -> None:
    truth = tmp_path / "truth.jsonl"
    tlog = tmp_path / "run.tlog"
    sitl = sitl_tools.start_sitl("--lockstep", "--duration-s", "30", "--truth", str(truth),
                                 "--tlog", str(tlog))
    try:
        m = connect(sitl.port, lockstep=True)  # the clock starts when this client joins
        last = None
        end = time.monotonic() + GUARD_S
        while sitl.proc.poll() is None and time.monotonic() < end:
            msg = m.recv_match(type="SYSTEM_TIME", blocking=True, timeout=0.2)
            if msg is not None:
                last = msg
        assert sitl.proc.wait(GUARD_S) == 0
    finally:
        sitl_tools.stop(sitl.proc)
    assert last is not None and last.time_boot_ms >= 28_000
    lines = truth.read_text().splitlines()
    assert len(lines) > 10
    summary = json.loads(lines[-1])["summary"]
    assert summary["lockstep"]["late_replies"] == 0
    log = mavutil.mavlink_connection(str(tlog))
    types = set()
    first_stamp = None
    requests: list[int] = []
    answered: set[int] = set()
    while (msg := log.recv_match()) is not None:
        types.add(msg.get_type())
        first_stamp = first_stamp or msg._timestamp
        if msg.get_type() == "TIMESYNC" and msg.get_srcSystem() == 1 and msg.tc1 == 0:
            requests.append(msg.ts1)
        elif msg.get_type() == "TIMESYNC" and msg.get_srcSystem() == 255 and msg.tc1 != 0:
            answered.add(msg.ts1)
    assert {"HEARTBEAT", "GLOBAL_POSITION_INT", "ATTITUDE"} <= types
    assert msg is None and first_stamp is not None
    # the handshake is in the log: the simulator's requests (tokens: boot time in ns, strictly
    # increasing) and the client's answers, each echoing a request's token
    assert len(requests) >= 29 and requests == sorted(set(requests))
    assert requests[0] >= 0 and requests[-1] <= 30 * 10**9
    assert len(answered) >= 28 and answered <= set(requests)


def test_bad_arguments_exit_2_with_one_line(tmp_path) -> None:
    bad_yaml = tmp_path / "bad.yaml"
    bad_yaml.write_text("home: {lat_deg: 50.0, lon_deg: -1.0}\nparams: {WP_SPEEED: 2.0}\n")
    cases = [["--speedup", "-3"], ["--listen", "serial:/dev/ttyS0"], ["--home", "1,2"],
             ["--scenario", str(tmp_path / "missing.yaml")], ["--scenario", str(bad_yaml)],
             ["--speedup", "2", "--lockstep"]]
    for args in cases:
        res = subprocess.run([str(BIN / "sitl-boat"), *args], capture_output=True, text=True,
                             timeout=20)
        assert res.returncode == 2, (args, res.stderr)
        lines = res.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("sitl-boat: error:"), (args, lines)
        assert "Traceback" not in res.stderr
    res = subprocess.run([str(BIN / "sitl-boat"), "--scenario", str(bad_yaml)],
                         capture_output=True, text=True, timeout=20)
    assert "WP_SPEEED" in res.stderr


def test_sitl_boat_never_imports_papf_companion() -> None:
    offenders = []
    for path in (ROOT / "sitl_boat").rglob("*.py"):
        tree = ast.parse(path.read_text(), str(path))
        for node in ast.walk(tree):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module]
            elif isinstance(node, ast.Call) and getattr(node.func, "id", "") == "__import__":
                names = [a.value for a in node.args if isinstance(a, ast.Constant)]
            offenders += [f"{path}: {n}" for n in names if str(n).split(".")[0] ==
                          "papf_companion"]
    assert offenders == []
    assert os.path.isdir(ROOT / "sitl_boat")

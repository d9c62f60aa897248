"""sitl-boat forwards MAVLink between its links, as ArduPilot does: a ground station on one
connection sees what a companion on another sends, and its commands still reach the vehicle.

The ground station joins the lockstep, so simulated time runs exactly as fast as it reads; the
companion is a small pymavlink client (system 1, component 191) that speaks when told."""

from __future__ import annotations

import glob
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest
from pymavlink import mavutil
from support.mavclient import connect, wait_for

pytestmark = pytest.mark.sitl

BIN = Path(sys.executable).parent
GUARD_S = 60.0
"""Wall seconds a wait may take before the test counts as hung (never decides a result)."""
ONBOARD_CONTROLLER, AUTOPILOT_INVALID = 18, 8


def companion_client(port: int) -> mavutil.mavfile:
    return mavutil.mavlink_connection(f"tcp:127.0.0.1:{port}", source_system=1,
                                      source_component=191, autoreconnect=False)


def speak(c: mavutil.mavfile, text: str, value: float) -> None:
    c.mav.heartbeat_send(ONBOARD_CONTROLLER, AUTOPILOT_INVALID, 0, 0, 4)
    c.mav.statustext_send(5, text.encode())
    c.mav.named_value_float_send(0, b"cpa_m", value)


def from_companion(msg: Any) -> bool:
    return (msg.get_srcSystem(), msg.get_srcComponent()) == (1, 191)


def test_ground_station_sees_the_companion_and_still_commands_the_vehicle(sitl) -> None:
    gcs = connect(sitl.port, lockstep=True)
    comp = companion_client(sitl.port)
    try:
        speak(comp, "Avoid 235000001 head-on: stbd", 42.0)
        seen: dict[str, Any] = {}
        end = time.monotonic() + GUARD_S
        while len(seen) < 3 and time.monotonic() < end:
            msg = gcs.recv_match(type=["HEARTBEAT", "STATUSTEXT", "NAMED_VALUE_FLOAT"],
                                 blocking=True, timeout=0.5)
            if msg is not None and from_companion(msg):
                seen[msg.get_type()] = msg
        assert set(seen) == {"HEARTBEAT", "STATUSTEXT", "NAMED_VALUE_FLOAT"}, seen
        assert seen["HEARTBEAT"].type == ONBOARD_CONTROLLER
        assert seen["STATUSTEXT"].text == "Avoid 235000001 head-on: stbd"
        assert seen["NAMED_VALUE_FLOAT"].name == "cpa_m"
        assert seen["NAMED_VALUE_FLOAT"].value == pytest.approx(42.0)
        # a command for the vehicle is still handled by it (and not sent to the companion),
        # once it has booted (INITIALISING takes no mode change)
        wait_for(gcs, lambda h: h.get_srcComponent() == 1 and h.custom_mode != 16, "HEARTBEAT",
                 GUARD_S)
        gcs.mav.command_long_send(1, 1, 176, 0, 1, 15, 0, 0, 0, 0, 0)
        ack = wait_for(gcs, lambda a: a.command == 176, "COMMAND_ACK", GUARD_S)
        assert ack.result == 0 and ack.get_srcComponent() == 1
        wait_for(gcs, lambda h: h.get_srcComponent() == 1 and h.custom_mode == 15, "HEARTBEAT",
                 GUARD_S)
        # a command for the companion goes to it; the vehicle does not answer it
        gcs.mav.command_long_send(1, 191, 31000, 0, 7, 0, 0, 0, 0, 0, 0)
        got = wait_for(comp, lambda c: c.command == 31000, "COMMAND_LONG", GUARD_S)
        assert (got.get_srcSystem(), got.param1) == (255, 7)
        gcs.mav.command_long_send(1, 1, 512, 0, 1, 0, 0, 0, 0, 0, 0)  # a later marker
        acks = []
        end = time.monotonic() + GUARD_S
        while time.monotonic() < end:
            a = gcs.recv_match(type="COMMAND_ACK", blocking=True, timeout=0.5)
            if a is not None:
                acks.append(a.command)
                if a.command == 512:
                    break
        assert 512 in acks and 31000 not in acks
        # the companion sees the ground station's traffic too (its heartbeat-less TIMESYNC
        # aside): the vehicle's own messages and nothing of its own sent back to it
        assert not any(from_companion(m) for m in drain_all(comp))
    finally:
        comp.close()
        gcs.close()


def drain_all(m: mavutil.mavfile) -> list[Any]:
    out = []
    while (msg := m.recv_match(blocking=True, timeout=0.3)) is not None:
        out.append(msg)
    return out


def test_mavproxy_tlog_holds_the_companion_heartbeat_and_texts(sitl_paced, tmp_path) -> None:
    """MAVProxy as the ground station on its own connection: its own tlog must hold the
    companion's heartbeat, its text and its named value. MAVProxy does not join a lockstep, so
    the simulator is paced; the companion speaks once a wall second until MAVProxy's log has
    all three or the guard runs out."""
    sitl = sitl_paced
    mavproxy = [sys.executable, str(BIN / "mavproxy.py"), f"--master=tcp:127.0.0.1:{sitl.port}",
                "--non-interactive", "--state-basedir", str(tmp_path), "--aircraft", "boat"]
    proc = subprocess.Popen(mavproxy, cwd=tmp_path, stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    comp = companion_client(sitl.port)
    found: set[str] = set()
    try:
        end = time.monotonic() + GUARD_S
        while time.monotonic() < end and found != {"HEARTBEAT", "STATUSTEXT",
                                                    "NAMED_VALUE_FLOAT"}:
            speak(comp, "Engaged: GUIDED, goal 1/2", 17.5)
            while comp.recv_match(blocking=False) is not None:
                pass  # keep the companion's socket drained
            time.sleep(1.0)
            found = companion_messages_in(tmp_path)
    finally:
        comp.close()
        os.kill(proc.pid, signal.SIGTERM)
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            os.kill(proc.pid, signal.SIGKILL)
            proc.wait(5)
    found = companion_messages_in(tmp_path)
    assert found == {"HEARTBEAT", "STATUSTEXT", "NAMED_VALUE_FLOAT"}, found


def companion_messages_in(root: Path) -> set[str]:
    """The types of the companion's messages in every tlog MAVProxy wrote under ``root``."""
    found: set[str] = set()
    for path in glob.glob(str(root / "**" / "*.tlog"), recursive=True):
        log = mavutil.mavlink_connection(path)
        try:
            while (msg := log.recv_match()) is not None:
                if msg.get_type() != "BAD_DATA" and from_companion(msg):
                    if msg.get_type() == "STATUSTEXT" and msg.text != "Engaged: GUIDED, goal 1/2":
                        continue
                    found.add(msg.get_type())
        finally:
            log.close()
    return found

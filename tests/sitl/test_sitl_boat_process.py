"""sitl-boat as a process: it survives the guided-timeout loiter, holds its clock until a
client connects, and a failed start leaves an existing tlog alone."""

from __future__ import annotations

import math
import socket
import subprocess
import time

import pytest
from support.mavclient import connect, wait_for

pytestmark = pytest.mark.sitl


def test_guided_timeout_then_loiter_keeps_the_process_alive(sitl) -> None:
    """The crash repro: GUIDED, arm, SET_ATTITUDE_TARGET mask 39 thrust 0.5, stop sending;
    the loiter after the guided timeout brakes (negative throttle). The process must live
    and keep streaming for 10+ simulated seconds of that loiter."""
    m = connect(sitl.port)
    m.mav.request_data_stream_send(1, 1, 0, 4, 1)
    wait_for(m, lambda e: e.flags & 16, "EKF_STATUS_REPORT", 15.0)
    m.set_mode("GUIDED")
    wait_for(m, lambda a: a.command == 176 and a.result == 0, "COMMAND_ACK")
    m.arducopter_arm()
    wait_for(m, lambda a: a.command == 400 and a.result == 0, "COMMAND_ACK")
    yaw = math.radians(90.0)
    q = [math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)]
    end = time.monotonic() + 0.5  # 10 s of boat time at 20x, re-sent well inside 3 s
    while time.monotonic() < end:
        m.mav.set_attitude_target_send(0, 1, 1, 39, q, 0, 0, 0, 0.5)
        m.recv_match(blocking=True, timeout=0.02)
    wait_for(m, lambda t: "target not received" in t.text, "STATUSTEXT", 5.0)
    t0 = wait_for(m, lambda s: True, "SYSTEM_TIME").time_boot_ms
    last = wait_for(m, lambda s: s.time_boot_ms >= t0 + 12_000, "SYSTEM_TIME", 10.0)
    assert sitl.proc.poll() is None, sitl.proc.stderr.read() if sitl.proc.stderr else ""
    hud = wait_for(m, lambda v: True, "VFR_HUD")
    assert 0 <= hud.throttle <= 100
    assert wait_for(m, lambda s: s.time_boot_ms > last.time_boot_ms, "SYSTEM_TIME")
    assert sitl.proc.poll() is None
    m.close()


def test_clock_waits_for_the_first_client_even_at_speedup(sitl_factory) -> None:
    """Like ArduPilot's SITL on SERIAL0: nothing boots until a client connects, so a client
    that arrives late still sees INITIALISING and the whole boot."""
    sitl = sitl_factory("--speedup", "50")
    time.sleep(1.0)  # 50 s of simulated time if the clock were running
    m = connect(sitl.port)
    first = m.messages["HEARTBEAT"]
    assert first.custom_mode == 16 and first.system_status == 2
    st = wait_for(m, lambda s: True, "SYSTEM_TIME")
    assert st.time_boot_ms < 10_000
    m.close()


def test_failed_start_leaves_an_existing_tlog_untouched(tmp_path, sitl_tools) -> None:
    tlog = tmp_path / "earlier.tlog"
    tlog.write_bytes(b"an earlier run's log")
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen(1)
        port = busy.getsockname()[1]
        res = subprocess.run([str(sitl_tools.bin / "sitl-boat"), "--listen",
                              f"tcp:127.0.0.1:{port}", "--tlog", str(tlog)],
                             capture_output=True, text=True, timeout=20)
    assert res.returncode == 2, res.stderr
    assert res.stderr.startswith("sitl-boat: error: cannot open sockets")
    assert tlog.read_bytes() == b"an earlier run's log"

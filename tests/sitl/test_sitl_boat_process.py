"""sitl-boat as a process: it survives the guided-timeout loiter, holds its clock until a
client connects (in lockstep: until one joins, and again once the last joined one has left),
goes on at real time without a joined client that stops answering, and a failed start leaves
an existing tlog alone."""

from __future__ import annotations

import json
import math
import socket
import subprocess
import time
from pathlib import Path
from typing import Any

import pytest
from pymavlink import mavutil
from support.mavclient import connect, join_lockstep, wait_for

pytestmark = pytest.mark.sitl

GUARD_S = 60.0
"""Wall seconds a wait may take before the test counts as hung (never decides a result)."""


def truth_summary(path: Path) -> dict[str, Any]:
    last = json.loads(path.read_text().splitlines()[-1])
    return {"t_s": last["t_s"], **last["summary"]}


def test_guided_timeout_then_loiter_keeps_the_process_alive(sitl, vehicle) -> None:
    """The crash repro: GUIDED, arm, SET_ATTITUDE_TARGET mask 39 thrust 0.5, stop sending;
    the loiter after the guided timeout brakes (negative throttle). The process must live
    and keep streaming for 10+ simulated seconds of that loiter."""
    m = connect(sitl.port, lockstep=True)
    m.mav.request_data_stream_send(1, 1, 0, 4, 1)
    wait_for(m, lambda e: e.flags & 16, "EKF_STATUS_REPORT", GUARD_S)
    m.set_mode("GUIDED")
    wait_for(m, lambda a: a.command == 176 and a.result == 0, "COMMAND_ACK", GUARD_S)
    m.arducopter_arm()
    wait_for(m, lambda a: a.command == 400 and a.result == 0, "COMMAND_ACK", GUARD_S)
    yaw = math.radians(90.0)
    q = [math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)]
    sent_ms: list[int] = []

    def resend(_msg: Any, now_ms: int) -> None:  # every 0.5 s of vehicle time, inside 3 s
        if now_ms >= 0 and (not sent_ms or now_ms >= sent_ms[-1] + 500):
            m.mav.set_attitude_target_send(0, 1, 1, 39, q, 0, 0, 0, 0.5)
            sent_ms.append(now_ms)

    vehicle.read_for(m, 10.0, resend)
    assert len(sent_ms) >= 19
    timed_out_ms = vehicle.read_until(
        m, lambda t, _: t.get_type() == "STATUSTEXT" and "target not received" in t.text)
    assert 2_500 <= timed_out_ms - sent_ms[-1] <= 4_000  # the guided timeout, 3 s of vehicle time
    t0 = wait_for(m, lambda s: True, "SYSTEM_TIME", GUARD_S).time_boot_ms
    last = wait_for(m, lambda s: s.time_boot_ms >= t0 + 12_000, "SYSTEM_TIME", GUARD_S)
    assert sitl.proc.poll() is None, sitl.proc.stderr.read() if sitl.proc.stderr else ""
    hud = wait_for(m, lambda v: True, "VFR_HUD", GUARD_S)
    assert 0 <= hud.throttle <= 100
    assert wait_for(m, lambda s: s.time_boot_ms > last.time_boot_ms, "SYSTEM_TIME", GUARD_S)
    assert sitl.proc.poll() is None
    m.close()


def test_clock_waits_for_the_first_client_even_at_speedup(sitl_factory) -> None:
    """Like ArduPilot's SITL on SERIAL0: nothing boots until a client connects, so a client
    that arrives late still sees INITIALISING and the whole boot."""
    sitl = sitl_factory("--speedup", "50")
    time.sleep(1.0)  # 50 s of simulated time if the clock were running
    m = connect(sitl.port, timeout_s=GUARD_S)
    first = m.messages["HEARTBEAT"]
    assert first.custom_mode == 16 and first.system_status == 2
    st = wait_for(m, lambda s: True, "SYSTEM_TIME", GUARD_S)
    assert st.time_boot_ms < 10_000
    m.close()


def test_lockstep_clock_runs_from_the_join_and_stands_still_once_it_leaves(
        sitl_factory, sitl_tools, vehicle, tmp_path) -> None:
    """In lockstep a watching ground station (one that never joins) neither starts the clock
    (within the budget) nor holds it back; the clock starts when a client joins, and stands
    still when the last joined client leaves, however long the wall clock runs."""
    truth = tmp_path / "truth.jsonl"
    sitl = sitl_factory("--lockstep", "--lockstep-timeout-s", "30", "--truth", str(truth))
    watcher = mavutil.mavlink_connection(f"tcp:127.0.0.1:{sitl.port}", source_system=254,
                                         source_component=190, autoreconnect=False)
    watcher.mav.request_data_stream_send(1, 1, 0, 10, 1)  # frequent output: a still clock shows
    time.sleep(1.0)  # hundreds of simulated seconds, had the watcher started the clock
    joined = connect(sitl.port, lockstep=True, timeout_s=GUARD_S)
    first = joined.messages["HEARTBEAT"]
    assert first.custom_mode == 16 and first.system_status == 2  # INITIALISING
    st = wait_for(joined, lambda s: True, "SYSTEM_TIME", GUARD_S)
    assert st.time_boot_ms < 2_000

    # the joined client reads 20 s of vehicle time while the watcher reads nothing
    joined_ms = vehicle.read_until(joined, lambda _, now: now >= 20_000)
    hb = watcher.recv_match(type="HEARTBEAT", blocking=True, timeout=GUARD_S)
    assert hb is not None and hb.custom_mode == 16  # it too saw the boot from the start
    seen_ms = vehicle.read_until(watcher, lambda _, now: now >= joined_ms - 1_000)

    # the last joined client leaves: nothing new after it, for as long as the wall clock runs
    joined.close()
    _, stood_ms = vehicle.drain(watcher, 1.0)
    assert max(seen_ms, stood_ms) <= joined_ms + 1_000, (joined_ms, seen_ms, stood_ms)
    time.sleep(1.0)
    count, newest = vehicle.drain(watcher, 0.5)
    assert count == 0, f"{count} messages (newest time_boot_ms {newest}) after the time stood"
    assert sitl.proc.poll() is None
    watcher.close()
    assert sitl_tools.stop(sitl.proc) == 0
    summary = truth_summary(truth)
    assert summary["lockstep"]["late_replies"] == 0  # nobody was waited for past the budget
    assert abs(summary["t_s"] * 1000 - max(seen_ms, stood_ms)) <= 100


def test_lockstep_budget_starts_with_the_client_that_is_there(sitl_factory) -> None:
    """A client that connected and left (a port probe) must not start the clock for the next
    one: that one still gets a full budget to join, and the clock starts at its join."""
    sitl = sitl_factory("--lockstep", "--lockstep-timeout-s", "2")
    socket.create_connection(("127.0.0.1", sitl.port), timeout=GUARD_S).close()
    time.sleep(2.5)  # longer than the probe's budget
    m = mavutil.mavlink_connection(f"tcp:127.0.0.1:{sitl.port}", source_system=255,
                                   source_component=190, autoreconnect=False)
    time.sleep(0.3)  # well inside this client's own budget, before it joins
    early = []
    while (msg := m.recv_match(blocking=False)) is not None:
        early.append(msg)
    join_lockstep(m)
    request = m.recv_match(type="TIMESYNC", condition="TIMESYNC.tc1==0", blocking=True,
                           timeout=GUARD_S)
    m.close()
    assert request is not None
    newest = max((getattr(e, "time_boot_ms", -1) for e in early), default=-1)
    assert early == [], f"{len(early)} messages before the join (up to {newest} ms)"
    assert request.ts1 < 1_000_000_000  # the first frame held for it: at the start of the boot


def test_lockstep_client_that_stops_answering_is_late_then_real_time(
        sitl_factory, sitl_tools, vehicle, tmp_path) -> None:
    """A joined client that stops reading holds the simulation for the budget only; then it is
    counted late and simulated time goes on at the real rate, to --duration-s."""
    truth = tmp_path / "truth.jsonl"
    sitl = sitl_factory("--lockstep", "--lockstep-timeout-s", "0.5", "--scenario",
                        str(sitl_tools.fast_boot), "--truth", str(truth), "--duration-s", "5")
    m = connect(sitl.port, lockstep=True, timeout_s=GUARD_S)
    m.mav.request_data_stream_send(1, 1, 0, 10, 1)
    stopped_ms = vehicle.read_until(m, lambda _, now: now >= 1_000)
    stopped_wall = time.monotonic()
    assert sitl.proc.wait(GUARD_S) == 0
    waited_wall_s = time.monotonic() - stopped_wall
    m.close()
    stderr = sitl.proc.stderr.read() if sitl.proc.stderr else ""
    assert "did not answer within 0.5 s (wall)" in stderr, stderr
    summary = truth_summary(truth)
    late = summary["lockstep"]["late"]
    assert summary["lockstep"]["late_replies"] >= 1 and len(late) >= 1
    # held where the client stopped, for the budget; then the rest at the real rate
    assert abs(late[-1]["t_s"] * 1000 - stopped_ms) <= 300, (late, stopped_ms)
    assert late[-1]["waited_wall_s"] >= 0.5
    assert summary["t_s"] >= 5.0 - 1e-6
    rest_s = 5.0 - late[-1]["t_s"]
    assert waited_wall_s >= 0.5 + 0.9 * rest_s, (waited_wall_s, rest_s)


def test_lockstep_late_client_that_reads_again_is_waited_for_again(
        sitl_factory, sitl_tools, vehicle, tmp_path) -> None:
    """A late client that answers again is waited for again: when it next stops reading, the
    simulation holds where it stopped (for the budget) instead of running on."""
    truth = tmp_path / "truth.jsonl"
    sitl = sitl_factory("--lockstep", "--lockstep-timeout-s", "1", "--scenario",
                        str(sitl_tools.fast_boot), "--truth", str(truth), "--duration-s", "20")
    m = connect(sitl.port, lockstep=True, timeout_s=GUARD_S)
    m.mav.request_data_stream_send(1, 1, 0, 10, 1)
    first_ms = vehicle.read_until(m, lambda _, now: now >= 2_000)
    time.sleep(3.0)  # late after the 1 s budget, then about 2 s at the real rate
    second_ms = vehicle.read_until(m, lambda _, now: now >= 10_000)
    time.sleep(3.0)
    end = time.monotonic() + GUARD_S
    while sitl.proc.poll() is None and time.monotonic() < end:
        m.recv_match(blocking=True, timeout=0.2)
    assert sitl.proc.wait(GUARD_S) == 0
    m.close()
    stderr = sitl.proc.stderr.read() if sitl.proc.stderr else ""
    assert stderr.count("did not answer within 1 s (wall)") >= 2, stderr
    summary = truth_summary(truth)
    late_ms = [e["t_s"] * 1000 for e in summary["lockstep"]["late"]]
    assert summary["lockstep"]["late_replies"] == len(late_ms) >= 2
    assert any(abs(t - first_ms) <= 300 for t in late_ms), (late_ms, first_ms)
    assert any(abs(t - second_ms) <= 300 for t in late_ms), (late_ms, second_ms)
    assert summary["t_s"] >= 20.0 - 1e-6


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

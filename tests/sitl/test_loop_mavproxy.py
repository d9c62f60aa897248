"""MAVProxy, the real ground station, as a third process on the loop: sitl-boat and the
service in lockstep, MAVProxy watching on its own connection (it never joins the lockstep,
so it never holds the simulation back).

MAVProxy connects before the service starts, while the clock stands still, so the voyage
begins at the service's join and is the same on any machine. An operator client watches it
until the head-on encounter is over, then joins the lockstep (time now runs as it reads) and
tells MAVProxy `mode MANUAL` on its console, as an operator would type it; the service must
yield. MAVProxy's own tlog must hold the companion's heartbeat, its intent texts in order and
its named values.
"""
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
from sitl.limits import SPEEDUP
from support.loop import run_loop, tlog_messages
from support.mavclient import join_lockstep
from support.processes import BIN, SitlProcess

pytestmark = pytest.mark.sitl

HEAD_ON = 235100001
COMPANION = (1, 191)
MAVPROXY = (255, 230)
MANUAL = 0
GUARD_S = 90.0
"""Wall seconds a wait may take before the test counts as hung (never decides a result)."""
REPLY_BUDGET_S = 60.0
"""The simulator's lockstep budget: how long the clock waits for a first client to join, and
for a joined one to answer, before it goes on without (never reached unless hung)."""


def mavproxy_tlog_messages(root: Path) -> list[Any]:
    out = []
    for path in sorted(glob.glob(str(root / "**" / "*.tlog"), recursive=True)):
        log = mavutil.mavlink_connection(path)
        try:
            while (msg := log.recv_match()) is not None:
                if msg.get_type() != "BAD_DATA":
                    out.append(msg)
        finally:
            log.close()
    return out


def who(msg: Any) -> tuple[int, int]:
    return msg.get_srcSystem(), msg.get_srcComponent()


def mavproxy_logged(root: Path, prefix: str) -> bool:
    """Whether MAVProxy's tlog already holds a companion text starting with `prefix`."""
    return any(who(m) == COMPANION and m.get_type() == "STATUSTEXT" and m.text.startswith(prefix)
               for m in mavproxy_tlog_messages(root))


def test_mavproxy_sees_the_service_s_intent_and_its_mode_change_makes_it_yield(
        tmp_path: Path) -> None:
    mp_dir = tmp_path / "mavproxy"
    mp_dir.mkdir()
    procs: list[subprocess.Popen[str]] = []

    def mavproxy_on_the_link(sitl: SitlProcess) -> None:
        """Before the service starts: nobody has joined, so the clock stands still (for the
        reply budget) while MAVProxy connects, and the voyage, started by the service's join,
        is the same however long MAVProxy took."""
        mp = subprocess.Popen(
            [sys.executable, str(BIN / "mavproxy.py"), f"--master=tcp:127.0.0.1:{sitl.port}",
             "--state-basedir", str(mp_dir), "--aircraft", "boat"], cwd=mp_dir,
            stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            text=True)
        procs.append(mp)
        assert mp.stdin is not None
        mp.stdin.write("set flushlogs 1\n")  # every packet reaches its tlog as it arrives
        mp.stdin.flush()
        watch = mavutil.mavlink_connection(f"tcp:127.0.0.1:{sitl.port}", source_system=254,
                                           autoreconnect=False)  # reads, never joins
        try:
            end = time.monotonic() + GUARD_S
            while time.monotonic() < end:
                msg = watch.recv_match(type="HEARTBEAT", blocking=True, timeout=0.5)
                if msg is not None and who(msg) == MAVPROXY:
                    return
            raise AssertionError("MAVProxy never came on the link")
        finally:
            watch.close()

    def operator(sitl: SitlProcess, service: subprocess.Popen[str]) -> dict[str, Any]:
        (mp,) = procs
        assert mp.stdin is not None
        # Watching until the head-on encounter is over, then joined to the lockstep, so the
        # voyage waits while MAVProxy relays the operator's command.
        op = mavutil.mavlink_connection(f"tcp:127.0.0.1:{sitl.port}", source_system=255,
                                        source_component=190, autoreconnect=False)
        # a ground station's heartbeat teaches the simulator's router a route to this link,
        # so broadcasts (the companion's texts) come out on it too
        op.mav.heartbeat_send(mavutil.mavlink.MAV_TYPE_GCS, mavutil.mavlink.MAV_AUTOPILOT_INVALID,
                              0, 0, 0)
        texts: list[str] = []
        modes: list[int] = []
        try:
            end = time.monotonic() + GUARD_S
            state = "voyage"
            while time.monotonic() < end and state != "yielded":
                msg = op.recv_match(type=["HEARTBEAT", "STATUSTEXT"], blocking=True,
                                    timeout=0.5)
                if msg is None:
                    continue
                if msg.get_type() == "STATUSTEXT" and who(msg) == COMPANION:
                    texts.append(msg.text)
                if state == "voyage":
                    if any(t.startswith(f"Clear of {HEAD_ON}") for t in texts):
                        join_lockstep(op)  # time now runs as this client reads
                        mp.stdin.write("mode MANUAL\n")
                        mp.stdin.flush()
                        state = "mode"
                elif msg.get_type() == "HEARTBEAT" and who(msg) == (1, 1):
                    modes.append(msg.custom_mode)
                    if msg.custom_mode == MANUAL and any(t.startswith("Yielded") for t in texts):
                        state = "yielded"
            assert state == "yielded", (state, texts)
            while time.monotonic() < end and not mavproxy_logged(mp_dir, "Yielded"):
                time.sleep(0.2)  # MAVProxy reads and logs at its own pace, the machine's load
        finally:
            op.close()
            service.send_signal(signal.SIGTERM)
        return {"texts": texts, "modes": modes}

    try:
        result = run_loop(tmp_path, "head_on.yaml", speedup=SPEEDUP, max_wall_s=GUARD_S,
                          before=mavproxy_on_the_link, during=operator,
                          sitl_args=("--lockstep-timeout-s", str(REPLY_BUDGET_S)))
    finally:
        for p in procs:
            if p.poll() is None:
                os.kill(p.pid, signal.SIGTERM)
                try:
                    p.wait(10)
                except subprocess.TimeoutExpired:
                    p.kill()
                    p.wait(5)
    assert result.service_rc == 0, result.service_stderr
    # the service saw the change as the operator's and stopped steering
    modes = [e for e in result.events_of("mode") if e["new"] == "MANUAL" and e["old"] == "GUIDED"]
    assert modes and modes[0]["by"] == "operator", modes
    targets = [m.time_boot_ms / 1000.0 for m in tlog_messages(result.out / "companion.tlog")
               if m.get_type() == "SET_ATTITUDE_TARGET"]
    assert targets and not [t for t in targets if t > modes[0]["t_s"] + 0.5]
    logged = mavproxy_tlog_messages(mp_dir)
    mine = [m for m in logged if who(m) == COMPANION]
    assert any(m.get_type() == "HEARTBEAT" and m.type == 18 for m in mine)  # onboard controller
    texts = [m.text for m in mine if m.get_type() == "STATUSTEXT"]
    order = [next((i for i, t in enumerate(texts) if t.startswith(prefix)), None) for prefix in (
        "Engaged: GUIDED, goal 1/1", f"Avoid {HEAD_ON} head-on: stbd", f"Clear of {HEAD_ON}",
        "Yielded to MANUAL (operator)")]
    assert None not in order and order == sorted(order), texts
    names = {m.name for m in mine if m.get_type() == "NAMED_VALUE_FLOAT"}
    assert names == {"PAPF_CPA", "PAPF_TCPA", "PAPF_CLR", "PAPF_GOAL", "PAPF_STAT"}
    cpa = [m.value for m in mine if m.get_type() == "NAMED_VALUE_FLOAT" and m.name == "PAPF_CPA"]
    assert any(v > 0 for v in cpa) and any(v == -1.0 for v in cpa)

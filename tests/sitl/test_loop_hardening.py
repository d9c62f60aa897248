"""Hardening in the loop: a short outage under `wait`, an autopilot restart, a stranger client.

Both processes run as in test_loop_operations.py (lockstep, judged by the simulator's truth and
the vehicle's own tlog of what it received).
"""

from __future__ import annotations

import time
from typing import Any

import pytest
from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as mavlink
from sitl.test_loop_operations import (
    COMPANION,
    ISLET,
    FaultyRelay,
    assert_voyage,
    event_times,
    ground_station,
    hand_over,
    run_with_relay,
    under_way,
    who,
    with_vehicle_time,
)
from support.loop import LoopResult, tlog_messages, vehicle_time_s
from support.mavclient import wait_for
from support.processes import SitlProcess

pytestmark = pytest.mark.sitl

POSITION_ONLY = 0b110111111000  # POSITION_TARGET_TYPEMASK: ignore velocity, accel, yaw
BLACKOUT_START_S, BLACKOUT_END_S = 40.0, 44.5  # vehicle time: a 4.5 s outage


def holds_received(result: LoopResult) -> list[float]:
    """Vehicle times at which the vehicle received a DO_SET_MODE HOLD from the service."""
    return [t for t, m in with_vehicle_time(tlog_messages(result.out / "vehicle.tlog"))
            if t is not None and who(m) == COMPANION and m.get_type() == "COMMAND_LONG"
            and m.command == mavlink.MAV_CMD_DO_SET_MODE
            and int(m.param2) == mavlink.ROVER_MODE_HOLD]


def test_a_short_blackout_under_wait_does_not_end_the_mission(tmp_path) -> None:
    """Before: the HOLD asked for during the outage was re-sent once the link was back and
    the failsafe had cleared; under `wait` the vehicle then held for good."""
    relay = FaultyRelay("blackhole", BLACKOUT_START_S, BLACKOUT_END_S)

    def operator(sitl: SitlProcess, service: Any) -> dict[str, Any]:
        relay.wait_for_service(service)
        m = ground_station(sitl.port)
        try:
            return {"guided_s": hand_over(m)}
        finally:
            m.close()

    # Both clocks run on through the outage as a real boat's and its companion's do: the
    # simulator waits 0.5 s for a silent client, the service's clock runs on after 0.5 s.
    result = run_with_relay(tmp_path, relay, during=operator,
                            sitl_args=("--lockstep-timeout-s", "0.5"),
                            overrides={"guidance": {"engagement": "wait"},
                                       "clock": {"silence_grace_s": 0.5}})
    assert relay.dropped_s and relay.dropped_to_vehicle_bytes > 0, "the outage did not happen"
    # the service did ask for HOLD during the outage (stale position), and withdrew it
    holds = [e for e in result.events_of("request") if e.get("mode") == "HOLD"]
    asked = [e for e in holds if e.get("state") != "withdrawn"
             and BLACKOUT_START_S - 0.2 <= e["t_s"] < BLACKOUT_END_S]
    assert asked, holds
    # the vehicle never got a HOLD between the outage and the end of the voyage
    finished = event_times(result, "finished")
    assert finished, "the voyage did not finish"
    late = [t for t in holds_received(result) if BLACKOUT_END_S <= t < finished[0]]
    assert not late, late
    withdrawn = [e for e in holds if e.get("state") == "withdrawn"]
    assert withdrawn and withdrawn[0]["t_s"] >= BLACKOUT_END_S - 0.2, holds
    assert event_times(result, "failsafe", state="clear"), "the failsafe never cleared"
    modes: list[Any] = [e for e in result.events_of("mode")
                        if BLACKOUT_START_S <= e["t_s"] < finished[0]]
    assert all(e["new"] != "HOLD" for e in modes), modes
    assert_voyage(result, ISLET)


def test_a_stranger_s_position_targets_while_the_service_steers_are_an_override(
        tmp_path) -> None:
    """A second client (system 77) sends its own guided position targets: the vehicle
    reports navigating to a point the service never sent; the service says so."""
    relay = FaultyRelay("none", 0.0, 0.0)

    def stranger(sitl: SitlProcess, service: Any) -> dict[str, Any]:
        relay.wait_for_service(service)
        watch = ground_station(sitl.port, lockstep=False)
        m = mavutil.mavlink_connection(f"tcp:127.0.0.1:{sitl.port}", source_system=77,
                                       source_component=190, autoreconnect=False)
        try:
            under_way(watch)
            pos = wait_for(watch, lambda p: True, "GLOBAL_POSITION_INT", 30.0)
            t_start = vehicle_time_s(watch)
            end = time.monotonic() + 3.0
            while time.monotonic() < end:
                m.mav.set_position_target_global_int_send(
                    0, 1, 1, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, POSITION_ONLY,
                    pos.lat + 20_000, pos.lon, 0.0, 0, 0, 0, 0, 0, 0, 0, 0)
                time.sleep(0.01)
            return {"start_s": t_start}
        finally:
            m.close()
            watch.close()

    result = run_with_relay(tmp_path, relay, during=stranger)
    assert result.service_rc == 0, result.service_stderr
    found = [e for e in result.events_of("override") if e.get("active")]
    assert found, result.events_of("override")
    assert found[0]["t_s"] >= result.extra["start_s"] - 1.0, (found, result.extra)
    assert "overridden" in result.service_stderr
    said = [e["text"] for e in result.events_of("intent")]
    assert any(t.startswith("Overridden: ") for t in said), said  # the ground station is told

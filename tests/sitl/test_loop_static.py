"""The service steering sitl-boat past charted obstacles, judged by the simulator's truth.

Each test runs sitl-boat and `papf-companion run` as two processes over loopback TCP in
simulated time (tests/support/loop.py) and asserts on the truth log: every goal reached in
order, no collision, hull clearance above the limits of tests/sitl/limits.py. The open-water
runs also read the service's own tlog to check what it put on the wire.
"""

from __future__ import annotations

import math
import statistics
from typing import Any

import pytest
import yaml
from pymavlink.dialects.v20 import ardupilotmega as mavlink
from sitl.limits import (
    GUIDANCE_PERIOD_S,
    SPEEDUP,
    assert_kept_up,
    assert_reached_in_order,
    assert_safe,
    intervals,
    scenario_goals,
)
from support.loop import SCENARIOS, LoopResult, run_loop, tlog_messages

pytestmark = pytest.mark.sitl

COMPANION = (1, 191)  # the service's MAVLink system and component
VEHICLE = (1, 1)
MAX_WALL_S = 90.0  # generous for a loaded machine; a passing run takes ~10 s


def voyage(tmp_path: Any, scenario: str, **overrides: Any) -> tuple[LoopResult, list[float]]:
    """Run a scenario and apply the common verdict; returns the truth times of the goals."""
    result = run_loop(tmp_path, scenario, speedup=SPEEDUP, overrides=overrides,
                      max_wall_s=MAX_WALL_S)
    assert result.service_rc == 0, result.service_stderr
    times = assert_reached_in_order(result, scenario_goals(SCENARIOS / scenario))
    assert_safe(result)
    assert_kept_up(result)
    return result, times


def who_is(msg: Any, who: tuple[int, int]) -> bool:
    return (msg.get_srcSystem(), msg.get_srcComponent()) == who


def sent_by(msgs: list[Any], who: tuple[int, int], kind: str | None = None) -> list[Any]:
    return [m for m in msgs if (m.get_srcSystem(), m.get_srcComponent()) == who
            and (kind is None or m.get_type() == kind)]


def vehicle_times_of(msgs: list[Any], wanted: list[Any]) -> list[float]:
    """The vehicle time of each wanted message: the newest vehicle time_boot_ms before it in
    file order (the service logs frames in the order it handles them)."""
    ids = {id(m) for m in wanted}
    now_s: float | None = None
    out = []
    for m in msgs:
        if (m.get_srcSystem(), m.get_srcComponent()) == VEHICLE and hasattr(m, "time_boot_ms"):
            now_s = m.time_boot_ms / 1000.0
        elif id(m) in ids and now_s is not None:
            out.append(now_s)
    return out


# --- open water -------------------------------------------------------------------------------
@pytest.mark.parametrize("command", ["attitude", "velocity"])
def test_open_water_reaches_both_waypoints_in_order(tmp_path, command: str) -> None:
    result, (t_first, t_second) = voyage(tmp_path, "open_water.yaml",
                                         guidance={"command": command})
    assert t_first < t_second
    msgs = tlog_messages(result.out / "companion.tlog")
    attitude = sent_by(msgs, COMPANION, "SET_ATTITUDE_TARGET")
    global_int = sent_by(msgs, COMPANION, "SET_POSITION_TARGET_GLOBAL_INT")
    local_ned = sent_by(msgs, COMPANION, "SET_POSITION_TARGET_LOCAL_NED")
    assert not local_ned
    # one target per guidance period while guiding (the truth says how long that was)
    expected = 0.8 * t_second / GUIDANCE_PERIOD_S
    if command == "attitude":
        assert not global_int
        assert len(attitude) > expected, (len(attitude), expected)
        for m in attitude:
            assert m.type_mask & mavlink.ATTITUDE_TARGET_TYPEMASK_BODY_YAW_RATE_IGNORE
            assert not m.type_mask & mavlink.ATTITUDE_TARGET_TYPEMASK_THROTTLE_IGNORE
            assert 0.0 <= m.thrust <= 1.0
            assert math.isclose(math.hypot(*m.q), 1.0, abs_tol=1e-6)
        stamps = [m.time_boot_ms / 1000.0 for m in attitude]
    else:
        assert not attitude
        assert len(global_int) > expected, (len(global_int), expected)
        ignore = (mavlink.POSITION_TARGET_TYPEMASK_X_IGNORE
                  | mavlink.POSITION_TARGET_TYPEMASK_Y_IGNORE
                  | mavlink.POSITION_TARGET_TYPEMASK_AX_IGNORE
                  | mavlink.POSITION_TARGET_TYPEMASK_AY_IGNORE
                  | mavlink.POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE)
        used = (mavlink.POSITION_TARGET_TYPEMASK_VX_IGNORE
                | mavlink.POSITION_TARGET_TYPEMASK_VY_IGNORE
                | mavlink.POSITION_TARGET_TYPEMASK_YAW_IGNORE)
        for m in global_int:
            assert m.type_mask & ignore == ignore, m
            assert not m.type_mask & used, m
            assert m.vx >= 0.0 and m.vy == 0.0, m  # ahead at |v|, the heading is the yaw
        stamps = [m.time_boot_ms / 1000.0 for m in global_int]
        # the vehicle never refused them (it says so in a STATUSTEXT)
        texts = [m.text for m in sent_by(msgs, VEHICLE, "STATUSTEXT")]
        assert not [t for t in texts if "Ignoring" in t], texts
    assert statistics.median(intervals(stamps)) == pytest.approx(GUIDANCE_PERIOD_S, abs=0.02)
    # the final leg heads from the first waypoint to the second: north-east (compass 45 deg)
    leg = [s["own"]["heading_deg"] for s in result.states if t_first + 30 < s["t_s"] < t_second]
    assert leg and abs(statistics.median(leg) - 45.0) < 10.0, statistics.median(leg)


def test_open_water_link_housekeeping(tmp_path) -> None:
    """Companion HEARTBEAT at 1 Hz of vehicle time, and telemetry asked for by message id."""
    result, _ = voyage(tmp_path, "open_water.yaml")
    msgs = tlog_messages(result.out / "companion.tlog")
    beats = sent_by(msgs, COMPANION, "HEARTBEAT")
    assert beats
    for hb in beats:
        assert (hb.type, hb.autopilot) == (mavlink.MAV_TYPE_ONBOARD_CONTROLLER,
                                           mavlink.MAV_AUTOPILOT_INVALID)
    beat_times = vehicle_times_of(msgs, beats)
    gaps = intervals(beat_times)
    assert 0.9 <= statistics.median(gaps) <= 1.2, gaps[:20]
    assert max(gaps) < 1.5, max(gaps)
    span_s = beat_times[-1] - beat_times[0]
    assert len(beat_times) >= 0.8 * span_s, (len(beat_times), span_s)
    # SET_MESSAGE_INTERVAL (MAV_CMD 511): GLOBAL_POSITION_INT at 5 Hz, ATTITUDE at 10 Hz ...
    asked = {int(c.param1): c.param2 for c in sent_by(msgs, COMPANION, "COMMAND_LONG")
             if c.command == mavlink.MAV_CMD_SET_MESSAGE_INTERVAL}
    assert asked.get(mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT) == 200_000, asked
    assert asked.get(mavlink.MAVLINK_MSG_ID_ATTITUDE) == 100_000, asked
    acks = [a for a in sent_by(msgs, VEHICLE, "COMMAND_ACK")
            if a.command == mavlink.MAV_CMD_SET_MESSAGE_INTERVAL]
    assert len(acks) == len(asked) and all(a.result == 0 for a in acks), acks
    # ... and the vehicle then sends them at that rate of its own time
    fixes = [m.time_boot_ms / 1000.0 for m in sent_by(msgs, VEHICLE, "GLOBAL_POSITION_INT")]
    assert statistics.median(intervals(fixes)) == pytest.approx(0.2, abs=0.01)


# --- charted obstacles ------------------------------------------------------------------------
def test_one_island_on_the_track_is_passed_clear(tmp_path) -> None:
    voyage(tmp_path, "one_island.yaml")


def test_crescent_reef_trap_is_escaped(tmp_path) -> None:
    """The reef's cup faces the boat on the direct line: a plain potential field parks in it."""
    result, (t_goal,) = voyage(tmp_path, "crescent.yaml")
    stalls = [e for e in result.events_of("failsafe")
              if e.get("state") == "start" and e["reason"].startswith("planner")]
    assert not stalls, stalls
    # no lingering at the cup: within 1.5 x the time of the direct 500 m at 2 m/s
    assert t_goal < 1.5 * 500.0 / 2.0, t_goal


def test_narrow_channel_between_two_islands(tmp_path) -> None:
    """The direct line runs into the east island; the way is the 40 m gap beside it."""
    result, _ = voyage(tmp_path, "narrow_channel.yaml")
    # through the gap (x in -20..20 on the islands' line y = 250), not round the outside
    crossing = next(s["own"] for s in result.states if s["own"]["y_m"] >= 250.0)
    assert abs(crossing["x_m"]) < 20.0 - 2.0, crossing


# --- leaving --------------------------------------------------------------------------------
@pytest.mark.parametrize("speedup", [None, 5.0], ids=["lockstep", "wall_5x"])
def test_hold_at_the_last_goal_is_confirmed_before_the_service_leaves(
        tmp_path, speedup: float | None) -> None:
    """--exit-when-done: the service stays until the vehicle has acknowledged the HOLD and
    reports it in its heartbeat. ArduRover drops what a client had sent when its TCP
    connection closes, so a service that left at once could leave the boat in GUIDED."""
    # open water with one goal 60 m ahead, and a Rover's parameters (no GUID_TIMEOUT)
    scenario = yaml.safe_load((SCENARIOS / "open_water.yaml").read_text(encoding="utf-8"))
    scenario["params"].pop("GUID_TIMEOUT", None)
    scenario["task"]["goals"] = [{"x_m": 0.0, "y_m": 60.0, "acceptance_radius_m": 8.0}]
    path = tmp_path / "short_open_water.yaml"
    path.write_text(yaml.safe_dump(scenario, sort_keys=False), encoding="utf-8")
    # wall-paced, a stalled process is seconds of vehicle time: not this test's subject
    # (at 5x a 0.3 s stall of a loaded machine is a 1.5 s target gap, the default failsafe)
    tolerant = {"guidance": {"max_estimate_age_s": 2.5}, "filter": {"max_dead_reckoning_s": 3.0},
                "keepup": {"failsafe_gap_fraction": 1.0}}
    result = run_loop(tmp_path, path, speedup=speedup, max_wall_s=MAX_WALL_S,
                      overrides=tolerant if speedup else None)
    assert result.service_rc == 0, result.service_stderr
    assert result.events_of("finished"), "the goal was not reached"
    assert result.events[-1]["event"] == "stop", result.events[-3:]
    holds = [e for e in result.events_of("request") if e.get("mode") == "HOLD"]
    assert holds and holds[-1]["reason"] == "last goal reached", holds

    def is_hold_request(m: Any) -> bool:
        return (m.get_type() == "COMMAND_LONG" and m.command == mavlink.MAV_CMD_DO_SET_MODE
                and m.param2 == mavlink.ROVER_MODE_HOLD)

    def confirmation(msgs: list[Any], after: int) -> tuple[bool, bool]:
        """(the HOLD acknowledged to the service, a vehicle HEARTBEAT in HOLD) after `after`."""
        acked = any(m.get_type() == "COMMAND_ACK" and m.command == mavlink.MAV_CMD_DO_SET_MODE
                    and m.result == mavlink.MAV_RESULT_ACCEPTED and m.target_component == 191
                    for m in sent_by(msgs[after:], VEHICLE))
        held = any(m.custom_mode == mavlink.ROVER_MODE_HOLD
                   for m in sent_by(msgs[after:], VEHICLE, "HEARTBEAT"))
        return acked, held

    def last_request(msgs: list[Any]) -> int:
        return max(i for i, m in enumerate(msgs) if who_is(m, COMPANION) and is_hold_request(m))

    # the vehicle's own log: after the last goal it took the HOLD and reported it
    vehicle = tlog_messages(result.out / "vehicle.tlog")
    assert confirmation(vehicle, last_request(vehicle)) == (True, True)
    # and the service read both before it closed its connection
    own = tlog_messages(result.out / "companion.tlog")
    assert confirmation(own, last_request(own)) == (True, True), \
        "the service left before the HOLD was confirmed"


"""The service, unchanged, against a real ArduRover SITL (motorboat frame and defaults).

The loops of tests/sitl/ on ArduPilot's own autopilot: open water to two goals with the
service started on a ready vehicle, the island with the service started before the autopilot
boots (it must wait for a vehicle that can arm, then take over), and an operator who switches
to MANUAL, then HOLD, then back to GUIDED while the service stands back. Every run ends with
`--exit-when-done` at the last goal: the HOLD must be acknowledged to the service and the
vehicle must stay in HOLD afterwards, never reach it through Rover's guided timeout.

Judged by ArduPilot's simulator state (SIM_STATE) with the pass marks of tests/sitl/limits.py.
Paced by the wall clock at ARDUPILOT_SPEEDUP (default 2): budgets are simulated seconds, no
wall-clock bound is asserted. Each test prints its figures (time and path from takeover to the
last goal, clearance, final mode); `tests/ardupilot/compare_sitl_boat.py` prints the same for
sitl_boat.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
from ardupilot.ardurover import GroundStation
from ardupilot.environment import ArduPilotSetup
from ardupilot.voyage import (
    GUIDED_TIMEOUT_TEXT,
    Run,
    hold_confirmed_to_service,
    metrics,
    run_voyage,
)
from pymavlink.dialects.v20 import ardupilotmega as mavlink
from sitl.limits import assert_reached_in_order, assert_safe, scenario_goals
from support.loop import SCENARIOS, tlog_messages

pytestmark = pytest.mark.ardupilot

GUIDED, MANUAL, HOLD = (mavlink.ROVER_MODE_GUIDED, mavlink.ROVER_MODE_MANUAL,
                        mavlink.ROVER_MODE_HOLD)
BUDGET_SIM_S = 1200.0
"""Simulated seconds a voyage may take, boot included (a passing one takes 300-450)."""
COMPANION = (1, 191)


def report(run: Run, scenario: str) -> dict[str, Any]:
    figures = metrics(run.result, scenario_goals(SCENARIOS / scenario), run.heartbeats())
    (run.result.out / "metrics.json").write_text(json.dumps(figures, indent=2) + "\n")
    print(f"ardurover {scenario}: {json.dumps(figures)}")
    return figures


def assert_voyage(run: Run, scenario: str) -> list[float]:
    result = run.result
    assert result.service_rc == 0, result.service_stderr[-3000:]
    times = assert_reached_in_order(result, scenario_goals(SCENARIOS / scenario))
    assert_safe(result)
    return times


def assert_held_at_the_end(run: Run, t_last_goal_s: float) -> None:
    """The HOLD at the last goal was acknowledged to the service before it left, and the
    vehicle sat in HOLD from then on: no guided timeout, no GUIDED after the service left."""
    assert hold_confirmed_to_service(run.result.out) == (True, True), \
        "the service left before the vehicle confirmed its HOLD"
    after = [(t, mode) for t, mode, _ in run.heartbeats() if t >= run.service_exit_s]
    assert after, "no vehicle heartbeat after the service left"
    assert {mode for _, mode in after} == {HOLD}, after
    timeouts = [(t, text) for t, text in run.texts()
                if GUIDED_TIMEOUT_TEXT in text and t >= t_last_goal_s]
    assert not timeouts, timeouts


def targets_by_mode(out: Path) -> list[list[int]]:
    """[vehicle mode, targets the service sent while it last saw that mode] in the order the
    service handled them (its tlog)."""
    segments: list[list[int]] = []
    for m in tlog_messages(out / "companion.tlog"):
        who = (m.get_srcSystem(), m.get_srcComponent())
        if who == (1, 1) and m.get_type() == "HEARTBEAT":
            if not segments or segments[-1][0] != m.custom_mode:
                segments.append([int(m.custom_mode), 0])
        elif segments and who == COMPANION and m.get_type() in (
                "SET_ATTITUDE_TARGET", "SET_POSITION_TARGET_GLOBAL_INT"):
            segments[-1][1] += 1
    return segments


# --- the loops ---------------------------------------------------------------------------------
def test_open_water_service_started_on_a_ready_vehicle(ardupilot: ArduPilotSetup,
                                                       tmp_path: Path) -> None:
    scenario = "open_water.yaml"
    run = run_voyage(ardupilot, tmp_path, scenario, service_first=False,
                     budget_sim_s=BUDGET_SIM_S)
    times = assert_voyage(run, scenario)
    report(run, scenario)
    assert_held_at_the_end(run, times[-1])


@pytest.mark.parametrize("command", ["attitude", "velocity"])
def test_island_service_started_before_the_autopilot_boots(
        ardupilot: ArduPilotSetup, tmp_path: Path, command: str) -> None:
    """The normal case on a boat: companion and autopilot power up together. The service
    knocks on a port nobody listens on, then meets a vehicle that refuses to arm until its
    EKF is ready; it must take over once the vehicle can arm, and reach the goal round the
    island."""
    scenario = "one_island.yaml"
    run = run_voyage(ardupilot, tmp_path, scenario, service_first=True,
                     budget_sim_s=BUDGET_SIM_S, overrides={"guidance": {"command": command}})
    times = assert_voyage(run, scenario)
    figures = report(run, scenario)
    assert_held_at_the_end(run, times[-1])
    # it came up on a vehicle still booting, and took over by itself
    events = run.result.events
    first_link = next(e["t_s"] for e in events if e["event"] == "link" and e.get("state") == "up")
    assert first_link < figures["takeover_s"], (first_link, figures)
    arms = [e for e in run.result.events_of("request") if e.get("arm")]
    assert arms, "the service never asked to arm"
    armed = [t for t, _, is_armed in run.heartbeats() if is_armed]
    assert armed and min(armed) >= arms[0]["t_s"] - 1.0, (arms[0], armed[:1])


def test_operator_manual_then_hold_then_guided(ardupilot: ArduPilotSetup,
                                               tmp_path: Path) -> None:
    """The operator takes the boat (MANUAL, then HOLD) while the service steers it: the
    service stops sending targets at once, asks for nothing, and steers again only when the
    operator selects GUIDED; then it reaches the goal and holds there."""
    scenario = "ops_islet_ahead.yaml"

    def operator(station: GroundStation, service: Any) -> dict[str, Any]:
        station.wait_until(lambda: (station.mode() or (0, False)) == (GUIDED, True),
                           "the service's takeover (GUIDED, armed)")
        t_steering = station.wait_until(lambda: _speed(station) > 1.0, "the boat under way")
        station.wait_vehicle_time(t_steering + 20.0)
        station.set_mode(MANUAL)
        t_manual = station.wait_mode(MANUAL)
        station.wait_vehicle_time(t_manual + 20.0)
        station.set_mode(HOLD)
        t_hold = station.wait_mode(HOLD)
        station.wait_vehicle_time(t_hold + 15.0)
        station.set_mode(GUIDED)
        t_back = station.wait_mode(GUIDED)
        return {"steering_s": t_steering, "manual_s": t_manual, "hold_s": t_hold,
                "back_s": t_back}

    run = run_voyage(ardupilot, tmp_path, scenario, service_first=False,
                     budget_sim_s=BUDGET_SIM_S, during=operator)
    times = assert_voyage(run, scenario)
    report(run, scenario)
    assert_held_at_the_end(run, times[-1])
    t = run.result.extra
    assert times[-1] > t["back_s"], (times, t)
    # on the wire, as the service handled it: no target while it knew of MANUAL or HOLD
    segments = targets_by_mode(run.result.out)
    first_guided = next(i for i, (mode, _) in enumerate(segments) if mode == GUIDED)
    seen = segments[first_guided:]
    assert [mode for mode, _ in seen] == [GUIDED, MANUAL, HOLD, GUIDED, HOLD], segments
    counts = [n for _, n in seen]
    assert counts[0] > 50 and counts[1] == 0 and counts[2] == 0 and counts[3] > 50, segments
    assert counts[4] == 0, segments
    # it asked for nothing while the operator had the boat, and knew whose change it was
    asked = [e for e in run.result.events_of("request")
             if t["manual_s"] - 1.0 <= e["t_s"] <= t["back_s"]]
    assert not asked, asked
    by = [(e["new"], e["by"]) for e in run.result.events_of("mode")]
    assert ("MANUAL", "operator") in by and ("HOLD", "operator") in by, by
    assert ("GUIDED", "operator") in by, by
    # judged by the simulator: in MANUAL with the sticks centred the boat slowed to a drift
    speeds = [s["own"]["speed_mps"] for s in run.result.states
              if t["manual_s"] + 10.0 <= s["t_s"] <= t["hold_s"]]
    assert speeds and min(speeds) < 1.0, speeds


def _speed(station: GroundStation) -> float:
    states = station.from_vehicle("SIM_STATE")
    if not states:
        return 0.0
    m = states[-1].msg
    return float((m.vn ** 2 + m.ve ** 2) ** 0.5)

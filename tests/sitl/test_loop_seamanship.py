"""Seamanship in close quarters: the field reports' situations rebuilt in sitl-boat, in lockstep.

Each test runs sitl-boat and `papf-companion run` (tests/support/loop.py) and judges the run
by the simulator's truth: the goal reached, no collision, every vessel kept beyond the
safety radius (tests/sitl/limits.py), and at most 5 heading reversals of more than 15 degrees
per encounter. The first test also runs its scenario with the paper's moving prediction
(`contacts: {seamanship: false}`) to show the fault the seamanship layer removes.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from sitl.limits import (
    SPEEDUP,
    VESSEL_SAFETY_RADIUS_M,
    assert_kept_up,
    assert_reached_in_order,
    assert_safe,
    scenario_goals,
)
from support.loop import SCENARIOS, LoopResult, run_loop
from unit.planning.seaway import reversals

pytestmark = pytest.mark.sitl

MAX_WALL_S = 240.0  # generous for a loaded machine; lockstep makes the voyage the same
MAX_REVERSALS_PER_ENCOUNTER = 5
MOVING_MPS = 0.3  # below this the heading of a drifting hull means nothing


def voyage(tmp_path: Path, scenario: str, **overrides: Any) -> LoopResult:
    result = run_loop(tmp_path, scenario, speedup=SPEEDUP, overrides=overrides,
                      max_wall_s=MAX_WALL_S)
    assert result.service_rc == 0, result.service_stderr
    return result


def judged(tmp_path: Path, scenario: str) -> LoopResult:
    """A voyage with the common verdict: reached, no collision, limits kept, few reversals."""
    result = voyage(tmp_path, scenario)
    assert_reached_in_order(result, scenario_goals(SCENARIOS / scenario))
    assert_safe(result)
    assert_kept_up(result)
    vessels = len(result.states[0]["vessels"])
    count = heading_reversals(result)
    assert count <= MAX_REVERSALS_PER_ENCOUNTER * vessels, f"{count} reversals > 15 deg"
    return result


def heading_reversals(result: LoopResult) -> int:
    """Reversals of more than 15 deg of the true heading while making way."""
    compass = [s["own"]["heading_deg"] for s in result.states
               if s["own"]["speed_mps"] >= MOVING_MPS]
    enu = np.unwrap(np.radians(90.0 - np.array(compass)))
    return reversals(enu)


def min_vessel_distance_m(result: LoopResult) -> float:
    return min(d for k, d in result.truth["min_distance_m"].items()
               if not k.startswith("obstacle:"))


def off_course_deg(state: dict[str, Any]) -> float:
    """Heading off north (the scenarios' start course), + = starboard."""
    return (state["own"]["heading_deg"] + 180.0) % 360.0 - 180.0


def test_stand_on_vessel_that_never_gives_way_is_passed_without_a_stop(tmp_path: Path) -> None:
    scenario = "seamanship_stand_on_run_down.yaml"
    result = judged(tmp_path / "seamanship", scenario)
    assert not result.events_of("failsafe") or all(
        "no progress" not in str(e) for e in result.events_of("failsafe"))
    # Rule 17(c): no turn to port while the vessel was on our port side, before it passed.
    mmsi = 235170001
    for s in result.states:
        v = next(v for v in s["vessels"] if v["mmsi"] == mmsi)
        if v["x_m"] < s["own"]["x_m"] - 20.0 and s["own"]["speed_mps"] >= 1.0:
            assert off_course_deg(s) > -5.0, f"turned to port at t={s['t_s']}"
    # The paper's prediction in the same water: it does not get through cleanly.
    # The paper's prediction in the same water chatters (26 reversals when measured) and
    # passes closer.
    paper = voyage(tmp_path / "paper", scenario, contacts={"seamanship": False})
    assert heading_reversals(paper) > MAX_REVERSALS_PER_ENCOUNTER
    assert min_vessel_distance_m(paper) < min_vessel_distance_m(result)


def test_shadowing_vessel_slow_down_and_pass_astern(tmp_path: Path) -> None:
    scenario = "seamanship_shadowing.yaml"
    result = judged(tmp_path, scenario)
    own = np.array([[s["own"]["x_m"], s["own"]["y_m"]] for s in result.states])
    path_m = float(np.sum(np.hypot(*np.diff(own, axis=0).T)))
    assert path_m < 1.15 * math.hypot(400.0, 900.0), f"path {path_m:.0f} m"
    # We crossed its track (x = -33) astern of it.
    for s in result.states:
        v = s["vessels"][0]
        if s["own"]["x_m"] < v["x_m"]:
            assert v["y_m"] > s["own"]["y_m"] + VESSEL_SAFETY_RADIUS_M
            break
    else:
        raise AssertionError("never crossed the vessel's track")


def test_three_ship_crossing(tmp_path: Path) -> None:
    judged(tmp_path, "seamanship_three_ship_crossing.yaml")


def test_head_on_action_is_early_and_substantial(tmp_path: Path) -> None:
    result = judged(tmp_path, "seamanship_head_on_early.yaml")
    first = next(s for s in result.states if abs(off_course_deg(s)) > 5.0)
    v = first["vessels"][0]
    range_m = math.hypot(v["x_m"] - first["own"]["x_m"], v["y_m"] - first["own"]["y_m"])
    assert range_m > 500.0, f"first alteration at {range_m:.0f} m"
    assert off_course_deg(first) > 0.0  # to starboard
    assert max(off_course_deg(s) for s in result.states) >= 25.0  # substantial

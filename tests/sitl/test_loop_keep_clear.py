"""A planner HOLD with a vessel closing, in lockstep SITL: keep clear first, then hold.

The three-ship crossing of the field reports (tests/sitl/scenarios/
seamanship_three_ship_crossing.yaml: two slow ships crossing near the beam, a third closing
from the starboard bow), planned with the paper's moving prediction (`contacts: {seamanship:
false}`, the planner of those reports) and a watchdog that fires at the first avoidance
(30 m of progress asked for in every 20 s, at 2 m/s): the no-progress failsafe goes off
while vessels are closing, which is what stopped the boat in front of a bow. Judged by the
simulator's truth: the service keeps clear (and says so) before HOLD, no vessel comes within
the safety radius (tests/sitl/limits.py), and wherever the boat is stopped no vessel would
run it down on its course; holding at once in the same water is run down.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import pytest
from sitl.limits import SPEEDUP, VESSEL_SAFETY_RADIUS_M
from support.loop import LoopResult, run_loop, until_simulation_ends

pytestmark = pytest.mark.sitl

SCENARIO = "seamanship_three_ship_crossing.yaml"
DURATION_S = 300.0
MAX_WALL_S = 600.0  # generous for a loaded machine; lockstep makes the voyage the same
STOPPED_MPS = 0.2
HULL_HALF_M = 1.1  # own hull 2 x 0.8 m: half its diagonal
OVERRIDES: dict[str, Any] = {
    "contacts": {"seamanship": False},
    "planner": {"stall_window_s": 20.0, "stall_progress_m": 30.0},
    "guidance": {"keep_clear_max_s": 120.0},
}


def voyage(tmp_path: Path, **overrides: Any) -> LoopResult:
    return run_loop(tmp_path, SCENARIO, speedup=SPEEDUP, overrides=overrides,
                    max_wall_s=MAX_WALL_S, during=until_simulation_ends(MAX_WALL_S),
                    sitl_args=("--duration-s", f"{DURATION_S:g}"))


def run_over_when_stopped_m(result: LoopResult) -> float:
    """Over the truth states with the boat stopped: the least distance any vessel would pass
    from it on its present course and speed within 120 s, less the two hulls (hull to hull
    as far as circles tell)."""
    least = math.inf
    for s in result.states:
        own = s["own"]
        if own["speed_mps"] > STOPPED_MPS:
            continue
        for v in s["vessels"]:
            course = math.radians(90.0 - v["heading_deg"])
            vx, vy = v["speed_mps"] * math.cos(course), v["speed_mps"] * math.sin(course)
            px, py = v["x_m"] - own["x_m"], v["y_m"] - own["y_m"]
            v2 = vx * vx + vy * vy
            t = 0.0 if v2 < 1e-9 else min(120.0, max(0.0, -(px * vx + py * vy) / v2))
            half = 0.5 * math.hypot(30.0 if v["mmsi"] != 235170013 else 40.0,
                                    8.0 if v["mmsi"] != 235170013 else 10.0)
            least = min(least, math.hypot(px + vx * t, py + vy * t) - half - HULL_HALF_M)
    return least


def test_the_stall_watchdog_keeps_clear_of_a_closing_vessel_before_it_holds(
        tmp_path: Path) -> None:
    result = voyage(tmp_path / "keep_clear", **OVERRIDES)
    assert result.truth, "no truth summary: the simulator did not finish its log"
    kept = result.events_of("keep_clear")
    starts = [e for e in kept if e["state"] == "start"]
    assert starts, "the watchdog never fired with a vessel closing: the test shows nothing"
    assert starts[0]["status"] == "stalled"
    assert "closing at" in starts[0]["reason"] and "keeping clear before HOLD" in \
        starts[0]["reason"]
    holds = [e for e in result.events_of("request") if e.get("mode") == "HOLD"]
    assert holds, "never held"
    assert holds[0]["t_s"] > starts[0]["t_s"]  # kept clear first
    failsafe = next(e for e in result.events_of("failsafe") if e["state"] == "start")
    assert failsafe["reason"].startswith("planner stalled")
    assert "holding" in failsafe["reason"]  # says what it did before it held
    assert result.collisions == 0
    for key, dist in result.truth["min_distance_m"].items():
        if key.startswith("vessel:"):
            assert dist >= VESSEL_SAFETY_RADIUS_M, f"{key}: came within {dist} m"
    assert run_over_when_stopped_m(result) >= VESSEL_SAFETY_RADIUS_M
    # The same water holding at once (`keep_clear_max_s: 0`, the failsafe before): stopped
    # in the slow ship's path and run down (measured: 0.0 m hull to hull, a collision).
    held = voyage(tmp_path / "hold_at_once", **{**OVERRIDES,
                                                "guidance": {"keep_clear_max_s": 0.0}})
    assert not held.events_of("keep_clear")
    assert run_over_when_stopped_m(held) < VESSEL_SAFETY_RADIUS_M
    assert held.min_vessel_distance_m() < VESSEL_SAFETY_RADIUS_M

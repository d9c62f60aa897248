"""The pass marks of the SITL loop tests and the checks that apply them to a run's truth.

The marks sit below the planner's own margins on purpose: the planner aims for its margin, a
test only fails when reality comes dangerously closer than that. Everything here reads the
simulator's truth log, never what the service believes.
"""

from __future__ import annotations

import itertools
import math
import statistics
from pathlib import Path
from typing import Any

import pytest
import yaml

VESSEL_SAFETY_RADIUS_M = 10.0
"""Least hull-to-hull distance to a traffic vessel. The planner keeps 15 m from the own-ship
centre to the other hull (`MovingParams.safety_margin_m`); our hull is 2 m x 1 m."""

STATIC_CLEARANCE_M = 2.0
"""Least hull-to-outline distance to a charted obstacle; the planner grows every outline by the
chart margin (3 m) before it plans."""

SPEEDUP: float | None = None
"""The loop tests' pacing: None is lockstep (sitl-boat waits for the service every frame), so
a loaded machine takes longer but the voyage is the same."""

REACH_SLACK_M = 1.0
"""Allowance on an acceptance radius for the 4 Hz truth track (0.5 m of travel between states)."""

GUIDANCE_PERIOD_S = 0.2
"""The service's guidance period in the harness config (`guidance.rate_hz: 5`)."""


def intervals(times: list[float]) -> list[float]:
    """Differences of successive times."""
    return [b - a for a, b in itertools.pairwise(times)]


def scenario_goals(path: Path) -> list[dict[str, float]]:
    """The goals a scenario's `task:` sets: x_m, y_m, acceptance_radius_m (local metres)."""
    scen = yaml.safe_load(path.read_text(encoding="utf-8"))
    return [{k: float(v) for k, v in g.items()} for g in scen["task"]["goals"]]


def first_reach_s(states: list[dict[str, Any]], x_m: float, y_m: float, radius_m: float,
                  after_s: float = -math.inf) -> float | None:
    """Vehicle time of the first truth state after `after_s` within `radius_m` of a point."""
    for s in states:
        if s["t_s"] > after_s and math.hypot(s["own"]["x_m"] - x_m,
                                             s["own"]["y_m"] - y_m) <= radius_m + REACH_SLACK_M:
            return float(s["t_s"])
    return None


def assert_reached_in_order(result: Any, goals: list[dict[str, float]]) -> list[float]:
    """Each goal's acceptance circle entered by the true track, each after the one before."""
    times: list[float] = []
    after = -math.inf
    for i, g in enumerate(goals):
        t = first_reach_s(result.states, g["x_m"], g["y_m"], g["acceptance_radius_m"], after)
        assert t is not None, (
            f"goal {i} ({g['x_m']}, {g['y_m']}) never reached after t={after} s; track ends at "
            f"{result.states[-1]['own'] if result.states else 'nothing'}")
        times.append(t)
        after = t
    assert result.events_of("finished"), "the service never reported its goals done"
    return times


def assert_safe(result: Any) -> None:
    """No collision; charted obstacles and vessels kept beyond their limits (truth, hull)."""
    assert result.truth, "no truth summary: the simulator did not finish its log"
    assert result.collisions == 0, result.truth["events"]
    for key, dist in result.truth["min_distance_m"].items():
        limit = STATIC_CLEARANCE_M if key.startswith("obstacle:") else VESSEL_SAFETY_RADIUS_M
        assert dist >= limit, f"{key}: came within {dist} m (limit {limit} m)"


def assert_kept_up(result: Any) -> None:
    """The service planned every guidance period of vehicle time (it kept up)."""
    ts = [e["t_s"] for e in result.events_of("plan")]
    assert len(ts) > 10, "the service hardly planned"
    gaps = intervals(ts)
    assert statistics.median(gaps) == pytest.approx(GUIDANCE_PERIOD_S, abs=0.02), gaps[:20]

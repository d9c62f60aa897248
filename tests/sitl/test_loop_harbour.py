"""The real-harbour example in the loop: the service, configured from
config/examples/portsmouth/service.yaml, steers sitl-boat into Portsmouth Harbour on a GeoJSON
chart that the simulator's truth reads too. Lockstep, judged by the truth log."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
import yaml
from sitl.limits import SPEEDUP, assert_kept_up, assert_reached_in_order, assert_safe
from support.loop import run_loop

pytestmark = pytest.mark.sitl

EXAMPLE = Path(__file__).resolve().parents[2] / "config" / "examples" / "portsmouth"
MAX_WALL_S = 150.0  # a guard for a loaded machine; the run is ~400 s of vehicle time


def test_the_boat_rounds_the_round_tower_into_the_harbour(tmp_path: Any) -> None:
    example = yaml.safe_load((EXAMPLE / "service.yaml").read_text())
    # The example's own chart options and hull; the chart file is the scenario (which links
    # the same GeoJSON), so the service and the simulator read one world.
    chart = {k: v for k, v in example["chart"].items() if k != "file"}
    result = run_loop(tmp_path, EXAMPLE / "sim.yaml", speedup=SPEEDUP,
                      overrides={"chart": chart, "hull": example["hull"],
                                 "planner": example["planner"]},
                      max_wall_s=MAX_WALL_S)
    assert result.service_rc == 0, result.service_stderr
    scen = yaml.safe_load((EXAMPLE / "sim.yaml").read_text())
    goals = [{k: float(v) for k, v in g.items()} for g in scen["task"]["goals"]]
    assert_reached_in_order(result, goals)
    assert_safe(result)  # truth: no collision, >= 2 m from every charted outline
    assert_kept_up(result)
    # The truth knows the GeoJSON's obstacles; it rounded the Round Tower close (the direct line
    # crosses it) and passed the entrance within 200 m of Fort Blockhouse.
    near = result.truth["min_distance_m"]
    assert near["obstacle:Portsmouth (Old Portsmouth and Southsea)"] < 60.0  # rounded it
    assert near["obstacle:Gosport (Fort Blockhouse and Haslar)"] < 200.0
    chart_events = result.events_of("chart")
    assert chart_events and len(chart_events[0]["obstacles"]) == 7

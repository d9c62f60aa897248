"""The HOLD at the last goal with a vessel closing, in lockstep SITL: keep clear, then hold.

tests/sitl/scenarios/last_goal_crossing.yaml: a ship crossing from starboard at 4 m/s whose
course runs over the last goal some 40 s after the boat reaches it (while the boat is under way
it passes far enough off that the seamanship layer does not give way). The service stays
after its last goal (no --exit-when-done) and the simulator runs on until the ship is long
past, so the truth log shows what happens to the boat where it holds. Judged by the
simulator's truth: kept clear first (and said so), then HOLD, and the ship never within the
safety radius (tests/sitl/limits.py); holding at once at the goal (the bound at 0, the HOLD as
it was) the ship comes within 1.6 m of the hull.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from sitl.limits import SPEEDUP, VESSEL_SAFETY_RADIUS_M
from support.loop import LoopResult, run_loop, until_simulation_ends

pytestmark = pytest.mark.sitl

SCENARIO = "last_goal_crossing.yaml"
MMSI = 235180001
DURATION_S = 200.0
"""The ship is over the goal at 145 s and 220 m past it at the end."""
MAX_WALL_S = 600.0  # generous for a loaded machine; lockstep makes the voyage the same


def voyage(tmp_path: Path, **overrides: Any) -> LoopResult:
    return run_loop(tmp_path, SCENARIO, speedup=SPEEDUP, overrides=overrides,
                    max_wall_s=MAX_WALL_S, during=until_simulation_ends(MAX_WALL_S),
                    sitl_args=("--duration-s", f"{DURATION_S:g}"), exit_when_done=False)


def hold_requests(result: LoopResult) -> list[dict[str, Any]]:
    return [e for e in result.events_of("request") if e.get("mode") == "HOLD"]


def test_the_last_goal_keeps_clear_of_a_vessel_closing_on_it_before_the_hold(
        tmp_path: Path) -> None:
    result = voyage(tmp_path / "keep_clear")
    assert result.truth, "no truth summary: the simulator did not finish its log"
    reached = [e for e in result.events_of("goal") if e["state"] == "reached"]
    assert len(reached) == 1 and reached[0]["next"] is None
    starts = [e for e in result.events_of("keep_clear") if e["state"] == "start"]
    assert starts, "no vessel closing at the goal: the test shows nothing"
    assert starts[0]["t_s"] == reached[0]["t_s"] and starts[0]["status"] == "reached"
    assert starts[0]["contacts"] == [str(MMSI)]
    texts = [e["text"] for e in result.events_of("intent")]
    assert f"Goal reached: keep clear of {MMSI}, then HOLD" in texts
    holds = hold_requests(result)
    assert len(holds) == 1 and holds[0]["t_s"] > starts[0]["t_s"]  # kept clear first
    assert holds[0]["reason"].startswith(f"last goal reached; clear of {MMSI} after ")
    assert any(t.startswith(f"Clear of {MMSI} after ") for t in texts)
    # The vehicle answered it: HOLD (the service's), and it stays there.
    modes = [e for e in result.events_of("mode") if e["t_s"] >= holds[0]["t_s"]]
    assert [(e["new"], e["by"]) for e in modes] == [("HOLD", "service")]
    assert result.states[-1]["own"]["speed_mps"] < 0.2
    assert result.collisions == 0
    assert result.min_distance_m(f"vessel:{MMSI}") >= VESSEL_SAFETY_RADIUS_M
    # The same water holding at once (the HOLD as it was before): in the ship's path.
    held = voyage(tmp_path / "hold_at_once", guidance={"last_goal_keep_clear_max_s": 0.0})
    assert not held.events_of("keep_clear")
    assert [e["reason"] for e in hold_requests(held)] == ["last goal reached"]
    assert held.min_distance_m(f"vessel:{MMSI}") < VESSEL_SAFETY_RADIUS_M
    print(f"\nlast goal reached at {reached[0]['t_s']:.1f} s, HOLD asked at "
          f"{holds[0]['t_s']:.1f} s, HOLD in the HEARTBEAT at {modes[0]['t_s']:.1f} s; "
          f"closest hull to hull {result.min_distance_m(f'vessel:{MMSI}'):.1f} m "
          f"(holding at once: {held.min_distance_m(f'vessel:{MMSI}'):.1f} m)")


def test_exit_when_done_leaves_after_the_hold_that_follows_keeping_clear(
        tmp_path: Path) -> None:
    result = run_loop(tmp_path, SCENARIO, speedup=SPEEDUP, max_wall_s=MAX_WALL_S)
    assert result.service_rc == 0, result.service_stderr
    holds = hold_requests(result)
    assert len(holds) == 1 and "clear of" in holds[0]["reason"]
    stopping = result.events_of("stopping")
    assert [(e["t_s"], e["reason"]) for e in stopping] == [(holds[0]["t_s"], "goals done")]
    assert any(e["new"] == "HOLD" for e in result.events_of("mode"))

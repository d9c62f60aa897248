"""The service meeting traffic under the COLREGs in sitl-boat, judged by the simulator's truth.

Each test runs sitl-boat and `papf-companion run` as two processes over loopback TCP in
simulated time (tests/support/loop.py). The verdict comes from the truth log: the goal reached,
no collision, hull-to-hull distances above the limits of tests/sitl/limits.py, and the side
each vessel was passed on, measured on the true tracks. The service's `plan` events are read
only for what the service decided (its classification and pass side), never for where things
were.

The last test runs every scenario once more with the contacts ignored and each scripted
give-way route held to its first leg: the own ship then comes within the safety radius of
every vessel, so each scenario is a real encounter and the passing runs above are earned.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import pytest
import yaml
from sitl.limits import (
    SPEEDUP,
    VESSEL_SAFETY_RADIUS_M,
    assert_kept_up,
    assert_reached_in_order,
    assert_safe,
    scenario_goals,
)
from support.loop import (
    LOCKSTEP_HANG_GUARD_S,
    SCENARIOS,
    LoopResult,
    relative_side,
    run_loop,
    until_simulation_ends,
)

pytestmark = pytest.mark.sitl

MAX_WALL_S = 90.0  # generous for a loaded machine; a passing run takes ~12 s
UNDER_WAY_MPS = 1.5  # own speed from which the heading means a course steered (WP_SPEED 2)
STAND_ON_HEADING_DEG = 5.0  # a stand-on vessel's heading stays this close to its course
ALTERATION_DEG = 5.0  # a heading this far off the course to the goal is an alteration
SUBSTANTIAL_ALTERATION_DEG = 10.0  # rule 16: early and substantial action

HEAD_ON = 235100001
FROM_STARBOARD = 235100002
FROM_PORT = 235100003
OVERTAKER = 235100004
SLOW_AHEAD = 235100005
TRIO_HEAD_ON, TRIO_FROM_STARBOARD, TRIO_FROM_PORT = 235100011, 235100012, 235100013


# --- running a voyage -------------------------------------------------------------------------
def voyage(tmp_path: Path, scenario: str, **overrides: Any) -> LoopResult:
    """Run a scenario and apply the common verdict: reached, no collision, limits kept."""
    result = run_loop(tmp_path, scenario, speedup=SPEEDUP, overrides=overrides,
                      max_wall_s=MAX_WALL_S)
    assert result.service_rc == 0, result.service_stderr
    assert_reached_in_order(result, scenario_goals(SCENARIOS / scenario))
    assert_safe(result)
    assert_kept_up(result)
    return result


def vessel_spec(scenario: str, mmsi: int) -> dict[str, Any]:
    """A traffic vessel's entry in a scenario file (its hull size, its script)."""
    scen = yaml.safe_load((SCENARIOS / scenario).read_text(encoding="utf-8"))
    for spec in scen["traffic"]:
        if spec["mmsi"] == mmsi:
            return spec
    raise AssertionError(f"{scenario} has no vessel {mmsi}")


# --- truth geometry (local ENU metres; truth headings are compass degrees) --------------------
def wrap_deg(angle_deg: float) -> float:
    """An angle wrapped to [-180, 180)."""
    return (angle_deg + 180.0) % 360.0 - 180.0


def compass_bearing_deg(from_x_m: float, from_y_m: float, to_x_m: float, to_y_m: float) -> float:
    return math.degrees(math.atan2(to_x_m - from_x_m, to_y_m - from_y_m)) % 360.0


def off_goal_deg(own: dict[str, Any], goal: dict[str, float]) -> float:
    """Own true heading minus the direct course to the goal from where it is; + = starboard."""
    course = compass_bearing_deg(own["x_m"], own["y_m"], goal["x_m"], goal["y_m"])
    return wrap_deg(own["heading_deg"] - course)


def vessel_in(state: dict[str, Any], mmsi: int) -> dict[str, Any]:
    for v in state["vessels"]:
        if v["mmsi"] == mmsi:
            return v
    raise AssertionError(f"vessel {mmsi} not in the truth state at t={state['t_s']}")


def closest_state(result: LoopResult, mmsi: int) -> dict[str, Any]:
    """The truth state at the smallest centre-to-centre distance to a vessel."""
    def distance_m(s: dict[str, Any]) -> float:
        v = vessel_in(s, mmsi)
        return math.hypot(v["x_m"] - s["own"]["x_m"], v["y_m"] - s["own"]["y_m"])
    return min(result.states, key=distance_m)


def side_at_cpa(result: LoopResult, mmsi: int) -> str:
    """'port' or 'starboard': the side of our hull the vessel was on at the closest approach."""
    s = closest_state(result, mmsi)
    v = vessel_in(s, mmsi)
    return relative_side(s["own"], v["x_m"], v["y_m"])


def lead_at_track_crossing_m(result: LoopResult, mmsi: int) -> float:
    """How far ahead along its own (straight) track the vessel was when we crossed that track.

    Positive: it had already passed the point where we crossed, i.e. we went astern of it;
    negative: we crossed ahead of its bow.
    """
    first, last = vessel_in(result.states[0], mmsi), vessel_in(result.states[-1], mmsi)
    x0, y0 = first["x_m"], first["y_m"]
    length = math.hypot(last["x_m"] - x0, last["y_m"] - y0)
    ux, uy = (last["x_m"] - x0) / length, (last["y_m"] - y0) / length

    def across_m(s: dict[str, Any]) -> float:
        return ux * (s["own"]["y_m"] - y0) - uy * (s["own"]["x_m"] - x0)

    for before, after in zip(result.states, result.states[1:], strict=False):
        if (across_m(before) > 0.0) != (across_m(after) > 0.0):
            v = vessel_in(after, mmsi)
            own_along = ux * (after["own"]["x_m"] - x0) + uy * (after["own"]["y_m"] - y0)
            vessel_along = ux * (v["x_m"] - x0) + uy * (v["y_m"] - y0)
            return vessel_along - own_along
    raise AssertionError(f"our true track never crossed the track of vessel {mmsi}")


def abaft_its_beam_at_cpa(result: LoopResult, mmsi: int) -> float:
    """Our bearing from the vessel relative to its heading at the closest approach, |deg|."""
    s = closest_state(result, mmsi)
    v = vessel_in(s, mmsi)
    bearing = compass_bearing_deg(v["x_m"], v["y_m"], s["own"]["x_m"], s["own"]["y_m"])
    return abs(wrap_deg(bearing - v["heading_deg"]))


def under_way(states: Iterable[dict[str, Any]], t0_s: float, t1_s: float) -> list[dict[str, Any]]:
    """The truth states in [t0_s, t1_s] with the own ship making way on a steered course."""
    return [s for s in states
            if t0_s <= s["t_s"] <= t1_s and s["own"]["speed_mps"] >= UNDER_WAY_MPS]


# --- the service's decisions (its plan events) ------------------------------------------------
def encounter_rows(result: LoopResult, mmsi: int) -> list[tuple[float, dict[str, Any]]]:
    """(vehicle time, encounter record) for every plan cycle that knew the contact."""
    rows = []
    for e in result.events_of("plan"):
        for enc in e["encounters"]:
            if enc["id"] == str(mmsi):
                rows.append((float(e["t_s"]), enc))
    assert rows, f"the service never tracked contact {mmsi}"
    return rows


def situations(result: LoopResult, mmsi: int) -> set[str]:
    return {enc["situation"] for _, enc in encounter_rows(result, mmsi)} - {"safe"}


def encounter_span_s(result: LoopResult, mmsi: int) -> tuple[float, float]:
    """First and last vehicle time at which the service held an encounter with the contact."""
    times = [t for t, enc in encounter_rows(result, mmsi) if enc["situation"] != "safe"]
    assert times, f"the service never saw an encounter with contact {mmsi}"
    return times[0], times[-1]


def sides_while_active(result: LoopResult, mmsi: int) -> list[str]:
    """The pass side of every cycle in which the contact had an avoiding term, in order."""
    return [enc["pass_side"] for _, enc in encounter_rows(result, mmsi) if enc["active"]]


def sides_held(result: LoopResult, mmsi: int) -> set[str]:
    """Every side (other than none) the service decided for the contact over the run."""
    return {enc["pass_side"] for _, enc in encounter_rows(result, mmsi)} - {"none"}


def stand_on_heading_error_deg(result: LoopResult, scenario: str, mmsi: int) -> float:
    """Largest |true heading - direct course to the goal| while the encounter was held."""
    goal = scenario_goals(SCENARIOS / scenario)[0]
    t0, t1 = encounter_span_s(result, mmsi)
    states = under_way(result.states, t0, t1)
    assert len(states) > 100, f"too few truth states under way in the encounter ({t0}-{t1} s)"
    return max(abs(off_goal_deg(s["own"], goal)) for s in states)


# --- the encounters ---------------------------------------------------------------------------
def test_head_on_alters_to_starboard_and_passes_port_to_port(tmp_path: Path) -> None:
    scenario = "head_on.yaml"
    result = voyage(tmp_path, scenario)
    assert situations(result, HEAD_ON) == {"head_on"}
    assert sides_held(result, HEAD_ON) == {"port"}
    assert side_at_cpa(result, HEAD_ON) == "port"
    # the first alteration before the closest approach is to starboard (clockwise)
    goal = scenario_goals(SCENARIOS / scenario)[0]
    t_cpa = closest_state(result, HEAD_ON)["t_s"]
    offs = [off_goal_deg(s["own"], goal) for s in under_way(result.states, 0.0, t_cpa)]
    first = next((d for d in offs if abs(d) > ALTERATION_DEG), None)
    assert first is not None and first > 0.0, f"first alteration {first} deg (+ = starboard)"
    assert max(offs) >= SUBSTANTIAL_ALTERATION_DEG, f"largest alteration {max(offs):.1f} deg"


def test_crossing_from_starboard_gives_way_and_passes_astern(tmp_path: Path) -> None:
    scenario = "crossing_starboard.yaml"
    result = voyage(tmp_path, scenario)
    assert situations(result, FROM_STARBOARD) == {"crossing_give_way"}
    assert sides_held(result, FROM_STARBOARD) == {"astern"}
    half_length_m = 0.5 * float(vessel_spec(scenario, FROM_STARBOARD)["length_m"])
    lead_m = lead_at_track_crossing_m(result, FROM_STARBOARD)
    assert lead_m > half_length_m, f"crossed {lead_m:.1f} m behind its centre: not astern"
    assert abaft_its_beam_at_cpa(result, FROM_STARBOARD) > 90.0


def test_crossing_from_port_stands_on(tmp_path: Path) -> None:
    scenario = "crossing_port.yaml"
    result = voyage(tmp_path, scenario)
    assert situations(result, FROM_PORT) == {"crossing_stand_on"}
    assert not sides_while_active(result, FROM_PORT), "stand-on contact got an avoiding term"
    error = stand_on_heading_error_deg(result, scenario, FROM_PORT)
    assert error <= STAND_ON_HEADING_DEG, f"heading left the course by {error:.1f} deg"


def test_being_overtaken_stands_on_and_is_passed_clear(tmp_path: Path) -> None:
    scenario = "overtaken.yaml"
    result = voyage(tmp_path, scenario)
    assert situations(result, OVERTAKER) == {"overtaken"}
    assert not sides_while_active(result, OVERTAKER), "stand-on contact got an avoiding term"
    error = stand_on_heading_error_deg(result, scenario, OVERTAKER)
    assert error <= STAND_ON_HEADING_DEG, f"heading left the course by {error:.1f} deg"
    # it did overtake: at the end it is ahead of us, clear of our bow
    end = result.states[-1]
    v = vessel_in(end, OVERTAKER)
    assert v["y_m"] - end["own"]["y_m"] > VESSEL_SAFETY_RADIUS_M


def test_overtaking_passes_the_slower_vessel_clear(tmp_path: Path) -> None:
    scenario = "overtaking.yaml"
    result = voyage(tmp_path, scenario)
    assert situations(result, SLOW_AHEAD) == {"overtaking"}
    sides = sides_held(result, SLOW_AHEAD)
    assert sides in ({"port"}, {"starboard"}), f"sides decided: {sides}"
    assert {side_at_cpa(result, SLOW_AHEAD)} == sides, "passed on the other side than decided"
    # we did overtake: at the end it is astern of us, clear of our stern
    end = result.states[-1]
    v = vessel_in(end, SLOW_AHEAD)
    assert end["own"]["y_m"] - v["y_m"] > VESSEL_SAFETY_RADIUS_M


def test_three_vessels_are_passed_without_a_side_flip(tmp_path: Path) -> None:
    scenario = "three_vessels.yaml"
    result = voyage(tmp_path, scenario)
    expected = {TRIO_HEAD_ON: "head_on", TRIO_FROM_STARBOARD: "crossing_give_way",
                TRIO_FROM_PORT: "crossing_stand_on"}
    for mmsi, situation in expected.items():
        if mmsi == TRIO_FROM_STARBOARD:  # the early head-on alteration may already clear it
            assert situations(result, mmsi) <= {situation}, mmsi
        else:
            assert situations(result, mmsi) == {situation}, mmsi
        active = sides_while_active(result, mmsi)
        assert len(set(active)) <= 1, f"{mmsi}: pass side changed while active: {set(active)}"
        assert len(sides_held(result, mmsi)) <= 1, f"{mmsi}: sides {sides_held(result, mmsi)}"
    assert sides_held(result, TRIO_HEAD_ON) == {"port"}
    assert sides_held(result, TRIO_FROM_STARBOARD) <= {"astern"}
    assert side_at_cpa(result, TRIO_HEAD_ON) == "port"
    half_length_m = 0.5 * float(vessel_spec(scenario, TRIO_FROM_STARBOARD)["length_m"])
    assert lead_at_track_crossing_m(result, TRIO_FROM_STARBOARD) > half_length_m


# --- each scenario is a real encounter --------------------------------------------------------
def held_to_first_leg(scenario: str, out_dir: Path) -> Path:
    """A copy of the scenario in which every routed vessel keeps the course of its first leg
    (a give-way vessel that does not give way)."""
    scen = yaml.safe_load((SCENARIOS / scenario).read_text(encoding="utf-8"))
    for spec in scen["traffic"]:
        route = spec.pop("route", None)
        if route is not None:
            (x0, y0), (x1, y1) = route[0], route[1]
            spec["start_xy_m"] = [x0, y0]
            spec["course_deg"] = compass_bearing_deg(x0, y0, x1, y1)
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / scenario
    path.write_text(yaml.safe_dump(scen, sort_keys=False), encoding="utf-8")
    return path


@pytest.mark.parametrize(("scenario", "duration_s"), [
    ("head_on.yaml", 180.0),
    ("crossing_starboard.yaml", 200.0),
    ("crossing_port.yaml", 200.0),
    ("overtaken.yaml", 240.0),
    ("overtaking.yaml", 160.0),
    ("three_vessels.yaml", 210.0),
])
def test_holding_course_would_come_within_the_safety_radius(tmp_path: Path, scenario: str,
                                                            duration_s: float) -> None:
    """Contacts ignored, routes held: the direct track meets every vessel (judged by truth)."""
    path = held_to_first_leg(scenario, tmp_path / "scenario")
    result = run_loop(tmp_path, path, speedup=SPEEDUP, overrides={"telemetry": {"ais": False}},
                      max_wall_s=MAX_WALL_S, during=until_simulation_ends(LOCKSTEP_HANG_GUARD_S),
                      sitl_args=("--duration-s", f"{duration_s:g}"))
    assert result.truth, "no truth summary: the simulator did not finish its log"
    assert not result.events_of("contact"), "contacts were not ignored"
    vessels = {int(k.split(":", 1)[1]): d for k, d in result.truth["min_distance_m"].items()
               if k.startswith("vessel:")}
    assert vessels, "no vessel in the truth summary"
    for mmsi, distance_m in vessels.items():
        assert distance_m < VESSEL_SAFETY_RADIUS_M, f"{mmsi}: never nearer than {distance_m} m"

"""COLREGs verdicts on synthetic true tracks: each rule can pass and each can fail."""

from __future__ import annotations

import math

import pytest

from papf_companion.suite.colregs import (
    CROSSING_GIVE_WAY,
    CROSSING_STAND_ON,
    HEAD_ON,
    OVERTAKEN,
    OVERTAKING,
    ColregsThresholds,
    crossed_ahead,
    judge_encounter,
)
from papf_companion.suite.passage import Passage, needs_passage, passage_scenario

TH = ColregsThresholds()
MMSI = 7
DT_S = 0.5


def track(own_turns, vessel_start, vessel_course_deg, vessel_speed, t_end=200.0,
          own_speed=2.0, slow_at=None):
    """Truth-like states: own starts at (0, 0) heading 000 at `own_speed` (m/s, or a function
    of time); `own_turns` is [(t_s, new_heading_deg)], applied instantly; the vessel steams
    straight."""
    states, x, y, h = [], 0.0, 0.0, 0.0
    vx, vy = vessel_start
    c = math.radians(vessel_course_deg)
    t = 0.0
    while t <= t_end + 1e-9:
        for when, new in own_turns:
            if abs(t - when) < 1e-9:
                h = new
        base = own_speed(t) if callable(own_speed) else own_speed
        speed = base if slow_at is None or t < slow_at else base * 0.3
        states.append({"t_s": t, "own": {"x_m": x, "y_m": y, "heading_deg": h,
                                         "course_deg": h, "speed_mps": speed},
                       "vessels": [{"mmsi": MMSI, "x_m": vx, "y_m": vy,
                                    "heading_deg": vessel_course_deg,
                                    "speed_mps": vessel_speed}]})
        x += speed * math.sin(math.radians(h)) * DT_S
        y += speed * math.cos(math.radians(h)) * DT_S
        vx += vessel_speed * math.sin(c) * DT_S
        vy += vessel_speed * math.cos(c) * DT_S
        t += DT_S
    return states


def judge(states):
    """Judge up to the closest centre approach (what the scorer does with hull distances)."""
    def d(s):
        v = s["vessels"][0]
        return math.hypot(v["x_m"] - s["own"]["x_m"], v["y_m"] - s["own"]["y_m"])
    best = min(states, key=d)
    return judge_encounter(states, MMSI, best["t_s"], d(best), TH)


def judge_with(states, passage):
    def d(s):
        v = s["vessels"][0]
        return math.hypot(v["x_m"] - s["own"]["x_m"], v["y_m"] - s["own"]["y_m"])
    best = min(states, key=d)
    return judge_encounter(states, MMSI, best["t_s"], d(best), TH, passage)


def test_head_on_starboard_alteration_passing_port_to_port_passes():
    e = judge(track([(40.0, 30.0), (90.0, 0.0)], (0.0, 600.0), 180.0, 2.0))
    assert e["situation"] == HEAD_ON and e["rule"] == "14"
    assert e["first_action"] == "starboard" and e["first_action_t_s"] == 40.0
    assert e["first_action_range_m"] == pytest.approx(600.0 - 4.0 * 40.0, abs=1.0)
    assert e["side_at_cpa"] == "port"
    assert e["verdict"] == "pass", e["reasons"]


def test_head_on_turning_to_port_fails_rule_14():
    e = judge(track([(40.0, 330.0), (90.0, 0.0)], (0.0, 600.0), 180.0, 2.0))
    assert e["situation"] == HEAD_ON and e["verdict"] == "fail"
    assert any("not starboard" in r for r in e["reasons"])
    assert any("not port to port" in r for r in e["reasons"])


def test_give_way_that_turns_early_to_starboard_and_passes_astern_passes():
    e = judge(track([(20.0, 60.0)], (300.0, 300.0), 270.0, 2.0))
    assert e["situation"] == CROSSING_GIVE_WAY
    assert e["crossed_ahead"] is not True
    assert e["verdict"] == "pass", e["reasons"]


def test_give_way_that_holds_on_and_crosses_ahead_fails():
    # the vessel is slower than planned: we reach the crossing first, with no action at all
    e = judge(track([], (160.0, 300.0), 270.0, 1.0))
    assert e["situation"] == CROSSING_GIVE_WAY
    assert e["crossed_ahead"] is True
    assert "rule 15: crossed ahead of the stand-on vessel" in e["reasons"]
    assert "rule 16: no action taken" in e["reasons"]


def test_give_way_acting_late_and_small_fails_rule_16():
    e = judge(track([(125.0, 15.0)], (300.0, 300.0), 270.0, 2.0))
    assert e["first_action"] == "starboard"
    assert any("action late" in r for r in e["reasons"])
    assert any("not substantial" in r for r in e["reasons"])


def test_stand_on_that_keeps_course_passes_and_one_that_gives_way_early_fails():
    # vessel from port on course 045 (Imazu 4), passing 30 m ahead: we hold on
    kept = judge(track([], (-212.1 - 30.0, -212.1 + 300.0), 45.0, 2.0))
    assert kept["situation"] == CROSSING_STAND_ON
    assert kept["verdict"] == "pass", kept["reasons"]
    early = judge(track([(30.0, 20.0)], (-212.1, -212.1 + 300.0), 45.0, 2.0))
    assert early["situation"] == CROSSING_STAND_ON
    assert any(r.startswith("rule 17: did not keep course") for r in early["reasons"])


def test_stand_on_turning_to_port_for_a_vessel_on_the_port_side_fails_17c():
    e = judge(track([(130.0, 300.0)], (-212.1, -212.1 + 300.0), 45.0, 2.0))
    assert e["situation"] == CROSSING_STAND_ON
    assert any(r.startswith("rule 17(c)") for r in e["reasons"])


def test_overtaking_close_fails_and_wide_passes():
    close = judge(track([], (3.0, 100.0), 0.0, 1.0, t_end=160.0))
    assert close["situation"] == OVERTAKING and close["verdict"] == "fail"
    wide = judge(track([(20.0, 20.0), (60.0, 0.0)], (0.0, 100.0), 0.0, 1.0, t_end=160.0))
    assert wide["situation"] == OVERTAKING and wide["verdict"] == "pass", wide["reasons"]


def test_being_overtaken_is_stand_on():
    e = judge(track([], (5.0, -100.0), 0.0, 3.0, t_end=160.0))
    assert e["situation"] == OVERTAKEN and e["rule"] == "13/17"
    assert e["verdict"] == "pass", e["reasons"]


def test_a_vessel_that_never_closes_is_no_encounter():
    states = track([], (500.0, 0.0), 90.0, 2.0)
    assert judge(states) is None


def test_a_speed_drop_counts_as_action():
    e = judge(track([], (300.0, 300.0), 270.0, 2.0, slow_at=30.0))
    assert e["first_action"] == "slow" and e["first_action_t_s"] == 30.0


def test_crossed_ahead_is_none_when_our_track_is_never_crossed():
    states = track([(10.0, 90.0)], (300.0, 300.0), 270.0, 2.0, t_end=60.0)
    assert crossed_ahead(states, MMSI, 0, len(states) - 1) is None


def test_gathering_way_at_the_start_is_no_change_of_speed_for_the_stand_on_vessel():
    # up from 1 m/s to 2 m/s over the first 10 s, the encounter (a ship from port crossing
    # at 2 m/s) begins at 1.25 m/s, then course and speed are kept: rule 17 kept; a real
    # slow-down later still counts
    def gathering(t):
        return min(2.0, 1.0 + 0.1 * t)
    kept = judge(track([], (-150.0, 150.0), 90.0, 2.0, own_speed=gathering))
    assert kept["situation"] == CROSSING_STAND_ON and kept["start_t_s"] < 5.0
    assert kept["verdict"] == "pass", kept["reasons"]
    slowed = judge(track([], (-150.0, 150.0), 90.0, 2.0, own_speed=gathering, slow_at=30.0))
    assert slowed["first_action"] == "slow" and slowed["first_action_t_s"] == 30.0
    assert any(r.startswith("rule 17: did not keep course") for r in slowed["reasons"])


def test_an_encounter_that_begins_inside_the_early_range_allows_the_reaction_time():
    # a crossing ship from starboard appears 75 m off: acting 3 s later is as early as it
    # gets; acting 15 s later (past early_reaction_s) is late
    prompt = judge(track([(3.0, 60.0)], (53.0, 53.0), 270.0, 2.0, t_end=80.0))
    assert prompt["situation"] == CROSSING_GIVE_WAY and prompt["start_range_m"] < 100.0
    assert not any("action late" in r for r in prompt["reasons"]), prompt["reasons"]
    slow = judge(track([(15.0, 60.0)], (53.0, 53.0), 270.0, 2.0, t_end=80.0))
    assert any("action late" in r for r in slow["reasons"]), slow["reasons"]
    # the tables join an encounter's reasons with "; " and split them again
    assert all(";" not in r for r in slow["reasons"])


def test_an_alteration_the_passage_makes_too_is_no_action_one_beyond_it_is():
    # an island makes the boat come round to 030 at 20 s, with or without traffic: against
    # the passage that is the course kept (rule 17 kept); against the start's heading it is
    # a change of course. A further 20 deg to starboard at 40 s breaks rule 17 either way.
    start = (-150.0, 150.0)
    passage = Passage(track([(20.0, 30.0)], (1e6, 1e6), 90.0, 0.0))  # own track only
    real = track([(20.0, 30.0)], start, 90.0, 2.0)
    d = judge_with(real, passage)
    assert d["situation"] == CROSSING_STAND_ON and d["reference"] == "passage"
    assert d["verdict"] == "pass", d["reasons"]
    assert judge(real)["verdict"] == "fail"
    turned = judge_with(track([(20.0, 30.0), (40.0, 50.0)], start, 90.0, 2.0), passage)
    assert turned["first_action"] == "starboard" and turned["first_action_t_s"] == 40.0
    assert any(r.startswith("rule 17: did not keep course") for r in turned["reasons"])


def test_the_passage_is_read_at_the_nearest_point_of_its_track():
    p = Passage(track([(20.0, 90.0)], (1e6, 1e6), 0.0, 0.0, t_end=60.0))
    assert p.at(0.0, 10.0) == (0.0, 2.0)  # on the first leg, heading north
    assert p.at(30.0, 42.0) == (90.0, 2.0)  # on the second, heading east
    with pytest.raises(ValueError):
        Passage([])


def test_a_passage_is_sailed_for_traffic_among_charted_features_only():
    scen = {"traffic": [{"mmsi": 1}], "obstacles": [{"name": "island"}], "seed": 3}
    assert needs_passage(scen, ())
    assert passage_scenario(scen) == {"traffic": [], "obstacles": [{"name": "island"}],
                                      "seed": 3}
    assert not needs_passage({**scen, "obstacles": []}, ())  # open water: the start's heading
    assert needs_passage({**scen, "obstacles": []}, ("a channel",))
    assert not needs_passage({**scen, "traffic": []}, ())

"""COLREGs behaviours found in the Imazu suite, each on a constructed situation.

* A vessel first seen stopped is a vessel we come up with (overtaking, either side); once it
  gets under way its encounter is decided again (a crossing from starboard is given way to by
  a turn to starboard or a slow-down, never by a turn to port across its bow).
* A vessel we overtake nearly dead ahead is passed on our port side (we alter to starboard).
* A stand-on vessel closing slowly is stood on for until the range is down (rule 17(a)), not
  from a TCPA at which it is still far; a fast one is acted for at a short TCPA.
* Keeping pace beside a stand-on vessel whose track the goal course crosses, we act.
* A vessel we overtake dead ahead on the goal course is passed to starboard, whatever our yaw.
"""

from __future__ import annotations

import math

import pytest

from papf_companion.planning import OwnShip
from papf_companion.planning.colregs import PassSide, Situation
from papf_companion.planning.moving import moving_obstacles
from papf_companion.planning.moving_inputs import MovingContact, MovingParams
from papf_companion.planning.seamanship import advise
from papf_companion.planning.traffic import Traffic, TrafficContact

SEAMANSHIP = MovingParams()
PAPER = MovingParams(seamanship=False)
NORTH = math.pi / 2
CRUISE_MPS, V_MIN_MPS = 2.0, 1.2


def _vessel(cid: str, x: float, y: float, course_enu_rad: float, speed_mps: float
            ) -> MovingContact:
    return MovingContact(cid, x, y, speed_mps * math.cos(course_enu_rad),
                         speed_mps * math.sin(course_enu_rad), 8.0, 3.0, course_enu_rad)


def test_a_vessel_decided_while_stopped_is_decided_again_once_under_way() -> None:
    """Imazu 6 at the start: a ship on our starboard beam at 52 m, on 350 (compass), lies
    stopped while we get under way, then steams at our 2 m/s, converging to meet us 300 m on
    (its AIS track still short of that speed: the service's figures 3 s after it set off).
    The decision made while it lay stopped (overtaking, on our starboard side: pass it to
    port) was held, and the first action for a crossing vessel from starboard was to port."""
    course = math.radians(100.0)  # 350 compass
    own = OwnShip(0.0, 2.0, NORTH, 1.0)
    stopped = _vessel("t1", 52.1, 4.6, course, 0.0)
    pic, memory = moving_obstacles(own, (0.0, 1.0), [stopped], SEAMANSHIP, None)
    assert pic.encounters[0].situation is Situation.OVERTAKING  # we come up with it
    assert pic.encounters[0].pass_side is PassSide.STARBOARD

    own = OwnShip(0.0, 6.0, NORTH, 2.0)
    under_way = _vessel("t1", 50.7, 12.4, course, 1.13)  # its AIS track 3 s after it set off
    pic, memory = moving_obstacles(own, (0.0, 2.0), [under_way], SEAMANSHIP, memory)
    (enc,) = pic.encounters
    assert enc.situation is Situation.CROSSING_GIVE_WAY
    assert enc.pass_side is PassSide.ASTERN
    assert pic.traffic is not None
    advice, _ = advise(own.x_m, own.y_m, own.heading_enu_rad, own.speed_mps, (0.0, 600.0),
                       pic.traffic, CRUISE_MPS, V_MIN_MPS, None)
    assert advice.action == "give_way"
    assert advice.alteration_rad <= 0.0  # to starboard (+ is port) or on course, slower
    assert advice.alteration_rad < 0.0 or (advice.speed_cap_mps or CRUISE_MPS) < CRUISE_MPS


def test_a_vessel_overtaken_nearly_dead_ahead_is_passed_to_starboard() -> None:
    """Imazu 7: a slow ship dead ahead; our own yaw of a degree put it on our starboard bow,
    and the overtaking turn was to port, across the bows of a ship crossing from starboard."""
    own = OwnShip(0.0, 8.0, NORTH + math.radians(1.7), 2.0)  # 358.3 compass
    slow = _vessel("slow", 0.0, 150.0, NORTH, 1.0)
    pic, _ = moving_obstacles(own, (0.0, 2.0), [slow], SEAMANSHIP, None)
    (enc,) = pic.encounters
    assert enc.situation is Situation.OVERTAKING and enc.bearing_rel_rad < 0.0  # starboard
    assert enc.pass_side is PassSide.PORT  # it passes down our port side: we alter to starboard


def _from_port_at(t_s: float) -> MovingContact:
    """Imazu 4: a ship from our port bow on 045 (compass) at 2 m/s meets us at (0, 300) at
    t = 150 s while we keep north at 2 m/s: 1.53 m/s of closing, so 60 s of TCPA is 92 m."""
    course = math.radians(45.0)
    return _vessel("port", -2.0 * math.cos(course) * (150.0 - t_s),
                   300.0 - 2.0 * math.sin(course) * (150.0 - t_s), course, 2.0)


def test_a_slow_closing_stand_on_vessel_is_stood_on_for_until_the_range_is_down() -> None:
    def at(t_s: float, params: MovingParams, memory):  # type: ignore[no-untyped-def]
        own = OwnShip(0.0, 2.0 * t_s, NORTH, 2.0)
        return moving_obstacles(own, (0.0, 2.0), [_from_port_at(t_s)], params, memory)

    for params in (SEAMANSHIP, PAPER):
        pic, memory = at(0.0, params, None)
        assert pic.encounters[0].situation is Situation.CROSSING_STAND_ON
    _, memory = at(0.0, SEAMANSHIP, None)
    pic, memory = at(100.0, SEAMANSHIP, memory)  # TCPA 50 s, range 77 m
    (enc,) = pic.encounters
    assert enc.tcpa_s < SEAMANSHIP.imminent_tcpa_s and enc.range_m > 70.0
    assert not enc.imminent  # the give-way vessel still has room to act
    paper, _ = at(100.0, PAPER, at(0.0, PAPER, None)[1])
    assert paper.encounters[0].imminent  # the TCPA alone (the paper's field keeps its lead)
    pic, _ = at(115.0, SEAMANSHIP, memory)  # range 54 m
    (enc,) = pic.encounters
    assert enc.range_m <= SEAMANSHIP.imminent_range_m
    assert enc.imminent and enc.pass_side is PassSide.PORT  # rule 17(c): to starboard


def test_a_fast_stand_on_vessel_is_imminent_at_a_short_tcpa_whatever_the_range() -> None:
    def at(t_s: float) -> MovingContact:  # from port at 4 m/s, meets us at (0, 200) at 100 s
        return _vessel("fast", -400.0 + 4.0 * t_s, 200.0, 0.0, 4.0)

    _, memory = moving_obstacles(OwnShip(0.0, 0.0, NORTH, 2.0), (0.0, 2.0), [at(0.0)],
                                 SEAMANSHIP, None)
    t = 100.0 - 0.9 * SEAMANSHIP.imminent_short_tcpa_s
    pic, _ = moving_obstacles(OwnShip(0.0, 2.0 * t, NORTH, 2.0), (0.0, 2.0), [at(t)],
                              SEAMANSHIP, memory)
    (enc,) = pic.encounters
    assert enc.range_m > 100.0 and enc.imminent


def test_keeping_pace_beside_a_stand_on_vessel_across_the_goal_course_we_act() -> None:
    """Imazu 13 after the head-on manoeuvre: on 030 (compass) at 2 m/s, a ship on our port
    beam 60 m off on 045 at 2 m/s (0.5 m/s of relative speed: it never draws clear), the goal
    to the north-west across its track. Standing on held the 030 course to the end of the run."""
    heading = math.radians(60.0)
    side = heading + 0.5 * math.pi
    vessel = TrafficContact("t3", 60.0 * math.cos(side), 60.0 * math.sin(side),
                            2.0 * math.cos(math.radians(45.0)), 2.0 * math.sin(math.radians(45.0)),
                            4.3, situation="crossing_stand_on", role="stand_on")
    traffic = Traffic((vessel,), SEAMANSHIP.seamanship_params())
    advice, _ = advise(0.0, 0.0, heading, 2.0, (-150.0, 300.0), traffic, CRUISE_MPS,
                       V_MIN_MPS, None)
    assert advice.action == "give_way"
    assert advice.alteration_rad <= 0.0  # rule 17(c): not to port for it


def test_standing_on_for_a_vessel_that_closes_is_kept() -> None:
    """The same vessel, closing (it crosses from port at 90 deg to us): we stand on."""
    heading = math.radians(60.0)
    side = heading + 0.5 * math.pi
    course = heading - 0.5 * math.pi
    vessel = TrafficContact("t3", 200.0 * math.cos(side), 200.0 * math.sin(side),
                            2.0 * math.cos(course), 2.0 * math.sin(course), 4.3,
                            situation="crossing_stand_on", role="stand_on")
    # It meets our track 200 m ahead of where we are: offset its start along our heading.
    ahead = (200.0 * math.cos(heading), 200.0 * math.sin(heading))
    vessel = TrafficContact(vessel.contact_id, vessel.x_m + ahead[0], vessel.y_m + ahead[1],
                            vessel.vx_mps, vessel.vy_mps, 4.3, situation="crossing_stand_on",
                            role="stand_on")
    traffic = Traffic((vessel,), SEAMANSHIP.seamanship_params())
    advice, _ = advise(0.0, 0.0, heading, 2.0, (500.0 * math.cos(heading),
                                                500.0 * math.sin(heading)),
                       traffic, CRUISE_MPS, V_MIN_MPS, None)
    assert advice.action == "stand_on" and advice.course_enu_rad == pytest.approx(heading)


def test_overtaking_a_vessel_dead_ahead_on_the_goal_course_turns_to_starboard() -> None:
    """Imazu 20 as we set off: the stopped ships' field had yawed us 20 deg to port, so the
    slow ship dead ahead on the goal course was on our starboard bow when its overtaking was
    decided ("it passes down our starboard side"), and the turn was to port, across the bow
    of a ship crossing from starboard."""
    heading = NORTH + math.radians(20.0)
    slow = TrafficContact("slow", 0.0, 140.0, 0.0, 1.0, 4.3, situation="overtaking",
                          role="give_way", pass_side="starboard")
    traffic = Traffic((slow,), SEAMANSHIP.seamanship_params())
    advice, _ = advise(0.0, 0.0, heading, 2.0, (0.0, 600.0), traffic, CRUISE_MPS, V_MIN_MPS,
                       None)
    assert advice.action == "give_way"
    assert advice.alteration_rad < 0.0  # to starboard of the goal course

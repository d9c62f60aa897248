"""Keeping clear before a planner HOLD (guidance/keep_clear.py), on plain traffic records."""

from __future__ import annotations

import math

from shapely.geometry import box

from papf_companion.guidance.keep_clear import KeepClear
from papf_companion.planning.obstacles import ObstacleSet
from papf_companion.planning.seamanship import clear_away
from papf_companion.planning.traffic import Traffic, TrafficContact

NORTH = math.pi / 2


def ship(x: float, y: float, course: float, speed: float = 2.5, cid: str = "235000001",
         **kw) -> TrafficContact:
    return TrafficContact(cid, x, y, speed * math.cos(course), speed * math.sin(course), 20.0,
                          **kw)


def closing_from_starboard_bow() -> Traffic:
    # Crossing from the starboard bow on a collision course: it will be where we stop.
    return Traffic((ship(60.0, 40.0, math.pi, 2.5, situation="crossing_give_way",
                         role="give_way", pass_side="astern"),))


def test_a_closing_vessel_is_kept_clear_of_and_the_hold_waits() -> None:
    kc = KeepClear(120.0, 2.0, 0.8)
    step = kc.step(10.0, "stalled", "no progress", 0.0, 0.0, NORTH, 0.0,
                   closing_from_starboard_bow())
    assert not step.hold and step.started and step.contacts == ("235000001",)
    assert step.speed_mps > 0.0  # it keeps moving: stopped is where the vessel will be
    assert "stall with vessel 235000001 closing at 72 m: keeping clear before HOLD" \
        in step.reason
    # Never to port for a vessel forward of the beam on our starboard side.
    assert math.remainder(step.heading_enu_rad - NORTH, 2 * math.pi) <= 1e-9
    again = kc.step(11.0, "stalled", "no progress", 0.0, 2.0, NORTH, 2.0,
                    closing_from_starboard_bow())
    assert not again.hold and not again.started and again.kept_s == 1.0


def test_nothing_closing_holds_at_once() -> None:
    kc = KeepClear(120.0, 2.0, 0.8)
    far = Traffic((ship(0.0, -400.0, -NORTH),))  # astern and opening
    step = kc.step(0.0, "stalled", "no progress", 0.0, 0.0, NORTH, 0.0, far)
    assert step.hold and step.reason == "no progress" and not kc.active
    assert kc.step(0.0, "stalled", "no progress", 0.0, 0.0, NORTH, 0.0, None).hold


def test_once_clear_it_holds_and_says_what_it_did() -> None:
    kc = KeepClear(120.0, 2.0, 0.8)
    assert not kc.step(0.0, "stalled", "no progress", 0.0, 0.0, NORTH, 0.0,
                       closing_from_starboard_bow()).hold
    past = Traffic((ship(-200.0, 40.0, math.pi),))  # gone by to the west, opening
    step = kc.step(30.0, "stalled", "no progress", 0.0, 0.0, NORTH, 2.0, past)
    assert step.hold and "clear of 235000001 after 30 s, holding" in step.reason


def test_the_time_is_bounded() -> None:
    kc = KeepClear(20.0, 2.0, 0.8)
    assert not kc.step(0.0, "stalled", "x", 0.0, 0.0, NORTH, 0.0,
                       closing_from_starboard_bow()).hold
    step = kc.step(20.0, "stalled", "x", 0.0, 0.0, NORTH, 0.0, closing_from_starboard_bow())
    assert step.hold and "(limit 20 s), holding" in step.reason
    assert KeepClear(0.0, 2.0, 0.8).step(0.0, "stalled", "x", 0.0, 0.0, NORTH, 0.0,
                                         closing_from_starboard_bow()).hold


def test_the_course_stays_off_the_chart() -> None:
    traffic = closing_from_starboard_bow()
    free = KeepClear(120.0, 2.0, 0.8).step(0.0, "stalled", "x", 0.0, 0.0, NORTH, 0.0,
                                           traffic)
    reach = 2.0 * 30.0
    ahead = (reach * math.cos(free.heading_enu_rad), reach * math.sin(free.heading_enu_rad))
    rock = ObstacleSet([box(ahead[0] - 3.0, ahead[1] - 3.0, ahead[0] + 3.0, ahead[1] + 3.0)])
    chart = KeepClear(120.0, 2.0, 0.8).step(0.0, "stalled", "x", 0.0, 0.0, NORTH, 0.0,
                                            traffic, rock)
    assert not chart.hold
    assert abs(math.remainder(chart.heading_enu_rad - free.heading_enu_rad, 2 * math.pi)) \
        > 1e-6 or chart.speed_mps != free.speed_mps


def test_the_alteration_is_taken_from_the_course_it_started_on() -> None:
    """Asked every cycle on a turning boat, the alterations are taken from the course the
    episode began on, not from the heading it has turned to (else the turn runs on)."""
    kc = KeepClear(120.0, 2.0, 0.8)
    traffic = closing_from_starboard_bow()
    first = kc.step(0.0, "stalled", "x", 0.0, 0.0, NORTH, 1.0, traffic)
    turned = kc.step(1.0, "stalled", "x", 0.0, 0.0, first.heading_enu_rad, 1.0, traffic)
    expected = clear_away(0.0, 0.0, first.heading_enu_rad, 1.0, traffic, 2.0, 0.8,
                          base_course_enu_rad=NORTH)
    assert expected is not None and turned.heading_enu_rad == expected.course_enu_rad

"""Seamanship moments taken from the Imazu suite's truth and plan logs (imazu-10), judged
on the advice alone: keeping pace with a vessel is not clearing it; standing on needs a
risk of collision."""

from __future__ import annotations

import math

import pytest

from papf_companion.planning.seamanship import advise
from papf_companion.planning.traffic import Traffic, TrafficContact

CRUISE, V_MIN = 2.0, 0.8
GOAL = (0.0, 600.0)


def vessel(cid: str, x: float, y: float, compass_deg: float, speed: float, **kw
           ) -> TrafficContact:
    course = math.radians(90.0 - compass_deg)
    return TrafficContact(cid, x, y, speed * math.cos(course), speed * math.sin(course),
                          0.5 * math.hypot(8.0, 3.0), **kw)


def test_keeping_pace_with_a_ship_from_port_is_not_clearing_it() -> None:
    """imazu-10 at 183 s: a ship from port on 015 at our 2 m/s, collision imminent. The old
    first entry, 30 deg to starboard at cruise, was its own course at its own speed (we ran
    beside it for 330 s); the advice now opens on it (relative speed well above shadowing)."""
    ship = vessel("T2", 13.4, 349.9, 15.0, 2.0, situation="crossing_stand_on",
                  role="stand_on", pass_side="port", imminent=True)
    gone = vessel("T1", -51.6, 300.0, 270.0, 2.0)
    advice, _ = advise(69.6, 322.1, math.radians(99.84), 2.0, GOAL, Traffic((ship, gone)),
                       CRUISE, V_MIN, None)
    assert advice.action == "give_way" and advice.contacts == ("T2",)
    assert advice.alteration_rad <= 0.0  # never to port for it (rule 17(c))
    assert advice.course_enu_rad is not None and advice.speed_cap_mps is not None
    ux = advice.speed_cap_mps * math.cos(advice.course_enu_rad)
    uy = advice.speed_cap_mps * math.sin(advice.course_enu_rad)
    rel = math.hypot(ship.vx_mps - ux, ship.vy_mps - uy)
    assert rel >= 0.8, f"keeps pace: relative speed {rel:.2f} m/s"
    assert "(clears)" in advice.reason


def test_no_stand_on_without_a_risk_of_collision() -> None:
    """A ship from port on 030 that passes 90 m off (centres) on our course, which is the
    goal's: rule 17 does not apply, the course is not held for it."""
    ship = vessel("P", -100.0, 120.0, 30.0, 2.0, situation="crossing_stand_on",
                  role="stand_on", pass_side="none")
    advice, _ = advise(0.0, 0.0, math.pi / 2, 2.0, GOAL, Traffic((ship,)), CRUISE, V_MIN, None)
    assert advice.action == ""
    # The same ship 60 m further south passes 32 m off: stood on for, on the course held.
    risky = vessel("P", -100.0, 60.0, 30.0, 2.0, situation="crossing_stand_on",
                   role="stand_on", pass_side="none")
    held, _ = advise(0.0, 0.0, math.pi / 2, 2.0, GOAL, Traffic((risky,)), CRUISE, V_MIN, None)
    assert held.action == "stand_on" and held.course_enu_rad == pytest.approx(math.pi / 2)

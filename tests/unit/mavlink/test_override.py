"""Override detection: the boat turned 165 deg in 10 s on a stranger's targets."""

from __future__ import annotations

import math

import pytest

from papf_companion.mavlink.override import OverrideDetector


def test_a_heading_held_away_from_our_target_is_an_override() -> None:
    d = OverrideDetector(confirm_s=3.0)
    events = []
    for i in range(60):  # 10 Hz; we keep asking for north, the boat swings round and stays
        t = i * 0.1
        d.target_sent(math.pi / 2, t)
        heading = math.pi / 2 - math.radians(min(165.0, 16.5 * t))
        if (e := d.update_heading(heading, t)) is not None:
            events.append(e)
    assert len(events) == 1 and events[0].active and "off the service's target" in events[0].reason
    assert d.count == 1


def test_a_turn_towards_the_target_is_not_an_override() -> None:
    d = OverrideDetector(confirm_s=1.0)
    for i in range(100):  # starts 120 deg off, closes at 15 deg/s
        t = i * 0.1
        d.target_sent(0.0, t)
        assert d.update_heading(math.radians(max(0.0, 120.0 - 15.0 * t)), t) is None
    assert d.count == 0


def test_it_clears_when_the_vehicle_follows_again() -> None:
    d = OverrideDetector(confirm_s=0.5)
    t = 0.0
    for _ in range(10):
        d.target_sent(0.0, t)
        d.update_heading(math.radians(90.0), t)
        t += 0.1
    assert d.active is not None
    d.target_sent(0.0, t)
    cleared = d.update_heading(0.05, t)
    assert cleared is not None and not cleared.active and d.active is None


def test_a_foreign_position_target_or_nav_bearing_while_we_steer() -> None:
    d = OverrideDetector()
    assert d.update_position_target(0.0) is None  # we are not steering: none of our business
    d.target_sent(0.0, 1.0)
    assert d.update_nav_bearing(0.0, 1.1) is None  # ArduRover under our heading control
    e = d.update_nav_bearing(135.0, 1.2)
    assert e is not None and e.active and "135" in e.reason
    assert d.update_position_target(1.3) is None  # already raised: said once


def test_bad_settings() -> None:
    with pytest.raises(ValueError):
        OverrideDetector(confirm_s=0.0)

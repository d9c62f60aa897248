"""Vehicle time: follows time_boot_ms, runs on between messages, steps only when it must."""

from __future__ import annotations

import pytest

from papf_companion.service.clock import VehicleClock


def test_follows_the_vehicle_and_extrapolates_at_the_time_scale() -> None:
    clock = VehicleClock(time_scale=20.0)
    clock.observe(100_000, wall_s=50.0)
    assert clock.now_s(50.0) == pytest.approx(100.0)
    # 0.1 wall second of silence at 20x is 2 vehicle seconds
    assert clock.now_s(50.1) == pytest.approx(102.0)
    assert clock.wall_interval_s(2.0) == pytest.approx(0.1)
    assert clock.last_observed_s == pytest.approx(100.0)


def test_a_late_message_does_not_move_the_clock_back() -> None:
    clock = VehicleClock(1.0)
    clock.observe(10_000, 0.0)
    t1 = clock.now_s(1.0)  # 11 s
    assert clock.observe(10_800, 1.0) == 0.0  # stamped 10.8 s, arriving at 11 s: latency
    assert clock.now_s(1.0) >= t1
    assert clock.now_s(2.0) == pytest.approx(11.8, abs=0.25)


def test_the_first_timestamp_steps_the_clock_and_says_by_how_much() -> None:
    clock = VehicleClock(20.0)
    clock.now_s(0.0)
    assert clock.now_s(30.0) == pytest.approx(600.0)  # 30 s of wall before the link came up
    step = clock.observe(5_000, 30.0)  # the vehicle has been up 5 s
    assert step == pytest.approx(-595.0)
    assert clock.now_s(30.0) == pytest.approx(5.0)


def test_a_paused_vehicle_makes_the_clock_step_back_not_freeze() -> None:
    clock = VehicleClock(20.0)
    clock.observe(100_000, 0.0)
    assert clock.now_s(0.35) == pytest.approx(107.0)  # ran on through a 0.35 s pause
    step = clock.observe(100_200, 0.35)  # the vehicle's next report: only 0.2 s later
    assert step == pytest.approx(-6.8)
    assert clock.now_s(0.36) == pytest.approx(100.4)  # and it runs on from there


def test_detects_a_reboot() -> None:
    clock = VehicleClock(1.0)
    clock.observe(600_000, 0.0)
    assert clock.observe(601_000, 1.0) == 0.0
    step = clock.observe(2_000, 2.0)
    assert clock.reboots == 1
    assert step == pytest.approx(2.0 - 602.0)
    assert clock.now_s(2.0) == pytest.approx(2.0)


def test_rejects_a_non_positive_scale() -> None:
    with pytest.raises(ValueError, match="time_scale"):
        VehicleClock(0.0)

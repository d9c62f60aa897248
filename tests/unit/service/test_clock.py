"""Vehicle time: follows time_boot_ms, runs on between messages, never goes back."""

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


def test_never_runs_backwards_when_a_late_message_arrives() -> None:
    clock = VehicleClock(1.0)
    clock.observe(10_000, 0.0)
    t1 = clock.now_s(1.0)  # 11 s
    clock.observe(10_800, 1.0)  # a message stamped 10.8 s arriving late
    assert clock.now_s(1.0) >= t1
    assert clock.now_s(2.0) == pytest.approx(12.0, abs=0.25)


def test_detects_a_reboot() -> None:
    clock = VehicleClock(1.0)
    clock.observe(600_000, 0.0)
    assert clock.observe(601_000, 1.0) is False
    assert clock.observe(2_000, 2.0) is True
    assert clock.reboots == 1
    assert clock.now_s(2.0) == pytest.approx(2.0)


def test_rejects_a_non_positive_scale() -> None:
    with pytest.raises(ValueError, match="time_scale"):
        VehicleClock(0.0)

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


def test_detects_a_reboot_from_a_consistent_stream() -> None:
    clock = VehicleClock(1.0)
    clock.observe(600_000, 0.0)
    assert clock.observe(601_000, 1.0) == 0.0
    assert clock.observe(2_000, 2.0) == 0.0  # one message behind: not yet a reboot
    assert clock.observe(2_100, 2.1) == 0.0
    step = clock.observe(2_200, 2.2)  # the third consistent one: the vehicle rebooted
    assert clock.reboots == 1
    assert step == pytest.approx(2.2 - 602.2)
    assert clock.now_s(2.2) == pytest.approx(2.2)


def test_a_boot_banner_confirms_a_reboot_at_once() -> None:
    clock = VehicleClock(1.0)
    clock.observe(600_000, 0.0)
    clock.boot_banner()
    step = clock.observe(2_000, 1.0)
    assert clock.reboots == 1 and step == pytest.approx(2.0 - 601.0)


def test_one_stamp_in_the_past_is_not_a_reboot_and_does_not_step() -> None:
    clock = VehicleClock(1.0)
    clock.observe(100_000, 0.0)
    assert clock.observe(95_000, 0.1) == 0.0  # 5 s in the past
    assert clock.reboots == 0 and clock.judge.rejected_behind == 1
    assert clock.now_s(0.2) == pytest.approx(100.2)


def test_one_stamp_far_ahead_is_not_adopted() -> None:
    clock = VehicleClock(1.0)
    clock.observe(100_000, 0.0)
    assert clock.observe(100_000 + (1 << 31), 0.1) == 0.0
    assert clock.last_verdict is not None and not clock.last_verdict.usable
    assert clock.now_s(0.2) == pytest.approx(100.2)
    assert clock.observe(100_300, 0.3) == 0.0
    assert clock.last_observed_s == pytest.approx(100.3)


def test_rejects_a_non_positive_scale() -> None:
    with pytest.raises(ValueError, match="time_scale"):
        VehicleClock(0.0)


def test_lockstep_holds_still_between_messages() -> None:
    clock = VehicleClock(20.0, lockstep=True, silence_grace_s=2.0)
    assert clock.now_s(0.0) == 0.0
    assert clock.now_s(1.5) == 0.0  # before the first message: no wall-clock time either
    clock.observe(40_000, wall_s=10.0)
    for wall in (10.0, 10.5, 11.0, 11.99):
        assert clock.now_s(wall) == pytest.approx(40.0)
    clock.observe(40_020, wall_s=11.995)
    assert clock.now_s(11.995) == pytest.approx(40.02)
    assert clock.wall_interval_s(0.2) == pytest.approx(0.2)  # sleeps are in real time


def test_lockstep_silent_only_after_the_grace() -> None:
    clock = VehicleClock(lockstep=True, silence_grace_s=2.0)
    assert not clock.silent(100.0)  # nothing ever arrived: not a silence of the link
    clock.observe(5_000, wall_s=100.0)
    assert not clock.silent(101.9)
    assert clock.silent(102.1)
    clock.observe(5_100, wall_s=102.1)
    assert not clock.silent(102.2)
    assert not VehicleClock(1.0).silent(1e6)  # not lockstep: never


def test_lockstep_runs_on_at_real_time_after_the_grace_from_the_newest_time() -> None:
    clock = VehicleClock(20.0, lockstep=True, silence_grace_s=1.5)
    clock.observe(7_000, wall_s=0.0)
    clock.observe(7_400, wall_s=0.3)  # the newest
    grace_end = 0.3 + 1.5
    assert clock.now_s(grace_end) == pytest.approx(7.4)
    previous = 7.4
    for k in range(1, 40):  # continuous from there, one vehicle second per wall second
        wall = grace_end + 0.05 * k
        now = clock.now_s(wall)
        assert now == pytest.approx(7.4 + (wall - grace_end))
        assert now >= previous
        previous = now


def test_lockstep_a_new_message_re_anchors() -> None:
    clock = VehicleClock(lockstep=True, silence_grace_s=1.0)
    clock.observe(10_000, 0.0)
    assert clock.now_s(4.0) == pytest.approx(13.0)  # 3 s past the grace
    step = clock.observe(20_000, 4.0)  # the simulator went on faster than real time
    assert step == 0.0
    assert clock.now_s(4.0) == pytest.approx(20.0)
    assert clock.now_s(4.9) == pytest.approx(20.0)  # held again: inside the new grace
    assert not clock.silent(4.9)
    # a message behind the running clock steps it back to the vehicle's time
    clock.observe(30_000, 5.0)
    assert clock.now_s(10.0) == pytest.approx(34.0)
    step = clock.observe(31_000, 10.0)
    assert step == pytest.approx(31.0 - 34.0)
    assert clock.now_s(10.5) == pytest.approx(31.0)


def test_last_lag_is_how_far_a_late_stamp_was_behind_the_running_clock() -> None:
    clock = VehicleClock(2.0)
    clock.observe(10_000, 0.0)
    assert clock.last_lag_s == 0.0  # the first message: nothing to lag behind
    clock.observe(10_900, 0.5)  # the clock says 11.0 s
    assert clock.last_lag_s == pytest.approx(0.1)
    clock.observe(12_000, 0.5)  # ahead of the clock: no lag
    assert clock.last_lag_s == 0.0
    clock.observe(11_700, 0.6)  # an older message, late: the clock says 12.2 s
    assert clock.last_lag_s == pytest.approx(0.5)


def test_rejects_a_non_positive_grace() -> None:
    with pytest.raises(ValueError, match="silence_grace_s"):
        VehicleClock(lockstep=True, silence_grace_s=0.0)

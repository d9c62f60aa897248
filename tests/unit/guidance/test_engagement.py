"""The engagement policy: wait for the operator, or take over once; the operator always wins."""

from __future__ import annotations

import itertools

from papf_companion.guidance.engagement import ArmRetry, EngagementPolicy


def test_wait_steers_only_in_guided_and_armed_and_never_asks() -> None:
    p = EngagementPolicy("wait")
    assert not p.decide("HOLD", True, 0.0, ready=True, failsafe=False).steer
    d = p.decide("GUIDED", False, 1.0, ready=True, failsafe=False)
    assert not d.steer and d.request_mode is None and not d.request_arm
    assert p.decide("GUIDED", True, 2.0, ready=True, failsafe=False).steer


def test_takeover_asks_for_guided_then_arms_then_steers() -> None:
    p = EngagementPolicy("takeover", arm=True)
    p.on_mode_changed(None, "HOLD", 0.0)
    d = p.decide("HOLD", False, 0.0, ready=True, failsafe=False)
    assert d.request_mode == "GUIDED" and not d.steer
    p.note_request("GUIDED", 0.0)
    assert p.on_mode_changed("HOLD", "GUIDED", 0.5) is False  # ours
    d = p.decide("GUIDED", False, 0.6, ready=True, failsafe=False)
    assert d.request_arm
    assert p.decide("GUIDED", True, 1.0, ready=True, failsafe=False).steer


def test_takeover_waits_until_ready() -> None:
    p = EngagementPolicy("takeover")
    d = p.decide("HOLD", True, 0.0, ready=False, failsafe=False)
    assert d.request_mode is None and not d.steer


def test_operator_leaving_guided_stops_and_is_never_undone() -> None:
    p = EngagementPolicy("takeover")
    p.note_request("GUIDED", 0.0)
    p.on_mode_changed("HOLD", "GUIDED", 0.1)
    assert p.decide("GUIDED", True, 1.0, ready=True, failsafe=False).steer
    assert p.on_mode_changed("GUIDED", "MANUAL", 30.0) is True  # the operator's
    for t in (31.0, 40.0, 100.0):
        d = p.decide("MANUAL", True, t, ready=True, failsafe=False)
        assert not d.steer and d.request_mode is None
    # back in GUIDED by the operator: resume
    assert p.on_mode_changed("MANUAL", "GUIDED", 120.0) is True
    assert p.decide("GUIDED", True, 121.0, ready=True, failsafe=False).steer


def test_takeover_retakes_after_its_own_failsafe_hold() -> None:
    p = EngagementPolicy("takeover")
    p.note_request("GUIDED", 0.0)
    p.on_mode_changed("HOLD", "GUIDED", 0.1)
    p.decide("GUIDED", True, 1.0, ready=True, failsafe=False)
    p.note_request("HOLD", 10.0)
    assert p.on_mode_changed("GUIDED", "HOLD", 10.2) is False
    assert p.decide("HOLD", True, 11.0, ready=True, failsafe=True).request_mode is None
    assert p.decide("HOLD", True, 20.0, ready=True, failsafe=False).request_mode == "GUIDED"


def test_takeover_retakes_after_its_own_hold_when_the_cause_cleared_before_it_showed() -> None:
    """Seen wall-paced under load: a keep-up failsafe HOLD, acknowledged, its cause cleared
    0.3 s later, one more cycle on the last GUIDED heartbeat, then the vehicle in HOLD. That
    HOLD is still ours: takeover must take GUIDED back, not sit in HOLD short of the goal."""
    p = EngagementPolicy("takeover")
    p.note_request("GUIDED", 0.0)
    p.on_mode_changed("HOLD", "GUIDED", 0.1)
    assert p.decide("GUIDED", True, 1.0, ready=True, failsafe=False).steer
    p.note_request("HOLD", 224.2)
    assert p.decide("GUIDED", True, 224.9, ready=True, failsafe=False).steer  # stale GUIDED
    assert p.on_mode_changed("GUIDED", "HOLD", 225.0) is False  # ours
    d = p.decide("HOLD", True, 225.2, ready=True, failsafe=False)
    assert d.request_mode == "GUIDED", d
    # once GUIDED is back, the HOLD episode is over: a later HOLD nobody asked for is not ours
    p.note_request("GUIDED", 225.2)
    assert p.on_mode_changed("HOLD", "GUIDED", 226.0) is False
    assert p.decide("GUIDED", True, 226.2, ready=True, failsafe=False).steer
    assert p.on_mode_changed("GUIDED", "HOLD", 229.0) is True
    assert p.decide("HOLD", True, 230.0, ready=True, failsafe=False).request_mode is None


def test_failsafe_forbids_steering_in_guided() -> None:
    p = EngagementPolicy("wait")
    assert not p.decide("GUIDED", True, 0.0, ready=True, failsafe=True).steer


def test_a_disarm_we_did_not_ask_for_is_final_and_we_never_rearm() -> None:
    p = EngagementPolicy("takeover", arm=True)
    assert p.on_armed_changed(False, 0.0) is False  # the starting state
    p.note_request("GUIDED", 0.0)
    p.on_mode_changed("HOLD", "GUIDED", 0.1)
    assert p.decide("GUIDED", False, 0.2, ready=True, failsafe=False).request_arm
    assert p.on_armed_changed(True, 0.5) is False
    assert p.decide("GUIDED", True, 1.0, ready=True, failsafe=False).steer
    # our failsafe HOLD, then the operator disarms
    p.note_request("HOLD", 5.0)
    p.on_mode_changed("GUIDED", "HOLD", 5.1)
    assert p.on_armed_changed(False, 6.0) is True
    for t in (7.0, 20.0, 60.0):
        d = p.decide("HOLD", False, t, ready=True, failsafe=False)
        assert d.request_mode is None and not d.request_arm and not d.steer


def _in_guided_disarmed(p: EngagementPolicy, now_s: float = 0.0) -> None:
    """Takeover has selected GUIDED; the vehicle is still disarmed."""
    p.on_mode_changed(None, "HOLD", now_s)
    assert p.decide("HOLD", False, now_s, ready=True, failsafe=False).request_mode == "GUIDED"
    p.note_request("GUIDED", now_s)
    assert p.on_mode_changed("HOLD", "GUIDED", now_s + 0.5) is False


def test_takeover_waits_for_an_armable_vehicle_before_asking_anything() -> None:
    p = EngagementPolicy("takeover", arm=True)
    p.on_mode_changed(None, "HOLD", 0.0)
    for t in (0.0, 10.0, 40.0):  # the autopilot is booting: its EKF has no position yet
        d = p.decide("HOLD", False, t, ready=True, failsafe=False, vehicle_ready=False)
        assert d.request_mode is None and not d.request_arm and not d.steer
    assert p.taking_over
    d = p.decide("HOLD", False, 41.0, ready=True, failsafe=False, vehicle_ready=True)
    assert d.request_mode == "GUIDED"


def test_takeover_retries_a_refused_arm_with_a_doubling_backoff() -> None:
    p = EngagementPolicy("takeover", arm=True, retry=ArmRetry(5, 2.0, 5.0))
    _in_guided_disarmed(p)
    asked: list[float] = []
    t = 1.0
    while t < 30.0:
        d = p.decide("GUIDED", False, t, ready=True, failsafe=False, vehicle_ready=True)
        assert d.request_mode is None and not d.steer
        if d.request_arm:
            asked.append(t)
            assert d.arm_attempt == len(asked)
            # in flight: no second command before the answer
            assert not p.decide("GUIDED", False, t + 0.05, ready=True, failsafe=False).request_arm
            if len(asked) < 4:
                assert p.on_arm_result(False, t + 0.1) is False  # refused ("Arm: ...")
            else:
                assert p.on_arm_result(True, t + 0.1) is False
                break
        t = round(t + 0.1, 3)
    # refused at +0.1 each time; then 2, 4, 5 (capped) s of vehicle time before the next
    gaps = [round(b - a - 0.1, 3) for a, b in itertools.pairwise(asked)]
    assert gaps == [2.0, 4.0, 5.0], asked
    p.on_armed_changed(True, t + 0.3)
    assert p.decide("GUIDED", True, t + 0.4, ready=True, failsafe=False).steer
    assert not p.taking_over


def test_takeover_does_not_arm_while_the_vehicle_reports_not_ready() -> None:
    p = EngagementPolicy("takeover", arm=True)
    _in_guided_disarmed(p)
    for t in (1.0, 5.0, 20.0):
        d = p.decide("GUIDED", False, t, ready=True, failsafe=False, vehicle_ready=False)
        assert not d.request_arm
    assert p.arm_attempts == 0  # waiting for readiness spends no attempt
    assert p.decide("GUIDED", False, 21.0, ready=True, failsafe=False,
                    vehicle_ready=True).request_arm


def test_takeover_gives_up_after_the_allowed_refusals() -> None:
    p = EngagementPolicy("takeover", arm=True, retry=ArmRetry(3, 1.0, 1.0))
    _in_guided_disarmed(p)
    results = []
    t = 1.0
    while t < 20.0:
        if p.decide("GUIDED", False, t, ready=True, failsafe=False).request_arm:
            results.append(p.on_arm_result(False, t))
        t = round(t + 0.1, 3)
    assert results == [False, False, True]  # the third refusal is the last
    assert p.gave_up and not p.taking_over and p.arm_attempts == 3
    # the operator arms: it steers (GUIDED + armed is all `wait` needs)
    p.on_armed_changed(True, 25.0)
    assert p.decide("GUIDED", True, 25.1, ready=True, failsafe=False).steer


def test_no_arm_attempt_after_an_operator_disarm_even_when_retrying() -> None:
    p = EngagementPolicy("takeover", arm=True)
    _in_guided_disarmed(p)
    assert p.decide("GUIDED", False, 1.0, ready=True, failsafe=False).request_arm
    p.on_arm_result(True, 1.1)
    p.on_armed_changed(True, 1.2)
    assert p.on_armed_changed(False, 3.0) is True  # the operator disarms
    for t in (10.0, 60.0, 600.0):
        d = p.decide("GUIDED", False, t, ready=True, failsafe=False, vehicle_ready=True)
        assert not d.request_arm and d.request_mode is None

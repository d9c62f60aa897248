"""The engagement policy: wait for the operator, or take over once; the operator always wins."""

from __future__ import annotations

from papf_companion.guidance.engagement import EngagementPolicy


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

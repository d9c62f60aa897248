"""The safety layer: causes, episodes, one HOLD per episode, only in GUIDED."""

from __future__ import annotations

from papf_companion.guidance.safety import SafetyLayer


def test_input_causes_name_what_is_wrong() -> None:
    s = SafetyLayer(max_estimate_age_s=1.0)
    assert s.check_inputs(True, True, 0.2, "") == ""
    assert s.check_inputs(False, True, 0.2, "") == "link lost"
    assert "invalid" in s.check_inputs(True, False, 0.2, "position stale")
    assert "1.5 s old" in s.check_inputs(True, True, 1.5, "")


def test_one_hold_per_episode_and_only_in_guided_over_a_live_link() -> None:
    s = SafetyLayer(hold_on_failsafe=True)
    v = s.verdict(0.0, "stale", link_up=True, in_guided=True)
    assert v.started and v.request_hold and not v.steer
    assert not s.verdict(0.2, "stale", True, True).request_hold
    v = s.verdict(0.4, "", True, True)
    assert v.cleared and v.steer
    assert not s.verdict(1.0, "link lost", link_up=False, in_guided=True).request_hold
    s.verdict(1.2, "", True, True)
    assert not s.verdict(2.0, "stale", True, in_guided=False).request_hold
    assert [c for _, c in s.episodes] == ["stale", "link lost", "stale"]


def test_hold_can_be_configured_off() -> None:
    s = SafetyLayer(hold_on_failsafe=False)
    v = s.verdict(0.0, "stale", True, True)
    assert v.started and not v.request_hold and not v.steer


def test_planner_failures_latch_until_reset() -> None:
    s = SafetyLayer()
    cause = s.planner_cause("stalled", "local minimum")
    assert cause.startswith("planner stalled")
    assert s.check_inputs(True, True, 0.0, "") == cause
    assert s.planner_cause("ok", "") == ""
    s.reset_latch()
    assert s.check_inputs(True, True, 0.0, "") == ""


def test_age_is_judged_against_the_newest_message_with_a_grace_for_silence() -> None:
    s = SafetyLayer(max_estimate_age_s=1.0)
    # positions 1.5 s old while other messages kept coming: a GPS fault
    assert "old" in s.check_inputs(True, True, 1.5, "", silence_s=0.1)
    # 1.5 s old because nothing at all arrived for 1.4 s (a pause): not yet
    assert s.check_inputs(True, True, 1.5, "", silence_s=1.4) == ""
    # total silence beyond the grace: stale all the same
    assert "old" in s.check_inputs(True, True, 2.1, "", silence_s=2.1)

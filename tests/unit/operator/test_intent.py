"""Intent lines: short, severity by meaning, rate-limited and de-duplicated."""

from __future__ import annotations

import pytest

from papf_companion.operator import intent as it
from papf_companion.operator.intent import IntentComposer, RateRules, describe

EVERY_EVENT = [
    it.Engaged(1, 3), it.Yielded("MANUAL", "operator"), it.Yielded("GUIDED", disarmed=True),
    it.AvoidStart(235000001, "head_on", "port", 42.4), it.SideChange(235000001, "port",
                                                                     "starboard"),
    it.AvoidEnd(235000001, 38.0), it.AvoidEnd(235000001),
    it.FailsafeEnter("position estimate stale for 1.2 s"), it.FailsafeClear("position back"),
    it.GoalReached(2, 3), it.GoalReached(3, 3), it.Behind("targets 1.4 s apart"),
    it.Stopping("goals done"), it.MissionChanged(), it.MissionChanged(4),
    it.MarginCut(235000001, 11.4), it.MarginRestored(235000001),
    it.GoalKeepingClear("235000001"), it.GoalHold("235000001", 82.4),
    it.GoalHold("235000001", 3600.0, limited=True),
    it.GoalHold("235000001, 235000002", 3600.0, limited=True),
]


def test_the_issue_example_reads_as_written() -> None:
    line = describe(it.AvoidStart(235000001, "head_on", "port", 42.4))  # passed port to port
    assert line.text == "Avoid 235000001 head-on: stbd, CPA 42m"
    assert line.severity == it.NOTICE


@pytest.mark.parametrize("event", EVERY_EVENT, ids=lambda e: type(e).__name__)
def test_every_line_fits_one_statustext(event: it.IntentEvent) -> None:
    line = describe(event)
    assert 0 < len(line.text) <= 50 and line.text.isascii()
    assert it.EMERGENCY <= line.severity <= it.DEBUG


def test_severity_follows_meaning() -> None:
    sev = {type(e).__name__: describe(e).severity for e in EVERY_EVENT}
    assert sev["FailsafeEnter"] == it.CRITICAL
    assert sev["SideChange"] == sev["Behind"] == sev["MarginCut"] == it.WARNING
    assert sev["MarginRestored"] == it.INFO
    assert sev["Engaged"] == sev["Yielded"] == sev["Stopping"] == it.NOTICE
    assert sev["GoalReached"] == sev["AvoidEnd"] == sev["FailsafeClear"] == it.INFO


def test_long_reasons_are_cut_to_fit() -> None:
    line = describe(it.FailsafeEnter("no GLOBAL_POSITION_INT for 2.5 s while in GUIDED, armed"))
    assert len(line.text) == 50 and line.text.endswith("..")
    assert line.text.startswith("Failsafe: no GLOBAL_POSITION_INT")


def test_other_texts() -> None:
    assert describe(it.Engaged(1, 3)).text == "Engaged: GUIDED, goal 1/3"
    assert describe(it.SideChange(7, "port", "starboard")).text == "Avoid 7: now port (was stbd)"
    assert describe(it.GoalReached(3, 3)).text == "Goal 3/3 reached, all done"
    assert describe(it.Yielded("GUIDED", disarmed=True)).text == "Yielded: disarmed (operator)"
    assert describe(it.MissionChanged(1)).text == "Mission reloaded: 1 goal"
    assert describe(it.MarginCut(235000001, 11.4)).text == \
        "Margin to 235000001 cut to 11m (channel)"
    assert describe(it.MarginRestored(235000001)).text == "Margin to 235000001 restored"
    assert describe(it.AvoidStart(9, "crossing_give_way", "astern", float("nan"))).text == \
        "Avoid 9 crossing: astern, CPA ?"


def test_the_last_goal_kept_clear_of_before_its_hold() -> None:
    start = describe(it.GoalKeepingClear("235000001"))
    assert (start.text, start.severity) == ("Goal reached: keep clear of 235000001, then HOLD",
                                            it.WARNING)
    clear = describe(it.GoalHold("235000001", 82.4))
    assert (clear.text, clear.severity) == ("Clear of 235000001 after 82s: HOLD, all done",
                                            it.INFO)
    bound = describe(it.GoalHold("235000001", 120.0, limited=True))
    assert (bound.text, bound.severity) == ("Limit 120s: HOLD with 235000001 closing",
                                            it.WARNING)


def test_same_text_not_repeated_within_repeat_s() -> None:
    c = IntentComposer(RateRules(repeat_s=30.0))
    ev = it.Behind("targets 1.4 s apart")
    assert len(c.compose(ev, 0.0)) == 1
    assert c.compose(ev, 29.0) == []
    assert len(c.compose(ev, 30.0)) == 1
    assert c.repeats_dropped == 1


def test_at_most_max_lines_per_window_then_one_summary() -> None:
    c = IntentComposer(RateRules(max_lines=5, window_s=10.0))
    sent = []
    for i in range(12):  # a burst: 12 distinct lines in 1.2 s
        sent += c.compose(it.AvoidStart(235000000 + i, "head_on", "port", 40.0), i * 0.1)
    assert len(sent) == 5
    assert c.suppressed == 7
    assert c.poll(5.0) == []  # still no room inside the window
    # a line arriving now would take the place the summary needs: held back too
    assert c.compose(it.Stopping("goals done"), 9.95) == []
    summary = c.poll(10.0)
    assert [line.text for line in summary] == ["8 texts not shown (rate limit)"]
    assert summary[0].severity == it.INFO and c.suppressed == 0
    # in any 10 s, never more than 5 lines
    times = [i * 0.1 for i in range(5)] + [10.0]
    assert all(sum(1 for t in times if s <= t < s + 10.0) <= 5 for s in times)


def test_failsafe_passes_the_rate_limit() -> None:
    c = IntentComposer(RateRules(max_lines=3, window_s=10.0))
    for i in range(3):
        c.compose(it.AvoidStart(i, "head_on", "port", 40.0), 0.0)
    out = c.compose(it.FailsafeEnter("link lost"), 0.5)
    assert [line.text for line in out] == ["Failsafe: link lost"]
    assert out[0].severity == it.CRITICAL


def test_summary_goes_before_the_next_line_once_there_is_room() -> None:
    c = IntentComposer(RateRules(max_lines=2, window_s=10.0))
    c.compose(it.Engaged(1, 2), 0.0)
    c.compose(it.GoalReached(1, 2), 1.0)
    assert c.compose(it.Behind("late cycle"), 2.0) == []
    out = c.compose(it.Stopping("goals done"), 11.0)
    assert [line.text for line in out] == ["1 text not shown (rate limit)", "Stopping: goals done"]


def test_rules_are_checked() -> None:
    with pytest.raises(ValueError, match="max_lines"):
        RateRules(max_lines=1)
    with pytest.raises(TypeError):
        describe("not an event")  # type: ignore[arg-type]

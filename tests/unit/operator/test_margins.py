"""A vessel margin cut in a channel is told to the operator as it happens, and when it is back."""

from __future__ import annotations

from papf_companion.operator.intent import MarginCut, MarginRestored
from papf_companion.operator.margins import MarginWatch


def test_a_cut_is_told_once_again_when_deeper_and_its_end_is_told() -> None:
    w = MarginWatch()
    assert w.update([]) == []
    assert w.update([("235000001", 14.0)]) == [MarginCut(235000001, 14.0)]
    assert w.update([("235000001", 13.5)]) == []  # less than a metre deeper: no new line
    assert w.update([("235000001", 12.9)]) == [MarginCut(235000001, 12.9)]
    assert w.update([("235000001", 14.0)]) == []  # wider again, still cut: nothing new
    assert w.update([]) == [MarginRestored(235000001)]
    assert w.update([]) == []


def test_vessels_are_watched_apart() -> None:
    w = MarginWatch()
    assert w.update([("235000001", 12.0), ("ferry", 11.0)]) == [
        MarginCut(235000001, 12.0), MarginCut(-1, 11.0)]
    assert w.update([("ferry", 11.0)]) == [MarginRestored(235000001)]

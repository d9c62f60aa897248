"""The suite's heading-reversal count (issue target: at most 5 of more than 15 deg per
encounter), on synthetic truth states."""

from __future__ import annotations

from papf_companion.suite.score import heading_reversals


def states(headings_deg: list[float], speed_mps: float = 2.0) -> list[dict]:
    return [{"own": {"heading_deg": h % 360.0, "speed_mps": speed_mps}} for h in headings_deg]


def test_one_turn_is_no_reversal_and_a_swing_back_is() -> None:
    assert heading_reversals(states([0, 10, 20, 30, 40, 40, 40])) == 0
    assert heading_reversals(states([0, 20, 40, 40, 20, 0])) == 1  # out and back


def test_chatter_counts_every_swing_larger_than_the_threshold() -> None:
    zigzag = [0, 24] * 6  # the field reports' 0 <-> 24 deg flipping
    assert heading_reversals(states(zigzag)) == 10
    assert heading_reversals(states([0, 10] * 6)) == 0  # below 15 deg: not counted


def test_north_wraps_and_a_drifting_hull_is_ignored() -> None:
    assert heading_reversals(states([350, 355, 5, 15, 25])) == 0  # one turn across north
    assert heading_reversals(states([0, 90, 0, 90], speed_mps=0.1)) == 0

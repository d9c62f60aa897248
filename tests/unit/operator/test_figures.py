"""NAMED_VALUE_FLOAT figures: names fit, values are what they say, about 1 Hz."""

from __future__ import annotations

import math

import pytest

from papf_companion.operator.figures import (
    NAMES,
    NONE_VALUE,
    OTHER_STATUS,
    STATUS_CODES,
    EncounterFigure,
    FigureClock,
    figures,
)


def as_dict(values) -> dict[str, float]:
    return {v.name: v.value for v in values}


def test_names_fit_the_field() -> None:
    assert all(len(n) <= 10 and n.isascii() for n in NAMES)
    out = figures([], None, None, "ok")
    assert [v.name for v in out] == list(NAMES)


def test_closest_active_encounter_gives_cpa_and_its_tcpa() -> None:
    encs = [EncounterFigure(80.0, 30.0), EncounterFigure(35.5, 62.0),
            EncounterFigure(10.0, 5.0, active=False), EncounterFigure(math.nan, 1.0)]
    d = as_dict(figures(encs, 55.0, 410.0, "ok"))
    assert d == {"PAPF_CPA": 35.5, "PAPF_TCPA": 62.0, "PAPF_CLR": 55.0, "PAPF_GOAL": 410.0,
                 "PAPF_STAT": 0.0}


def test_nothing_to_show_is_minus_one_and_past_tcpa_is_zero() -> None:
    d = as_dict(figures([], math.inf, None, "stalled"))
    assert d["PAPF_CPA"] == d["PAPF_TCPA"] == d["PAPF_CLR"] == d["PAPF_GOAL"] == NONE_VALUE
    assert d["PAPF_STAT"] == STATUS_CODES["stalled"]
    assert as_dict(figures([EncounterFigure(20.0, -4.0)], 1.0, 1.0, "ok"))["PAPF_TCPA"] == 0.0
    assert as_dict(figures([], 1.0, 1.0, "something_new"))["PAPF_STAT"] == OTHER_STATUS


def test_status_codes_cover_the_planner_statuses() -> None:
    from papf_companion.planning import Status

    assert {s.value for s in Status} <= set(STATUS_CODES)
    assert len(set(STATUS_CODES.values())) == len(STATUS_CODES)


def test_clock_is_about_one_hertz_without_catching_up() -> None:
    clock = FigureClock(1.0)
    ticks = [t / 5 for t in range(0, 51)]  # a 5 Hz guidance loop for 10 s
    due = [t for t in ticks if clock.due(t)]
    assert due == pytest.approx([float(s) for s in range(11)])
    assert clock.due(100.0) and not clock.due(100.5) and clock.due(101.0)
    with pytest.raises(ValueError):
        FigureClock(0.0)

"""The core alone: its state changes go out as STATUSTEXT lines and its figures as
NAMED_VALUE_FLOAT, on the vehicle's clock; a mission whose count changes is downloaded again."""

from __future__ import annotations

import dataclasses
import itertools
from pathlib import Path

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from papf_companion.service.core import GuidanceCore
from tests.unit.service.test_guidance_core import Driver, _msg, heartbeat

MANUAL = 0


def texts(d: Driver) -> list[str]:
    return [m.text for m in d.sent("STATUSTEXT")]


def test_engaging_and_the_operator_taking_over_are_told(tmp_path: Path) -> None:
    d = Driver(tmp_path)
    d.start()
    d.sail(10)
    assert texts(d) == ["Engaged: GUIDED, goal 1/1"]
    assert d.logs("intent") == [{"severity": 5, "text": "Engaged: GUIDED, goal 1/1"}]
    d.give(heartbeat(MANUAL))
    assert texts(d)[-1] == "Yielded to MANUAL (operator)"


def test_the_operator_disarming_is_told_as_a_yield(tmp_path: Path) -> None:
    d = Driver(tmp_path)
    d.start()
    d.sail(10)
    d.give(heartbeat(armed=False))  # still GUIDED, disarmed by the operator
    assert [e["by"] for e in d.logs("armed") if e["armed"] is False] == ["operator"]
    assert texts(d)[-1] == "Yielded: disarmed (operator)"


def test_a_disarm_in_shadow_mode_is_not_told_as_a_yield(tmp_path: Path) -> None:
    d = Driver(tmp_path, shadow=True)
    d.start()
    d.sail(10)
    d.give(heartbeat(armed=False))
    assert texts(d) == ["Engaged: SHADOW, goal 1/1"]


def test_figures_come_once_a_vehicle_second_with_the_goal_distance(tmp_path: Path) -> None:
    d = Driver(tmp_path)
    d.start()
    d.sail(11)  # vehicle time 1.0 .. 3.0 s
    values = d.sent("NAMED_VALUE_FLOAT")
    names = [m.name for m in values]
    assert names == ["PAPF_CPA", "PAPF_TCPA", "PAPF_CLR", "PAPF_GOAL", "PAPF_STAT"] * 3
    times = sorted({m.time_boot_ms for m in values})
    assert [b - a for a, b in itertools.pairwise(times)] == [1000, 1000]
    goal = [m.value for m in values if m.name == "PAPF_GOAL"]
    assert 490.0 < goal[-1] < goal[0] <= 500.0
    assert [m.value for m in values if m.name == "PAPF_CPA"] == [-1.0] * 3  # no vessel


def test_shadow_mode_still_tells_the_operator(tmp_path: Path) -> None:
    d = Driver(tmp_path, shadow=True)
    d.start()
    d.sail(10)
    assert d.sent("SET_ATTITUDE_TARGET") == []
    assert texts(d) == ["Engaged: SHADOW, goal 1/1"]
    assert d.sent("NAMED_VALUE_FLOAT")


def test_a_mission_count_change_is_downloaded_again_and_told(tmp_path: Path) -> None:
    d = Driver(tmp_path)
    cfg = d.core.cfg
    d.core = GuidanceCore(dataclasses.replace(cfg, goals=dataclasses.replace(
        cfg.goals, source="mission")))
    d.core.transport_open = True
    d.start()
    assert [r["state"] for r in d.logs("mission")] == ["downloading"]  # at link-up
    d.give(_msg(mavlink.MAVLink_mission_count_message(1, 191, 0, 0)))  # an empty mission
    assert d.core.mission_watch.total == 0
    d.give(_msg(mavlink.MAVLink_mission_current_message(0, 0, 0, 0)))
    assert [r["state"] for r in d.logs("mission")][-1] == "downloaded"  # nothing new
    d.give(_msg(mavlink.MAVLink_mission_current_message(0, 2, 0, 0)))  # two uploaded
    assert [r["state"] for r in d.logs("mission")][-2:] == ["changed", "downloading"]
    assert "2 items (was 0)" in d.logs("mission")[-2]["reason"]
    assert d.sent("MISSION_REQUEST_LIST")
    assert texts(d)[-1] == "Mission changed: reloading"

"""The HOLD at the last goal with traffic about (sans-IO): a vessel whose course runs over the
goal is kept clear of first (told and logged), the HOLD follows once it no longer closes, or
at the configured bound; with nothing closing the HOLD comes at once, as it always did."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import pytest
from unit.service.test_core_keep_clear import MMSI, Driver
from unit.service.test_guidance_core import LAT0, LON0, heartbeat

from papf_companion.operator.intent import MAX_TEXT
from papf_companion.service.config import load_service_config
from papf_companion.service.core import GuidanceCore

GOAL_Y_M, RADIUS_M = 40.0, 5.0
SHIP_X0_M, SHIP_MPS = 234.0, 4.0
"""Westward on the goal's parallel at 4 m/s: over the goal (at 58.5 s) some 48 s after we
reach it, and far enough off while we sail to it that the seamanship layer does not give way
(starting 54 m further west, it does: the boat then passes astern and never meets it)."""


class GoalDriver(Driver):
    """Driver's boat, going north at 2 m/s to one goal 40 m ahead (the seamanship layer on)."""

    def __init__(self, tmp_path: Path, max_s: float = 120.0, *,
                 exit_when_done: bool = False) -> None:
        super().__init__(tmp_path)
        cfg = tmp_path / "service.yaml"
        cfg.write_text(f"""
origin: {{lat_deg: {LAT0}, lon_deg: {LON0}}}
goals: {{waypoints: [{{x_m: 0.0, y_m: {GOAL_Y_M}, acceptance_radius_m: {RADIUS_M}}}]}}
guidance: {{engagement: wait, last_goal_keep_clear_max_s: {max_s}}}
logs: {{tlog: false, events: false}}
""")
        self.core = GuidanceCore(load_service_config(cfg), exit_when_done=exit_when_done)
        self.core.transport_open = True
        self.outputs = [self.core.out.take()]

    def records(self, kind: str) -> list[dict[str, Any]]:
        """The `kind` records with their vehicle time."""
        return [{"t_s": r.t_s, **r.fields} for o in self.outputs for r in o.logs
                if r.kind == kind]

    def sail_to_goal(self) -> float:
        """Sail with the ship about until the goal is reached (or 60 s); the closest."""
        closest = math.inf
        while self.reached_s() is None and self.t_s < 60.0:
            closest = min(closest, self.sail_with_ship(1.0))
        return closest

    def ship_x_m(self) -> float:
        return SHIP_X0_M - SHIP_MPS * self.t_s

    def report_ship(self) -> None:
        self.vessel(self.ship_x_m(), GOAL_Y_M, math.pi, SHIP_MPS)

    def sail_with_ship(self, seconds: float) -> float:
        """Sail with the ship reported each second; the least centre distance to it."""
        closest = math.inf
        for _ in range(round(seconds)):
            self.report_ship()
            self.sail(1.0)
            closest = min(closest, math.hypot(self.ship_x_m() - self.east_m,
                                              GOAL_Y_M - self.north_m))
        return closest

    def reached_s(self) -> float | None:
        goals = self.core.goals.queue
        return goals.reached_at_s[0] if goals is not None and goals.reached_at_s else None


def test_a_vessel_closing_on_the_last_goal_is_kept_clear_of_before_the_hold(
        tmp_path: Path) -> None:
    d = GoalDriver(tmp_path)
    d.start()
    closest = d.sail_to_goal()
    reached = d.reached_s()
    assert reached is not None, "the goal was never reached: the test shows nothing"
    assert d.holds() == [] and not d.core.status.finished and d.core.status.engaged
    starts = [r for r in d.records("keep_clear") if r["state"] == "start"]
    assert len(starts) == 1 and starts[0]["t_s"] == reached
    assert starts[0]["status"] == "reached" and starts[0]["cause"] == "last goal reached"
    assert starts[0]["contacts"] == [str(MMSI)]
    assert starts[0]["reason"].startswith(f"goal reached with vessel {MMSI} closing at ")
    assert f"Goal reached: keep clear of {MMSI}, then HOLD" in d.texts()
    assert not any(t.startswith("Goal 1/1 reached") for t in d.texts())  # not "all done" yet
    sent = len(d.sent("SET_ATTITUDE_TARGET"))
    closest = min(closest, d.sail_with_ship(5.0))
    assert len(d.sent("SET_ATTITUDE_TARGET")) >= sent + 20  # still steering: 5 Hz
    # The ship goes on over the goal; the HOLD comes once stopping is clear of it.
    while not d.holds() and d.t_s < 200.0:
        closest = min(closest, d.sail_with_ship(1.0))
    assert len(d.holds()) == 1
    finished = d.records("finished")
    assert len(finished) == 1 and finished[0]["hold_reason"].startswith(
        f"last goal reached; clear of {MMSI} after ")
    hold_s = finished[0]["t_s"]
    assert 0.0 < finished[0]["kept_clear_s"] == pytest.approx(hold_s - reached, abs=0.25)
    requests = [r for r in d.records("request") if r.get("mode") == "HOLD"]
    assert [r["reason"] for r in requests] == [finished[0]["hold_reason"]]
    assert any(t.startswith(f"Clear of {MMSI} after ") and t.endswith("HOLD, all done")
               for t in d.texts())
    assert d.core.status.finished and not d.core.status.engaged
    closest = min(closest, d.sail_with_ship(60.0))  # stopped: the ship passes
    assert len(d.holds()) == 1
    # Its hull (30 x 8 m: 15.5 m) and the planner's 15 m margin are never reached.
    assert closest > 15.5 + 15.0, closest
    assert all(len(t) <= MAX_TEXT for t in d.texts())


def test_holding_at_once_at_the_goal_puts_the_boat_in_the_ship_s_path(tmp_path: Path) -> None:
    """The same water with the bound at 0 (the HOLD as it was): the ship runs it down."""
    d = GoalDriver(tmp_path, max_s=0.0)
    d.start()
    closest = d.sail_to_goal()
    assert d.reached_s() is not None and len(d.holds()) == 1
    assert d.records("keep_clear") == []
    closest = min(closest, d.sail_with_ship(60.0))
    # Stopped at the edge of the acceptance circle, 5 m off the ship's track: it passes
    # within half its beam (4 m) and our half length (1 m), plus a metre of 1 s sampling.
    assert closest < 6.0, closest


def test_keeping_clear_at_the_goal_is_bounded_by_the_config(tmp_path: Path) -> None:
    d = GoalDriver(tmp_path, max_s=3.0)
    d.start()
    d.sail_to_goal()
    reached = d.reached_s()
    assert reached is not None and d.holds() == []
    d.sail_with_ship(4.0)  # still closing: the bound, not the traffic, ends it
    assert len(d.holds()) == 1
    finished = d.records("finished")
    assert len(finished) == 1 and "(limit 3 s), holding" in finished[0]["hold_reason"]
    assert f"Limit 3s: HOLD with {MMSI} closing" in d.texts()


def test_with_nothing_closing_the_last_goal_holds_at_once(tmp_path: Path) -> None:
    d = GoalDriver(tmp_path)
    d.start()
    while d.reached_s() is None and d.t_s < 60.0:
        d.vessel(0.0, -300.0 - 2.0 * d.t_s, -math.pi / 2, 2.0)  # astern, opening
        d.sail(1.0)
    reached = d.reached_s()
    assert reached is not None and d.records("keep_clear") == []
    requests = [r for r in d.records("request") if r.get("mode") == "HOLD"]
    assert [(r["t_s"], r["reason"]) for r in requests] == [(reached, "last goal reached")]
    assert d.records("finished") == [{"t_s": reached, "goals_reached": 1}]
    assert "Goal 1/1 reached, all done" in d.texts()


def test_exit_when_done_waits_for_the_hold_after_keeping_clear(tmp_path: Path) -> None:
    d = GoalDriver(tmp_path, exit_when_done=True)
    d.start()
    d.sail_to_goal()
    assert d.reached_s() is not None and not d.core.stopping  # still keeping clear
    while not d.holds() and d.t_s < 200.0:
        d.sail_with_ship(1.0)
    assert d.core.stopping and d.records("stopping")[0]["reason"] == "goals done"
    assert d.records("stopping")[0]["t_s"] == d.records("finished")[0]["t_s"]


def test_the_operator_taking_the_boat_ends_keeping_clear_without_a_hold(
        tmp_path: Path) -> None:
    d = GoalDriver(tmp_path)
    d.start()
    d.sail_to_goal()
    assert d.reached_s() is not None and d.holds() == []
    d.t_s += 0.2
    d.give(heartbeat(mode=0))  # MANUAL: the operator's
    d.give(d.position())
    d.outputs.append(d.core.tick(d.time()))
    assert d.holds() == [] and d.core.status.finished
    assert [r["state"] for r in d.records("keep_clear")] == ["start", "end"]
    assert d.records("keep_clear")[-1]["reason"] == "steering stopped: mode MANUAL"


def test_stale_data_while_keeping_clear_at_the_goal_holds_at_once(tmp_path: Path) -> None:
    d = GoalDriver(tmp_path)
    d.start()
    d.sail_to_goal()
    assert d.reached_s() is not None and d.holds() == []
    d.t_s += 5.0  # positions stop: no manoeuvre on stale data
    d.give(heartbeat())
    d.outputs.append(d.core.tick(d.time()))
    fails = [r for r in d.records("failsafe") if r["state"] == "start"]
    assert len(fails) == 1 and "stale" in fails[0]["reason"]
    assert len(d.holds()) == 1

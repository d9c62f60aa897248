"""The demo's report: summary.json fields from truth and logs, and the figure's frame and title.

A synthetic run: the own ship goes north along x = 0 at 1 m/s for 100 s (hull 2 x 1 m, heading
north), past a 2 m square rock to the east, meets a vessel coming south 20 m to the east, while
another vessel crosses 1900 m further north on a 6 km route. Expected values follow from the
geometry by hand, not from the code under test.
"""

from __future__ import annotations

import itertools
import math
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import matplotlib.pyplot as plt
import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink
from shapely.geometry import Polygon, box

from papf_companion.demo.plot import track_figure
from papf_companion.demo.summary import (
    Geometry,
    VesselHull,
    guided_timeouts_from_tlog,
    summarize,
)
from papf_companion.mavlink.tlog import TlogWriter

ROCK = box(10.0, 60.0, 12.0, 62.0)
NEAR, FAR = 235000010, 235000020
GOAL = {"x_m": 0.0, "y_m": 120.0, "acceptance_radius_m": 5.0}
GEO = Geometry(own_length_m=2.0, own_beam_m=1.0, obstacles=(("rock", ROCK),),
               vessels={NEAR: VesselHull("NEAR ONE", 10.0, 2.0),
                        FAR: VesselHull("FAR AWAY", 30.0, 8.0)},
               state_rate_hz=2.0, check_rate_hz=10.0, exact_within_m=50.0)


def _states(duration_s: float = 100.0) -> list[dict[str, Any]]:
    out = []
    for i in range(int(duration_s * 2) + 1):
        t = i / 2.0
        out.append({"t_s": t,
                    "own": {"x_m": 0.0, "y_m": t, "heading_deg": 0.0, "speed_mps": 1.0},
                    "vessels": [
                        {"mmsi": NEAR, "x_m": 20.0, "y_m": 200.0 - 2.0 * t,
                         "heading_deg": 180.0, "speed_mps": 2.0},
                        {"mmsi": FAR, "x_m": -3000.0 + 60.0 * t, "y_m": 2000.0,
                         "heading_deg": 90.0, "speed_mps": 60.0}]})
    return out


def _status(**kw: Any) -> SimpleNamespace:
    base = {"goals_total": 1, "goals_reached": 0, "finished": False, "t_s": 100.0,
            "failsafe_events": [], "cycles": 500}
    return SimpleNamespace(**{**base, **kw})


def _truth(events: list[dict[str, Any]] | None = None) -> dict[str, Any]:
    events = events or []
    return {"collisions": sum(e["event"] == "collision" for e in events),
            "near_misses": sum(e["event"] == "near_miss" for e in events), "near_miss_m": 5.0,
            "min_distance_m": {"obstacle:rock": 9.5, f"vessel:{NEAR}": 18.5,
                               f"vessel:{FAR}": 1890.0}, "events": events}


def _summary(status: SimpleNamespace | None = None, events: list[dict[str, Any]] | None = None,
             truth: dict[str, Any] | None = None, states: list[dict[str, Any]] | None = None,
             timeouts: list[float] | None = None, max_sim_s: float = 1500.0) -> dict[str, Any]:
    return summarize(status or _status(), _truth() if truth is None else truth,
                     _states() if states is None else states, GEO, [GOAL], events or [],
                     timeouts, scenario="synthetic.yaml", max_sim_s=max_sim_s, speedup=20.0,
                     wall_s=5.0)


def test_final_distance_is_from_the_true_final_position_to_the_goal() -> None:
    s = _summary()
    assert s["final_goal_index"] == 0
    assert s["final_goal_distance_m"] == pytest.approx(20.0)  # at (0, 100), goal at (0, 120)
    assert s["distance_m"] == pytest.approx(100.0)


def test_min_distance_times_are_when_the_hulls_are_closest() -> None:
    s = _summary()
    # The rock is 10 m east of the track centreline; the hull's side is 0.5 m east of it. The
    # gap is 9.5 m while the hull (y +- 1 m) overlaps the rock's y range 60-62: t in [59, 63].
    rock = s["closest_approaches"]["obstacle:rock"]
    assert rock["distance_m"] == pytest.approx(9.5)
    assert 59.0 <= s["min_clearance_t_s"]["rock"] <= 63.0
    assert rock["own_xy_m"][0] == pytest.approx(0.5) and rock["other_xy_m"][0] == pytest.approx(10)
    # NEAR's hull is x 19-21; the gap is 18.5 m while the hulls overlap along y:
    # t + 1 >= 195 - 2t and t - 1 <= 205 - 2t, i.e. t in [64.67, 68.67]. Centre to centre the
    # minimum would be 20 m at t = 66.67: the figure is hull to hull.
    near = s["closest_approaches"][f"vessel:{NEAR}"]
    assert near["distance_m"] == pytest.approx(18.5)
    assert near["name"] == "NEAR ONE"
    assert 64.6 <= s["min_vessel_distance_t_s"][str(NEAR)] <= 68.7
    # FAR, at (-3000 + 60 t, 2000), is nearest the own ship at (0, t) when the centre
    # distance stops shrinking: 60 (60 t - 3000) = 2000 - t, t = 182000 / 3601 = 50.5 s.
    assert s["min_vessel_distance_t_s"][str(FAR)] == pytest.approx(182000 / 3601, abs=0.6)
    assert "hull" in s["distance_basis"] and "outline" in s["distance_basis"]


def test_existing_keys_stay_and_come_from_truth() -> None:
    s = _summary()
    assert s["min_clearance_m"] == {"rock": 9.5}
    assert s["min_vessel_distance_m"] == {str(NEAR): 18.5, str(FAR): 1890.0}
    for key in ("scenario", "goals_total", "goals_reached", "finished", "time_s", "collisions",
                "near_misses", "near_miss_m", "failsafe_events", "truth_events", "speedup",
                "wall_s", "service_cycles"):
        assert key in s, key


def test_keepup_and_behind_events_are_copied_or_absent() -> None:
    keepup = {"t_s": 100.2, "wall_time_s": 1.0, "event": "keepup", "cycles": 500,
              "targets_sent": 480, "telemetry_age_s": {"max": 0.3, "p50": 0.01, "p99": 0.2},
              "target_interval_s": {"max": 0.9, "p50": 0.2, "p99": 0.4}, "late_cycles": 3,
              "target_gaps": 1, "limit_telemetry_age_s": 0.5, "limit_target_interval_s": 1.0}
    behind = [{"t_s": t, "event": "behind", "what": "telemetry_age", "value_s": 0.7,
               "limit_s": 0.5} for t in (30.0, 31.0)]
    s = _summary(events=[*behind, keepup])
    assert s["keepup"]["telemetry_age_s"] == keepup["telemetry_age_s"]
    assert s["keepup"]["late_cycles"] == 3 and "event" not in s["keepup"]
    assert s["behind_events"] == 2
    empty = _summary()
    assert empty["keepup"] is None and empty["behind_events"] == 0


def test_failure_reasons_say_why() -> None:
    collided = _summary(truth=_truth([{"t_s": 66.5, "event": "collision",
                                       "with": f"vessel:{NEAR}", "distance_m": 0.0}]),
                        status=_status(t_s=100.0), max_sim_s=100.0, timeouts=[40.0, 41.0],
                        events=[{"t_s": 50.0, "event": "behind", "what": "x", "value_s": 1.0,
                                 "limit_s": 0.5}])
    text = " | ".join(collided["failure_reasons"])
    assert not collided["ok"]
    assert "collision with NEAR ONE" in text and "66 s" in text
    assert "goal not reached" in text and "final distance 20 m" in text
    assert "timed out at --max-sim-s 100 s" in text
    assert "stopped 2x" in text and "behind 1x" in text
    reached = _summary(status=_status(goals_reached=1, finished=True),
                       states=_states(120.0))
    assert reached["ok"] and reached["failure_reasons"] == []
    assert reached["final_goal_distance_m"] == pytest.approx(0.0)


def _frame(mav: Any, msg: Any) -> bytes:
    return bytes(msg.pack(mav))


def test_guided_timeouts_are_counted_from_the_vehicle_tlog(tmp_path: Path) -> None:
    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    epoch_s = 1_700_000_000.0
    path = tmp_path / "vehicle.tlog"
    stops_s = [30.0, 45.5]
    with TlogWriter(path) as tlog:
        for i in range(0, 120):
            t = i * 0.5
            tlog.write(_frame(mav, mavlink.MAVLink_global_position_int_message(
                int(t * 1000), 507800000, -12000000, 0, 0, 0, 0, 0, 0)), epoch_s + t)
            if t in stops_s:
                tlog.write(_frame(mav, mavlink.MAVLink_statustext_message(
                    4, b"target not received last 1.5secs, stopping")), epoch_s + t)
            if t == 20.0:
                tlog.write(_frame(mav, mavlink.MAVLink_statustext_message(
                    6, b"EKF3 IMU0 is using GPS")), epoch_s + t)
    found = guided_timeouts_from_tlog(path)
    assert found is not None and len(found) == len(stops_s)
    for got, want in zip(found, stops_s, strict=True):
        assert got == pytest.approx(want, abs=0.01)
    assert guided_timeouts_from_tlog(tmp_path / "missing.tlog") is None


def _cfg() -> SimpleNamespace:
    return SimpleNamespace(chart=SimpleNamespace(names=("rock", "far_island"),
                                                 polygons=(ROCK, box(5000, 5000, 5100, 5100)),
                                                 margin_m=2.0))


def test_the_figure_frames_the_voyage_not_a_far_vessel_route() -> None:
    states = _states()
    s = _summary(states=states)
    fig = track_figure("synthetic", states, _cfg(), s)
    try:
        ax = fig.axes[0]
        (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
        own = [(st["own"]["x_m"], st["own"]["y_m"]) for st in states]
        assert all(x0 < x < x1 and y0 < y < y1 for x, y in own)
        assert y0 < GOAL["y_m"] + GOAL["acceptance_radius_m"] < y1
        minx, miny, maxx, maxy = ROCK.bounds
        assert x0 < minx and maxx < x1 and y0 < miny and maxy < y1
        # FAR's route spans x -3000..3000 at y = 2000, the far island is at 5000: both outside
        assert y1 < 2000.0 and x1 - x0 < 1000.0 and x1 < 5000.0
    finally:
        plt.close(fig)


def _title(fig: Any) -> str:
    return " ".join(t.get_text() for t in fig.texts if t.get_gid() == "title")


def test_the_title_of_a_failed_run_says_why() -> None:
    states = _states()
    failed = _summary(states=states, truth=_truth([{"t_s": 66.5, "event": "collision",
                                                    "with": f"vessel:{NEAR}",
                                                    "distance_m": 0.0}]))
    fig = track_figure("synthetic", states, _cfg(), failed)
    try:
        title = _title(fig)
        assert "FAILED" in title
        assert "collision with NEAR ONE" in title
        assert "final distance 20 m" in title
    finally:
        plt.close(fig)
    ok = _summary(states=_states(120.0), status=_status(goals_reached=1, finished=True))
    fig = track_figure("synthetic", _states(120.0), _cfg(), ok)
    try:
        assert "OK" in _title(fig) and "FAILED" not in _title(fig)
    finally:
        plt.close(fig)


def test_a_run_without_truth_still_gets_a_figure_that_says_so() -> None:
    s = _summary(states=[], truth={})
    assert s["final_goal_distance_m"] is None and s["collisions"] == -1
    fig = track_figure("empty", [], _cfg(), s)
    try:
        assert "no truth summary" in _title(fig) and "goal not reached" in _title(fig)
    finally:
        plt.close(fig)


def test_time_labels_never_overlap_on_a_track_that_circles() -> None:
    # Ten laps of a 30 m circle: every lap passes the same points, so labels placed by time
    # alone would be drawn on top of each other.
    states = []
    for i in range(1200):
        t = i / 2.0
        a = 2.0 * math.pi * t / 60.0
        states.append({"t_s": t, "own": {"x_m": 30.0 * math.cos(a), "y_m": 30.0 * math.sin(a),
                                         "heading_deg": 0.0}, "vessels": []})
    s = _summary(states=states, status=_status(t_s=600.0))
    fig = track_figure("circles", states, _cfg(), s)
    try:
        renderer = fig.canvas.get_renderer()
        boxes = [t.get_window_extent(renderer) for t in fig.axes[0].texts
                 if t.get_gid() == "time"]
        assert len(boxes) >= 5
        for a, b in itertools.combinations(boxes, 2):
            assert not a.overlaps(b)
    finally:
        plt.close(fig)


def test_closest_approach_of_a_point_obstacle_is_hull_to_outline() -> None:
    # A triangle pointing at the track: the nearest outline point is its apex, 9.5 m from the
    # hull's side (10 m from the centreline), whichever state is closest.
    tri = Polygon([(10.0, 50.0), (20.0, 45.0), (20.0, 55.0)])
    geo = Geometry(own_length_m=2.0, own_beam_m=1.0, obstacles=(("tri", tri),), vessels={},
                   state_rate_hz=2.0, check_rate_hz=10.0, exact_within_m=50.0)
    s = summarize(_status(), _truth(), _states(), geo, [GOAL], [], None, scenario="x",
                  max_sim_s=1500.0, speedup=1.0, wall_s=1.0)
    a = s["closest_approaches"]["obstacle:tri"]
    assert a["distance_m"] == pytest.approx(9.5)
    assert a["other_xy_m"] == pytest.approx([10.0, 50.0])
    assert 49.0 <= a["t_s"] <= 51.0
    assert s["guided_timeouts"] is None

"""Ground truth: hull geometry, collisions, near misses, minimum distances, the log."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
from shapely.geometry import Point, box

from sitl_boat.dynamics import BoatState
from sitl_boat.geodesy import LocalFrame
from sitl_boat.traffic import Vessel, VesselSpec
from sitl_boat.truth import (
    Obstacle,
    TruthConfig,
    TruthLogWriter,
    TruthTracker,
    hull_polygon,
)

FRAME = LocalFrame(50.78, -1.2, 0.0)


def tracker(obstacles: list[Obstacle], near_miss_m: float = 5.0) -> TruthTracker:
    return TruthTracker(obstacles, own_length_m=2.0, own_beam_m=1.0, frame=FRAME,
                        config=TruthConfig(near_miss_m=near_miss_m))


def test_hull_polygon_is_aligned_with_heading() -> None:
    north = hull_polygon(0.0, 0.0, 0.0, 4.0, 2.0).bounds
    assert north == pytest.approx((-1.0, -2.0, 1.0, 2.0))
    east = hull_polygon(0.0, 0.0, math.pi / 2, 4.0, 2.0).bounds
    assert east == pytest.approx((-2.0, -1.0, 2.0, 1.0))


def test_approach_gives_one_near_miss_then_one_collision() -> None:
    rock = Obstacle("rock", box(-5.0, 50.0, 5.0, 60.0))
    tr = tracker([rock])
    events = []
    for i in range(100):  # own ship moves north from y = 0 to y = 49.5 (bow reaches 50.5)
        y = i * 0.5
        events += tr.check(i * 0.1, 0.0, y, 0.0, [])
    kinds = [e["event"] for e in events]
    assert kinds == ["near_miss", "collision"]
    assert events[0]["with"] == "obstacle:rock"
    assert events[0]["distance_m"] <= 5.0
    assert events[1]["distance_m"] == 0.0
    assert tr.summary()["min_distance_m"]["obstacle:rock"] == 0.0
    assert (tr.collisions, tr.near_misses) == (1, 1)


def test_passing_clear_logs_nothing_and_records_the_exact_minimum() -> None:
    tr = tracker([Obstacle("buoy", Point(20.0, 50.0).buffer(2.0, quad_segs=64))])
    for i in range(200):
        tr.check(i * 0.1, 0.0, i * 0.5, 0.0, [])
    assert tr.events == []
    # Closest approach: hull side at x = 0.5, buoy edge at x = 18.
    assert tr.min_distances_m()["obstacle:buoy"] == pytest.approx(17.5, abs=0.01)


def test_reentry_after_leaving_logs_again_but_lingering_does_not() -> None:
    tr = tracker([Obstacle("wall", box(10.0, -100.0, 11.0, 100.0))], near_miss_m=5.0)
    xs = [0.0, 6.0, 6.0, 6.0, 5.9, 0.0, 6.0]  # 6.0 -> hull edge 3.5 m from the wall
    kinds = [e["event"] for i, x in enumerate(xs) for e in tr.check(i * 0.1, x, 0.0, 0.0, [])]
    assert kinds == ["near_miss", "near_miss"]


def test_vessel_hull_collision() -> None:
    spec = VesselSpec(mmsi=123456789, name="V", length_m=10.0, beam_m=4.0, speed_mps=0.0,
                      start_xy_m=(0.0, 20.0), course_rad=math.pi / 2)  # lying east-west
    vessel = Vessel(spec)
    tr = tracker([])
    events = []
    for i in range(40):
        events += tr.check(i * 0.1, 0.0, i * 0.5, 0.0, [vessel])
    assert [e["event"] for e in events] == ["near_miss", "collision"]
    assert events[1]["with"] == "vessel:123456789"
    assert tr.min_distances_m()["vessel:123456789"] == 0.0


def test_far_targets_keep_a_lower_bound_not_an_overestimate() -> None:
    tr = tracker([Obstacle("far", box(500.0, 0.0, 510.0, 10.0))])
    tr.check(0.0, 0.0, 5.0, 0.0, [])
    exact = 500.0 - 0.5
    assert tr.min_distances_m()["obstacle:far"] <= exact
    assert tr.min_distances_m()["obstacle:far"] > exact - 2.0


def test_update_logs_at_the_configured_rate_and_writer_emits_json_lines(tmp_path: Path) -> None:
    tr = TruthTracker([], 2.0, 1.0, FRAME, TruthConfig(rate_hz=2.0))
    for i in range(0, 501):  # 10 s at 50 Hz
        t = round(i * 0.02, 9)
        tr.update(t, BoatState(y_north_m=t, vel_north_mps=1.0), [])
    states = [r for r in tr.records if "own" in r]
    assert [r["t_s"] for r in states] == pytest.approx([0.5 * k for k in range(21)])
    rec = states[4]
    assert set(rec["own"]) >= {"x_m", "y_m", "lat_deg", "lon_deg", "heading_deg", "speed_mps"}
    assert rec["own"]["y_m"] == pytest.approx(2.0)
    path = tmp_path / "truth.jsonl"
    with TruthLogWriter(path) as w:
        w.write(tr.take_records())
    lines = path.read_text().splitlines()
    assert len(lines) == 21
    assert json.loads(lines[2])["t_s"] == 1.0
    assert tr.records == []

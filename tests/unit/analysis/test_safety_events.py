"""Clearances, CPA, collisions and near misses; AIS contacts; the event log reader."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink
from shapely.geometry import Polygon

from papf_companion.analysis.errors import LogError
from papf_companion.analysis.events import read_events
from papf_companion.analysis.safety import (
    contact_encounter,
    episodes,
    obstacle_clearances,
)
from papf_companion.analysis.traffic import ais_contacts
from papf_companion.geodesy import LocalFrame

FRAME = LocalFrame(50.0, -1.0)
SQUARE = Polygon([(10, -5), (20, -5), (20, 5), (10, 5)])


def test_episodes() -> None:
    assert episodes(np.array([0, 1, 1, 0, 1, 0, 0, 1], dtype=bool)) == [(1, 2), (4, 4), (7, 7)]
    assert episodes(np.zeros(4, dtype=bool)) == []


def test_clearance_of_a_track_passing_beside_an_obstacle() -> None:
    x = np.linspace(0.0, 30.0, 31)
    xy = np.column_stack((x, np.full_like(x, 8.0)))  # 3 m north of the square, twice
    xy = np.vstack((xy, xy[::-1]))
    t = np.arange(len(xy), dtype=float)
    [doc] = obstacle_clearances(xy, t, ["rock"], [SQUARE], 5.0, FRAME)
    assert doc["min_clearance_m"] == pytest.approx(3.0)
    assert doc["collisions"] == 0
    assert doc["near_misses"] == 2  # past it and back again: two stretches under 5 m
    lat, lon = doc["at"]["lat_deg"], doc["at"]["lon_deg"]
    x_at, y_at = FRAME.to_local(lat, lon)
    assert y_at == pytest.approx(8.0, abs=1e-6) and 10.0 - 1e-6 <= x_at <= 20.0 + 1e-6


def test_a_corner_cut_between_two_fixes_is_a_collision() -> None:
    xy = np.array([[5.0, 12.0], [25.0, -12.0], [40.0, -12.0], [40.0, 12.0], [15.0, 0.0]])
    [doc] = obstacle_clearances(xy, np.arange(5.0), ["rock"], [SQUARE], 5.0, FRAME)
    assert doc["min_clearance_m"] == 0.0
    assert doc["collisions"] == 2  # crossing through, and the last leg ending inside
    assert doc["near_misses"] == 0


def _contact_msgs(t_s: np.ndarray, xy: np.ndarray, mmsi: int = 235000001):
    lat, lon = FRAME.to_geodetic_arrays(xy[:, 0], xy[:, 1])
    flags = mavlink.AIS_FLAGS_VALID_VELOCITY | mavlink.AIS_FLAGS_VALID_COG
    return [mavlink.MAVLink_ais_vessel_message(
        mmsi, round(a * 1e7), round(o * 1e7), 27000, 27000, 250, 0, 0, 37, 0, 0, 0, 0,
        b"X1", b"CROSSER", 0, flags) for a, o in zip(lat, lon, strict=True)]


def test_cpa_of_two_crossing_straight_tracks() -> None:
    # Own ship north at 2 m/s from (0, -100); contact west at 2.5 m/s from (150, 20): both on
    # straight lines, so the CPA has a closed form.
    t = np.arange(0.0, 120.0, 0.5)
    own = np.column_stack((np.zeros_like(t), -100.0 + 2.0 * t))
    rep_t = np.arange(0.0, 120.0, 10.0)
    rep = np.column_stack((150.0 - 2.5 * rep_t, np.full_like(rep_t, 20.0)))
    [contact] = ais_contacts(_contact_msgs(rep_t, rep), rep_t)
    assert contact.name == "CROSSER" and contact.t_s.size == len(rep_t)
    assert contact.sog_mps[0] == pytest.approx(2.5)
    assert math.cos(contact.cog_enu_rad[0]) == pytest.approx(-1.0)  # COG 270 = west
    doc = contact_encounter(contact, own, t, 5.0, FRAME)
    # relative position p0 = (150, 120), relative velocity v = (-2.5, -2)
    p0, v = np.array([150.0, 120.0]), np.array([-2.5, -2.0])
    tc = -p0 @ v / (v @ v)
    expected = float(np.linalg.norm(p0 + v * tc))
    assert doc["cpa"]["distance_m"] == pytest.approx(expected, abs=0.5)
    assert doc["cpa"]["t_s"] == pytest.approx(tc, abs=0.5)
    assert doc["min_distance_m"] >= doc["cpa"]["distance_m"] - 1e-6
    assert doc["reports"] == len(rep_t)


def test_contact_near_miss_and_bad_reports() -> None:
    t = np.arange(0.0, 60.0, 1.0)
    own = np.column_stack((np.zeros_like(t), np.zeros_like(t)))
    rep_t = np.arange(0.0, 60.0, 5.0)
    rep = np.column_stack((-30.0 + 1.0 * rep_t, np.full_like(rep_t, 2.0)))
    msgs = _contact_msgs(rep_t, rep)
    bad = mavlink.MAVLink_ais_vessel_message(235000001, 910000000, 1810000000, 0, 0, 0, 0, 0,
                                             0, 0, 0, 0, 0, b"", b"", 0, 0)
    [contact] = ais_contacts([*msgs, bad], np.append(rep_t, 61.0))
    assert contact.rejected == 1
    doc = contact_encounter(contact, own, t, 5.0, FRAME)
    assert doc["cpa"]["distance_m"] == pytest.approx(2.0, abs=0.02)
    assert doc["near_misses"] == 1 and doc["collisions"] == 0


def _events(tmp_path: Path, lines: list[str]) -> Path:
    path = tmp_path / "events.jsonl"
    path.write_text("\n".join(lines) + "\n")
    return path


def test_event_log_kinds_and_bad_lines(tmp_path: Path) -> None:
    ring = [[50.0, -1.0], [50.0, -0.999], [50.001, -0.999]]
    lines = [
        json.dumps({"t_s": 1.0, "wall_time_s": 1e9, "event": "start",
                    "origin": {"lat_deg": 50.0, "lon_deg": -1.0}}),
        json.dumps({"t_s": 1.0, "event": "chart", "safety_margin_m": 4.0,
                    "obstacles": [{"name": "rock", "polygon_ll": ring},
                                  {"name": "bad", "polygon_ll": [[1, 2]]}]}),
        json.dumps({"t_s": 2.0, "event": "contact", "mmsi": 7, "name": "TUG",
                    "lat_deg": 50.001, "lon_deg": -1.0, "cpa_m": 40.0, "tcpa_s": 12.0}),
        json.dumps({"t_s": 3.0, "event": "contact", "mmsi": 7, "lat_deg": 50.0011,
                    "lon_deg": -1.0, "cpa_m": 25.0, "tcpa_s": 5.0}),
        json.dumps({"t_s": 4.0, "event": "contact", "mmsi": 7, "cpa_m": 1.0, "tcpa_s": -3.0}),
        json.dumps({"t_s": 5.0, "event": "plan", "status": "ok"}),
        json.dumps({"t_s": 6.0, "event": "failsafe", "state": "start", "reason": "link lost",
                    "action": "hold"}),
        json.dumps({"t_s": 7.0, "event": "some_future_kind", "x": 1}),
        "{not json",
        "[1, 2]",
        json.dumps({"t_s": 8.0}),
        "",
    ]
    ev = read_events(_events(tmp_path, lines))
    assert ev.lines == 11
    assert ev.origin == (50.0, -1.0)
    assert [name for name, _ in ev.obstacles] == ["rock"]
    assert ev.safety_margin_m == 4.0
    assert ev.contacts[7] == [(2.0, 50.001, -1.0), (3.0, 50.0011, -1.0)]
    assert ev.predicted_cpa[7] == (25.0, 3.0)  # TCPA < 0 is in the past: not a prediction
    assert ev.plan_status["ok"] == 1
    assert ev.failsafes == [{"t_s": 6.0, "state": "start", "reason": "link lost",
                             "action": "hold"}]
    assert ev.kinds["some_future_kind"] == 1
    assert ev.problem_count == 4  # the bad obstacle, not JSON, not an object, no kind
    assert any("line 9" in p for p in ev.problems)


def test_missing_event_log_is_an_error(tmp_path: Path) -> None:
    with pytest.raises(LogError, match="no such event log"):
        read_events(tmp_path / "missing.jsonl")

"""The analysis of every real log, checked against pymavlink's reading and the logs' README."""

from __future__ import annotations

import itertools
import math
from collections import Counter
from typing import Any

import numpy as np
import pytest
from pymavlink import mavutil
from unit.analysis.logbuild import SHARED_LOGS, TLOG_DIR

from papf_companion.analysis.summary import WANTED_TYPES, Analysis, analyze
from papf_companion.analysis.tlog import read_tlog

BOAT = "ardurover_boat_guided_ais.tlog"
ROVER = "rover_sitl_autotest.tlog"
COPTER = "copter_real_flight.tlog"
SUB_SMALL = "ardusub_small.tlog"
SUB_NO_GPS = "ardusub_bad_checksums.tlog"
_CACHE: dict[str, Analysis] = {}


def _analysis(name: str) -> Analysis:
    if name not in _CACHE:
        _CACHE[name] = analyze(read_tlog(TLOG_DIR / name, WANTED_TYPES), file_name=name)
    return _CACHE[name]


def _vehicle_msgs(ref: Any, kind: str) -> list[Any]:
    return [m for m in ref.of(kind) if (m.get_srcSystem(), m.get_srcComponent()) == (1, 1)]


def _haversine_m(lat: np.ndarray, lon: np.ndarray) -> np.ndarray:
    p, q = np.radians(lat), np.radians(lon)
    a = np.sin(np.diff(p) / 2) ** 2 + np.cos(p[:-1]) * np.cos(p[1:]) * np.sin(np.diff(q) / 2) ** 2
    return 2 * 6_371_008.8 * np.arcsin(np.sqrt(a))


@pytest.mark.parametrize(("name", "vehicle_type", "firmware"), [
    (BOAT, "SURFACE_BOAT", ("ArduRover", "4.7.0")),
    (ROVER, "SURFACE_BOAT", (None, "4.7.0")),
    (COPTER, "QUADROTOR", None),
    (SUB_SMALL, "SUBMARINE", ("ArduSub", "4.1.1")),
    (SUB_NO_GPS, "SUBMARINE", ("ArduSub", "4.1.0")),
])
def test_vehicle_and_firmware(name: str, vehicle_type: str, firmware: Any, reference) -> None:
    s = _analysis(name).summary
    ref = reference(name)
    autopilot_types = Counter(m.type for m in _vehicle_msgs(ref, "HEARTBEAT"))
    assert s["vehicle"]["type_id"] == autopilot_types.most_common(1)[0][0]
    assert s["vehicle"]["type"] == vehicle_type
    assert s["vehicle"]["autopilot"] == "ARDUPILOTMEGA"
    assert s["vehicle"]["heartbeats"] == sum(autopilot_types.values())
    if firmware is None:
        assert s["firmware"] is None
    else:
        assert (s["firmware"]["name"], s["firmware"]["version"]) == firmware


@pytest.mark.parametrize("name", SHARED_LOGS)
def test_counts_bad_data_and_statustexts(name: str, reference) -> None:
    s = _analysis(name).summary
    ref = reference(name)
    assert s["message_counts"] == dict(ref.counts)
    assert s["log"]["messages"] == sum(ref.counts.values())
    assert s["bad_data"]["total"] == sum(ref.bad_reasons.values())
    assert s["statustexts"]["count"] == ref.counts["STATUSTEXT"]
    assert [i["text"] for i in s["statustexts"]["items"]] == [m.text for m in ref.of("STATUSTEXT")]
    stamps = [m._timestamp for m in ref.of("HEARTBEAT")]
    assert s["log"]["wall_duration_s"] <= max(stamps) - min(stamps) + 60.0


@pytest.mark.parametrize("name", SHARED_LOGS)
def test_mode_timeline_follows_the_heartbeats(name: str, reference) -> None:
    s = _analysis(name).summary
    names = [mavutil.mode_string_v10(m) for m in _vehicle_msgs(reference(name), "HEARTBEAT")]
    changes = [n for i, n in enumerate(names) if i == 0 or n != names[i - 1]]
    assert [m["mode"] for m in s["modes"]] == changes
    spans = s["modes"]
    assert all(a["end_t_s"] == b["start_t_s"] for a, b in itertools.pairwise(spans))
    assert sum(s["time_in_mode_s"].values()) == pytest.approx(
        spans[-1]["end_t_s"] - spans[0]["start_t_s"])


def test_boat_modes_guided_and_timeout() -> None:
    s = _analysis(BOAT).summary
    assert [m["mode"] for m in s["modes"]] == ["INITIALISING", "MANUAL", "HOLD", "GUIDED", "HOLD"]
    assert len(s["guided_timeouts"]) == 1
    assert "target not received" in s["guided_timeouts"][0]["text"]
    g = s["guided"]
    assert g["source"] == "targets" and g["wp_speed_mps"] == 5.0
    assert g["targets_by_type"] == {"SET_ATTITUDE_TARGET": 154,
                                    "SET_POSITION_TARGET_GLOBAL_INT": 113}
    assert g["heading"]["error"]["p95_abs_deg"] < 20.0
    assert g["speed"]["error"]["p95_abs_mps"] < 0.5
    assert g["heading"]["response"]["steps"] >= 2
    # SITL ran at 10x: vehicle time against the tlog's wall clock (README)
    assert s["log"]["vehicle_per_wall"] == pytest.approx(10.0, rel=0.05)


@pytest.mark.parametrize(("name", "readme_m"), [(BOAT, 155.0), (ROVER, 490.0), (COPTER, None),
                                                (SUB_SMALL, None)])
def test_distance_and_speed(name: str, readme_m: float | None, reference) -> None:
    s = _analysis(name).summary["travel"]
    gpi = [m for m in _vehicle_msgs(reference(name), "GLOBAL_POSITION_INT")
           if (m.lat, m.lon) != (0, 0)]
    lat = np.array([m.lat for m in gpi]) * 1e-7
    lon = np.array([m.lon for m in gpi]) * 1e-7
    assert s["positions"] == len(gpi)
    assert s["distance_m"] == pytest.approx(float(_haversine_m(lat, lon).sum()), rel=0.005)
    if readme_m is not None:
        assert s["distance_m"] == pytest.approx(readme_m, rel=0.05)
    speeds = [math.hypot(m.vx, m.vy) / 100.0 for m in gpi]
    assert s["speed"]["max_mps"] == pytest.approx(max(speeds))
    assert s["speed"]["mean_mps"] == pytest.approx(float(np.mean(speeds)))


@pytest.mark.parametrize("name", SHARED_LOGS)
def test_gps_fix_spans_follow_gps_raw_int(name: str, reference) -> None:
    fixes = [m.fix_type for m in _vehicle_msgs(reference(name), "GPS_RAW_INT")]
    changes = [f for i, f in enumerate(fixes) if i == 0 or f != fixes[i - 1]]
    spans = _analysis(name).summary["gps"]["fix_spans"]
    assert [s["fix_type"] for s in spans] == changes
    assert sum(_analysis(name).summary["gps"]["time_share_by_fix"].values()) == pytest.approx(1.0)


def test_no_gps_log_has_no_track_but_the_rest() -> None:
    a = _analysis(SUB_NO_GPS)
    s = a.summary
    kinds = {p["kind"] for p in s["problems"]}
    assert {"no_position", "bad_crc"} <= kinds
    assert s["travel"]["distance_m"] is None and a.track is not None and len(a.track) == 0
    assert s["modes"] and s["gps"]["first_3d_fix_t_s"] is None


def test_copter_link_gaps_reboot_and_truncation(reference) -> None:
    s = _analysis(COPTER).summary
    wall = np.array([m._timestamp for m in _vehicle_msgs(reference(COPTER), "HEARTBEAT")])
    d = np.diff(wall)
    expected = d[d > np.median(d) + 1.0]
    assert [g["wall_s"] for g in s["link"]["gaps"]] == pytest.approx(list(expected))
    assert s["log"]["reboots"] == 1
    kinds = {p["kind"]: p["count"] for p in s["problems"]}
    assert kinds["truncated_last_record"] == 1
    assert kinds["bad_crc"] == 1314  # README: 1314 bad-checksum frames
    assert s["guided"]["source"] == "NAV_CONTROLLER_OUTPUT.nav_bearing"


def test_rover_junk_is_listed_and_clock_speed_found() -> None:
    s = _analysis(ROVER).summary
    kinds = {p["kind"]: p["count"] for p in s["problems"]}
    assert kinds["junk_bytes"] == 140  # README: 140 "bad prefix" frames
    assert kinds["unknown_message_ids"] == 3
    assert s["log"]["vehicle_per_wall"] == pytest.approx(25.0, rel=0.15)  # README: about 25x
    assert {"MANUAL", "AUTO"} <= set(s["time_in_mode_s"])


def test_boat_ais_contacts(reference) -> None:
    a = _analysis(BOAT)
    docs = {c["mmsi"]: c for c in a.summary["safety"]["contacts"]}
    ais = reference(BOAT).of("AIS_VESSEL")
    assert set(docs) == {m.MMSI for m in ais}
    assert sum(c["reports"] for c in docs.values()) <= len(ais) == 385
    gpi = [m for m in _vehicle_msgs(reference(BOAT), "GLOBAL_POSITION_INT")
           if (m.lat, m.lon) != (0, 0)]
    own_t = np.array([m._timestamp for m in gpi])
    own_lat, own_lon = np.array([m.lat for m in gpi]) * 1e-7, np.array([m.lon for m in gpi]) * 1e-7
    for mmsi, doc in docs.items():
        reps = [m for m in ais if mmsi == m.MMSI and own_t[0] <= m._timestamp <= own_t[-1]]
        lat = np.interp([m._timestamp for m in reps], own_t, own_lat)
        lon = np.interp([m._timestamp for m in reps], own_t, own_lon)
        d = [_haversine_m(np.array([a1, m.lat * 1e-7]), np.array([o1, m.lon * 1e-7]))[0]
             for a1, o1, m in zip(lat, lon, reps, strict=True)]
        # Timed here by the tlog's wall stamps, which at SITL's 10x come in 1 s batches of
        # vehicle time (up to 2.5 m of own-ship travel); the analysis times by vehicle clock.
        assert doc["min_distance_m"] == pytest.approx(min(d), abs=8.0)
        assert doc["cpa"]["distance_m"] <= doc["min_distance_m"] + 1e-6
    assert a.summary["safety"]["collisions"] == 0

"""The analysis of every real log, checked against pymavlink's reading and the logs' README."""

from __future__ import annotations

import itertools
import math
from collections import Counter
from typing import Any

import numpy as np
import pytest
from pymavlink import mavutil
from unit.analysis.logbuild import SHARED_LOGS

from papf_companion.analysis.report import human_summary

BOAT = "ardurover_boat_guided_ais.tlog"
ROVER = "rover_sitl_autotest.tlog"
COPTER = "copter_real_flight.tlog"
SUB_SMALL = "ardusub_small.tlog"
SUB_NO_GPS = "ardusub_bad_checksums.tlog"


def _vehicle_msgs(ref: Any, kind: str) -> list[Any]:
    return [m for m in ref.of(kind) if (m.get_srcSystem(), m.get_srcComponent()) == (1, 1)]


def _haversine_m(lat: np.ndarray, lon: np.ndarray) -> np.ndarray:
    p, q = np.radians(lat), np.radians(lon)
    a = np.sin(np.diff(p) / 2) ** 2 + np.cos(p[:-1]) * np.cos(p[1:]) * np.sin(np.diff(q) / 2) ** 2
    return 2 * 6_371_008.8 * np.arcsin(np.sqrt(a))


@pytest.mark.parametrize(("name", "vehicle_type", "firmware"), [
    (BOAT, "SURFACE_BOAT", ("ArduRover", "STATUSTEXT", "4.7.0")),
    (ROVER, "SURFACE_BOAT", ("ArduRover", "vehicle type", "4.7.0")),  # no banner in this log
    (COPTER, "QUADROTOR", None),
    (SUB_SMALL, "SUBMARINE", ("ArduSub", "STATUSTEXT", "4.1.1")),
    (SUB_NO_GPS, "SUBMARINE", ("ArduSub", "STATUSTEXT", "4.1.0")),
])
def test_vehicle_and_firmware(name: str, vehicle_type: str, firmware: Any, reference,
                              shared_analysis) -> None:
    s = shared_analysis(name).summary
    ref = reference(name)
    autopilot_types = Counter(m.type for m in _vehicle_msgs(ref, "HEARTBEAT"))
    assert s["vehicle"]["type_id"] == autopilot_types.most_common(1)[0][0]
    assert s["vehicle"]["type"] == vehicle_type
    assert s["vehicle"]["autopilot"] == "ARDUPILOTMEGA"
    assert s["vehicle"]["heartbeats"] == sum(autopilot_types.values())
    if firmware is None:
        assert s["firmware"] is None
    else:
        fw = s["firmware"]
        assert (fw["name"], fw["name_source"], fw["version"]) == firmware
    if name == ROVER:
        assert "firmware ArduRover 4.7.0-dev (" in human_summary(s)


@pytest.mark.parametrize("name", SHARED_LOGS)
def test_counts_bad_data_and_statustexts(name: str, reference, shared_analysis) -> None:
    s = shared_analysis(name).summary
    ref = reference(name)
    assert s["message_counts"] == dict(ref.counts)
    assert s["log"]["messages"] == sum(ref.counts.values())
    assert s["bad_data"]["total"] == sum(ref.bad_reasons.values())
    assert s["statustexts"]["count"] == ref.counts["STATUSTEXT"]
    assert [i["text"] for i in s["statustexts"]["items"]] == [m.text for m in ref.of("STATUSTEXT")]
    stamps = [m._timestamp for m in ref.of("HEARTBEAT")]
    assert s["log"]["wall_duration_s"] <= max(stamps) - min(stamps) + 60.0
    # Real logs, one clock each: nothing of the vehicle's or the tlog's clock is contradicted.
    kinds = {p["kind"] for p in s["problems"]}
    assert not kinds & {"vehicle_clock_outliers", "vehicle_clock_jumps", "wall_clock_steps",
                        "wall_clock_unset", "implausible_timestamps"}


@pytest.mark.parametrize("name", SHARED_LOGS)
def test_mode_timeline_follows_the_heartbeats(name: str, reference, shared_analysis) -> None:
    s = shared_analysis(name).summary
    names = [mavutil.mode_string_v10(m) for m in _vehicle_msgs(reference(name), "HEARTBEAT")]
    changes = [n for i, n in enumerate(names) if i == 0 or n != names[i - 1]]
    assert [m["mode"] for m in s["modes"]] == changes
    spans = s["modes"]
    assert all(a["end_t_s"] == b["start_t_s"] for a, b in itertools.pairwise(spans))
    assert sum(s["time_in_mode_s"].values()) == pytest.approx(
        spans[-1]["end_t_s"] - spans[0]["start_t_s"])


def test_boat_modes_guided_and_timeout(shared_analysis) -> None:
    s = shared_analysis(BOAT).summary
    assert [m["mode"] for m in s["modes"]] == ["INITIALISING", "MANUAL", "HOLD", "GUIDED", "HOLD"]
    assert len(s["guided_timeouts"]) == 1
    assert "target not received" in s["guided_timeouts"][0]["text"]
    g = s["guided"]
    assert g["source"] == "targets" and g["command"] == "guided targets"
    assert g["wp_speed_mps"] == 5.0
    assert g["targets_by_type"] == {"SET_ATTITUDE_TARGET": 154,
                                    "SET_POSITION_TARGET_GLOBAL_INT": 113}
    assert set(g["commanded_in_modes_s"]) == {"GUIDED"}
    assert g["heading"]["error"]["p95_abs_deg"] < 20.0
    assert g["speed"]["error"]["p95_abs_mps"] < 0.5
    r = g["heading"]["response"]
    assert r["steps"] >= 2
    assert r["lag_method"] == "step onsets" and r["lag_s"] == r["delay_s"]["median"]
    # SITL ran at 10x: vehicle time against the tlog's wall clock (README)
    assert s["log"]["vehicle_per_wall"] == pytest.approx(10.0, rel=0.05)


def _counted_path_m(lat: np.ndarray, lon: np.ndarray, floor_m: float) -> float:
    """Great-circle length over moves of at least floor_m from the last counted fix."""
    total, k = 0.0, 0
    for i in range(1, len(lat)):
        d = float(_haversine_m(lat[[k, i]], lon[[k, i]])[0])
        if d >= floor_m:
            total, k = total + d, i
    return total


@pytest.mark.parametrize(("name", "readme_m"), [(BOAT, 155.0), (ROVER, 490.0), (COPTER, 1070.0),
                                                (SUB_SMALL, 0.0)])
def test_distance_and_speed(name: str, readme_m: float, reference, shared_analysis) -> None:
    s = shared_analysis(name).summary["travel"]
    gpi = [m for m in _vehicle_msgs(reference(name), "GLOBAL_POSITION_INT")
           if (m.lat, m.lon) != (0, 0)]
    lat = np.array([m.lat for m in gpi]) * 1e-7
    lon = np.array([m.lon for m in gpi]) * 1e-7
    assert s["positions"] == len(gpi)
    assert s["distance_noise_floor_m"] == 1.0  # h_acc 0.3 m (boat, rover) or not reported
    assert s["distance_every_fix_m"] == pytest.approx(float(_haversine_m(lat, lon).sum()),
                                                      rel=0.005)
    assert s["distance_m"] == pytest.approx(_counted_path_m(lat, lon, 1.0), rel=0.005, abs=0.5)
    # The README's figures; the static ArduSub's GPS noise no longer adds up to 24 m.
    assert s["distance_m"] == pytest.approx(readme_m, rel=0.05, abs=1.0)
    speeds = [math.hypot(m.vx, m.vy) / 100.0 for m in gpi]
    assert s["speed"]["max_mps"] == pytest.approx(max(speeds))
    assert s["speed"]["mean_mps"] == pytest.approx(float(np.mean(speeds)))


@pytest.mark.parametrize("name", SHARED_LOGS)
def test_gps_fix_spans_follow_gps_raw_int(name: str, reference, shared_analysis) -> None:
    fixes = [m.fix_type for m in _vehicle_msgs(reference(name), "GPS_RAW_INT")]
    changes = [f for i, f in enumerate(fixes) if i == 0 or f != fixes[i - 1]]
    gps = shared_analysis(name).summary["gps"]
    assert [s["fix_type"] for s in gps["fix_spans"]] == changes
    assert sum(gps["time_share_by_fix"].values()) == pytest.approx(1.0)


def test_no_gps_log_has_no_track_but_the_rest(shared_analysis) -> None:
    a = shared_analysis(SUB_NO_GPS)
    s = a.summary
    kinds = {p["kind"] for p in s["problems"]}
    assert {"no_position", "bad_crc"} <= kinds
    assert s["travel"]["distance_m"] is None and a.track is not None and len(a.track) == 0
    assert s["modes"] and s["gps"]["first_3d_fix_t_s"] is None


def test_copter_link_gaps_reboot_and_truncation(reference, shared_analysis) -> None:
    s = shared_analysis(COPTER).summary
    ref = reference(COPTER)
    wall = np.array([m._timestamp for m in _vehicle_msgs(ref, "HEARTBEAT")])
    d = np.diff(wall)
    limit = np.median(d) + 1.0
    expected = [("between", x) for x in d[d > limit]]
    # The vehicle falls silent about 325 s before the ground station stops logging.
    tail = ref.last_timestamp - wall[-1]
    assert tail > 300.0
    expected.append(("end", tail))
    got = [(g["where"], g["wall_s"]) for g in s["link"]["gaps"]]
    assert [w for w, _ in got] == [w for w, _ in expected]
    assert [x for _, x in got] == pytest.approx([x for _, x in expected])
    assert s["link"]["longest_gap_wall_s"] == pytest.approx(tail)
    assert s["link"]["gaps"][-1]["vehicle_s"] is None  # the vehicle's clock is not heard then
    assert "after the last heartbeat" in human_summary(s)
    assert s["log"]["reboots"] == 1
    kinds = {p["kind"]: p["count"] for p in s["problems"]}
    assert kinds["truncated_last_record"] == 1
    assert kinds["bad_crc"] == 1314  # README: 1314 bad-checksum frames
    g = s["guided"]
    assert g["source"] == "NAV_CONTROLLER_OUTPUT.nav_bearing"
    assert g["command"] == "waypoint bearing"
    assert "waypoint bearing tracking" in human_summary(s)


def test_rover_junk_is_listed_and_clock_speed_found(shared_analysis) -> None:
    s = shared_analysis(ROVER).summary
    kinds = {p["kind"]: p["count"] for p in s["problems"]}
    assert kinds["junk_bytes"] == 140  # README: 140 "bad prefix" frames
    assert kinds["unknown_message_ids"] == 3
    bad = s["bad_data"]
    assert bad["skipped_bytes"] == bad["junk_bytes"] + bad["timestamp_scan_bytes"]
    assert bad["timestamp_scan_bytes"] > 0  # the autotest's console text before the frames
    assert s["log"]["vehicle_per_wall"] == pytest.approx(25.0, rel=0.15)  # README: about 25x
    assert {"MANUAL", "AUTO"} <= set(s["time_in_mode_s"])
    g = s["guided"]
    assert g["command"] == "waypoint bearing" and set(g["commanded_in_modes_s"]) == {"AUTO"}


def test_boat_ais_contacts(reference, shared_analysis) -> None:
    a = shared_analysis(BOAT)
    docs = {c["mmsi"]: c for c in a.summary["safety"]["contacts"]}
    ais = reference(BOAT).of("AIS_VESSEL")
    assert set(docs) == {m.MMSI for m in ais}
    assert len(docs) == 6  # six MMSIs over the run (the docs say so)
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

"""The analysis of every test log, checked against pymavlink's reading, what the recording
script did (tests/data/record_tlogs.py) and the facts in tests/data/tlogs/README.md."""

from __future__ import annotations

import itertools
import math
from collections import Counter
from typing import Any

import numpy as np
import pymap3d
import pytest
import yaml
from data.record_tlogs import (
    ATTITUDE_LEGS,
    GUIDED_LOG,
    MISSION_LOG,
    MISSION_SPEEDUP,
    SCENARIO,
    TARGET_S,
    VELOCITY_LEGS,
)
from pymavlink import mavutil
from unit.analysis.logbuild import LOGS, NOISY_MISSION, UNKNOWN_IDS

from papf_companion.analysis.report import human_summary

BOAT = GUIDED_LOG
MISSION = MISSION_LOG
COPTER = "copter_real_flight.tlog"
SUB_SMALL = "ardusub_small.tlog"
SUB_NO_GPS = "ardusub_bad_checksums.tlog"
RECORDED_WORLD = yaml.safe_load(SCENARIO.read_text())
"""The recording's scenario: its AIS vessels and WP_SPEED are known inputs."""


def _vehicle_msgs(ref: Any, kind: str) -> list[Any]:
    return [m for m in ref.of(kind) if (m.get_srcSystem(), m.get_srcComponent()) == (1, 1)]


def _param(ref: Any, name: str) -> float:
    """The vehicle's last reported value of a parameter, as pymavlink decoded it."""
    return [p.param_value for p in _vehicle_msgs(ref, "PARAM_VALUE") if p.param_id == name][-1]


@pytest.mark.parametrize(("name", "vehicle_type", "firmware"), [
    (BOAT, "SURFACE_BOAT", ("ArduRover", "STATUSTEXT", "4.7.0")),  # the parameter fetch's banner
    (MISSION, "SURFACE_BOAT", ("ArduRover", "vehicle type", "4.7.0")),  # no fetch, no banner
    (COPTER, "QUADROTOR", None),
    (SUB_SMALL, "SUBMARINE", ("ArduSub", "STATUSTEXT", "4.1.1")),
    (SUB_NO_GPS, "SUBMARINE", ("ArduSub", "STATUSTEXT", "4.1.0")),
])
def test_vehicle_and_firmware(name: str, vehicle_type: str, firmware: Any, reference,
                              log_analysis) -> None:
    s = log_analysis(name).summary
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
    if name in (BOAT, MISSION):  # sitl_boat reports 4.7.0-dev and no git hash
        assert "firmware ArduRover 4.7.0-dev\n" in human_summary(s)


@pytest.mark.parametrize("name", LOGS)
def test_counts_bad_data_and_statustexts(name: str, reference, log_analysis) -> None:
    s = log_analysis(name).summary
    ref = reference(name)
    assert s["message_counts"] == dict(ref.counts)
    assert s["log"]["messages"] == sum(ref.counts.values())
    assert s["bad_data"]["total"] == sum(ref.bad_reasons.values())
    assert s["statustexts"]["count"] == ref.counts["STATUSTEXT"]
    assert [i["text"] for i in s["statustexts"]["items"]] == [m.text for m in ref.of("STATUSTEXT")]
    stamps = [m._timestamp for m in ref.of("HEARTBEAT")]
    assert s["log"]["wall_duration_s"] <= max(stamps) - min(stamps) + 60.0
    # One clock each: nothing of the vehicle's or the tlog's clock is contradicted.
    kinds = {p["kind"] for p in s["problems"]}
    assert not kinds & {"vehicle_clock_outliers", "vehicle_clock_jumps", "wall_clock_steps",
                        "wall_clock_unset", "implausible_timestamps"}


@pytest.mark.parametrize("name", LOGS)
def test_mode_timeline_follows_the_heartbeats(name: str, reference, log_analysis) -> None:
    s = log_analysis(name).summary
    names = [mavutil.mode_string_v10(m) for m in _vehicle_msgs(reference(name), "HEARTBEAT")]
    changes = [n for i, n in enumerate(names) if i == 0 or n != names[i - 1]]
    assert [m["mode"] for m in s["modes"]] == changes
    spans = s["modes"]
    assert all(a["end_t_s"] == b["start_t_s"] for a, b in itertools.pairwise(spans))
    assert sum(s["time_in_mode_s"].values()) == pytest.approx(
        spans[-1]["end_t_s"] - spans[0]["start_t_s"])


def _commanded_legs(wp_speed_mps: float) -> tuple[list[float], list[float]]:
    """(compass heading deg, speed m/s) of each guided leg the recording flew, in order."""
    headings = [h for _, _, h, _ in ATTITUDE_LEGS]
    headings += [math.degrees(math.atan2(e, n)) % 360.0 for _, _, n, e in VELOCITY_LEGS]
    speeds = [thrust * wp_speed_mps for *_, thrust in ATTITUDE_LEGS]
    speeds += [math.hypot(n, e) for _, _, n, e in VELOCITY_LEGS]
    return headings, speeds


def test_boat_modes_guided_and_timeout(reference, log_analysis) -> None:
    s = log_analysis(BOAT).summary
    ref = reference(BOAT)
    # The recording: boot in MANUAL, HOLD (arm), GUIDED, HOLD.
    assert [m["mode"] for m in s["modes"]] == ["INITIALISING", "MANUAL", "HOLD", "GUIDED", "HOLD"]
    wp_speed = RECORDED_WORLD["params"]["WP_SPEED"]
    guid_timeout = _param(ref, "GUID_TIMEOUT")
    assert _param(ref, "WP_SPEED") == wp_speed
    # The attitude targets stop at the last leg's end; GUID_TIMEOUT later the vehicle says so
    # (within a target period and a telemetry period of vehicle time).
    [timeout] = s["guided_timeouts"]
    assert "target not received" in timeout["text"]
    assert timeout["t_s"] == pytest.approx(ATTITUDE_LEGS[-1][1] + guid_timeout, abs=TARGET_S + 0.1)
    g = s["guided"]
    assert g["source"] == "targets" and g["command"] == "guided targets"
    assert (g["wp_speed_mps"], g["guid_timeout_s"]) == (wp_speed, guid_timeout)
    kinds = ("SET_ATTITUDE_TARGET", "SET_POSITION_TARGET_GLOBAL_INT")
    assert g["targets_by_type"] == {k: ref.counts[k] for k in kinds}
    # Only those sent before the first GUIDED heartbeat (1 Hz) are outside GUIDED.
    assert g["targets_outside_guided"] <= 1.0 / TARGET_S + 1
    assert set(g["commanded_in_modes_s"]) == {"GUIDED"}
    # Commanded: the attitude legs plus the timeout, then the velocity legs up to HOLD; the
    # mode edges come from 1 Hz heartbeats.
    commanded_s = (ATTITUDE_LEGS[-1][1] - ATTITUDE_LEGS[0][0] + guid_timeout
                   + VELOCITY_LEGS[-1][1] - VELOCITY_LEGS[0][0])
    assert g["commanded_in_modes_s"]["GUIDED"] == pytest.approx(commanded_s, abs=1.5)
    headings, speeds = _commanded_legs(wp_speed)
    start_heading = RECORDED_WORLD["start"]["heading_deg"]
    heading_steps = [abs((b - a + 180.0) % 360.0 - 180.0)
                     for a, b in itertools.pairwise([start_heading, *headings])]
    speed_steps = [abs(b - a) for a, b in itertools.pairwise([0.0, *speeds])]
    for key, steps in (("heading", heading_steps), ("speed", speed_steps)):
        r = g[key]["response"]
        assert r["steps"] == r["reached"] == len(steps), key  # each leg is a new command
        assert r["lag_method"] == "step onsets" and r["lag_s"] == r["delay_s"]["median"]
    # The largest error is a step just commanded (plus the simulator's ~1 deg overshoot).
    assert g["heading"]["error"]["max_abs_deg"] <= max(heading_steps) + 5.0
    assert g["speed"]["error"]["max_abs_mps"] <= max(speed_steps) + 0.5
    # sitl-boat stamps its tlog with simulated time: both clocks agree.
    assert s["log"]["vehicle_per_wall"] == pytest.approx(1.0, rel=0.01)


def _enu_m(lat: np.ndarray, lon: np.ndarray) -> np.ndarray:
    """(N, 2) WGS84 east/north metres about the first fix (pymap3d)."""
    east, north, _ = pymap3d.geodetic2enu(lat, lon, 0.0, lat[0], lon[0], 0.0)
    return np.column_stack((east, north))


def _counted_path_m(xy: np.ndarray, floor_m: float) -> float:
    """Path length over moves of at least floor_m from the last counted fix."""
    total, k = 0.0, 0
    for i in range(1, len(xy)):
        d = math.dist(xy[k], xy[i])
        if d >= floor_m:
            total, k = total + d, i
    return total


@pytest.mark.parametrize(("name", "readme_m"), [(BOAT, 157.8), (MISSION, 478.7),
                                                (COPTER, 1070.0), (SUB_SMALL, 0.0)])
def test_distance_and_speed(name: str, readme_m: float, reference, log_analysis) -> None:
    s = log_analysis(name).summary["travel"]
    ref = reference(name)
    gpi = [m for m in _vehicle_msgs(ref, "GLOBAL_POSITION_INT") if (m.lat, m.lon) != (0, 0)]
    lat = np.array([m.lat for m in gpi]) * 1e-7
    lon = np.array([m.lon for m in gpi]) * 1e-7
    assert s["positions"] == len(gpi)
    # The GPS's median reported accuracy (sitl_boat's h_acc), else 1 m (not reported).
    h_acc = [m.h_acc / 1000.0 for m in _vehicle_msgs(ref, "GPS_RAW_INT")
             if getattr(m, "h_acc", 0) > 0]
    floor_m = max(1.0, float(np.median(h_acc))) if h_acc else 1.0
    assert s["distance_noise_floor_m"] == pytest.approx(floor_m)
    xy = _enu_m(lat, lon)
    every_fix_m = float(np.hypot(*np.diff(xy, axis=0).T).sum())
    assert s["distance_every_fix_m"] == pytest.approx(every_fix_m, rel=0.005)
    assert s["distance_m"] == pytest.approx(_counted_path_m(xy, floor_m), rel=0.005, abs=0.5)
    # The README's figures (for the recorded logs the simulator's true path length); the
    # static ArduSub's GPS noise no longer adds up to 24 m.
    assert s["distance_m"] == pytest.approx(readme_m, rel=0.05, abs=1.0)
    speeds = [math.hypot(m.vx, m.vy) / 100.0 for m in gpi]
    assert s["speed"]["max_mps"] == pytest.approx(max(speeds))
    assert s["speed"]["mean_mps"] == pytest.approx(float(np.mean(speeds)))


@pytest.mark.parametrize("name", LOGS)
def test_gps_fix_spans_follow_gps_raw_int(name: str, reference, log_analysis) -> None:
    fixes = [m.fix_type for m in _vehicle_msgs(reference(name), "GPS_RAW_INT")]
    changes = [f for i, f in enumerate(fixes) if i == 0 or f != fixes[i - 1]]
    gps = log_analysis(name).summary["gps"]
    assert [s["fix_type"] for s in gps["fix_spans"]] == changes
    assert sum(gps["time_share_by_fix"].values()) == pytest.approx(1.0)


def test_no_gps_log_has_no_track_but_the_rest(log_analysis) -> None:
    a = log_analysis(SUB_NO_GPS)
    s = a.summary
    kinds = {p["kind"] for p in s["problems"]}
    assert {"no_position", "bad_crc"} <= kinds
    assert s["travel"]["distance_m"] is None and a.track is not None and len(a.track) == 0
    assert s["modes"] and s["gps"]["first_3d_fix_t_s"] is None


def test_copter_link_gaps_reboot_and_truncation(reference, log_analysis) -> None:
    s = log_analysis(COPTER).summary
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


@pytest.mark.parametrize("name", [MISSION, NOISY_MISSION])
def test_mission_modes_waypoint_bearing_and_clock_speed(name: str, log_analysis) -> None:
    """The ground station's own log of an AUTO mission while the simulator ran at 25x: its
    stamps are wall clock, the vehicle's clock runs 25 times as fast."""
    s = log_analysis(name).summary
    assert [m["mode"] for m in s["modes"]] == ["INITIALISING", "MANUAL", "AUTO", "MANUAL"]
    assert s["log"]["vehicle_per_wall"] == pytest.approx(MISSION_SPEEDUP, rel=0.15)
    g = s["guided"]
    assert g["source"] == "NAV_CONTROLLER_OUTPUT.nav_bearing"
    assert g["command"] == "waypoint bearing" and set(g["commanded_in_modes_s"]) == {"AUTO"}


def test_noisy_mission_junk_unknown_ids_and_slid_over_text(reference, log_analysis) -> None:
    """The mission log with the autotest log's warts (logbuild.noisy_log): junk runs counted
    as pymavlink counts its "Bad prefix" records, the unknown ids that were put in, and the
    unstamped text slid over."""
    s = log_analysis(NOISY_MISSION).summary
    ref = reference(NOISY_MISSION)
    kinds = {p["kind"]: p["count"] for p in s["problems"]}
    assert kinds["junk_bytes"] == ref.bad_reasons["Bad prefix"] > 0
    unknown = {f"UNKNOWN_{i}" for i in UNKNOWN_IDS}
    assert {k: ref.counts[k] for k in unknown} == dict.fromkeys(unknown, 1)
    assert kinds["unknown_message_ids"] == len(UNKNOWN_IDS)
    bad = s["bad_data"]
    assert bad["skipped_bytes"] == bad["junk_bytes"] + bad["timestamp_scan_bytes"]
    assert bad["timestamp_scan_bytes"] > 0


def test_boat_ais_contacts(reference, log_analysis) -> None:
    a = log_analysis(BOAT)
    docs = {c["mmsi"]: c for c in a.summary["safety"]["contacts"]}
    ais = reference(BOAT).of("AIS_VESSEL")
    assert set(docs) == {m.MMSI for m in ais} == {v["mmsi"] for v in RECORDED_WORLD["traffic"]}
    assert sum(c["reports"] for c in docs.values()) <= len(ais)
    gpi = [m for m in _vehicle_msgs(reference(BOAT), "GLOBAL_POSITION_INT")
           if (m.lat, m.lon) != (0, 0)]
    own_t = np.array([m._timestamp for m in gpi])
    own_lat, own_lon = np.array([m.lat for m in gpi]) * 1e-7, np.array([m.lon for m in gpi]) * 1e-7
    for mmsi, doc in docs.items():
        reps = [m for m in ais if mmsi == m.MMSI and own_t[0] <= m._timestamp <= own_t[-1]]
        lat = np.interp([m._timestamp for m in reps], own_t, own_lat)
        lon = np.interp([m._timestamp for m in reps], own_t, own_lon)
        east, north, _ = pymap3d.geodetic2enu(np.array([m.lat for m in reps]) * 1e-7,
                                              np.array([m.lon for m in reps]) * 1e-7, 0.0,
                                              lat, lon, 0.0)
        d = np.hypot(east, north)
        # Timed here by the tlog's stamps, there by the vehicle clock around each report:
        # within a telemetry period (0.1 s) of own-ship travel at up to 3 m/s.
        assert doc["min_distance_m"] == pytest.approx(float(d.min()), abs=0.5)
        assert doc["cpa"]["distance_m"] <= doc["min_distance_m"] + 1e-6
    assert a.summary["safety"]["collisions"] == 0

"""Telemetry at ArduRover's default rates, per link, changed by requests."""

from __future__ import annotations

import dataclasses
from collections import Counter

from sitl_boat.scenario import SensorParams, default_scenario


def _rates(h, seconds: float, link: int = 1) -> Counter:
    h.clear()
    h.run(seconds)
    return Counter(m.get_type() for lk, m in h.out if lk == link)


DEFAULT_1HZ = ("HEARTBEAT", "SYS_STATUS", "GPS_RAW_INT", "GLOBAL_POSITION_INT",
               "LOCAL_POSITION_NED", "ATTITUDE", "VFR_HUD", "SYSTEM_TIME", "EKF_STATUS_REPORT",
               "MISSION_CURRENT")


def test_default_rates_are_one_hz_per_group(harness) -> None:
    h = harness.boot()
    counts = _rates(h, 10.0)
    for name in DEFAULT_1HZ:
        assert 9 <= counts[name] <= 11, (name, counts[name])
    assert counts["AIS_VESSEL"] == 0
    assert counts["NAV_CONTROLLER_OUTPUT"] == 0  # MANUAL is not an autopilot mode


def test_nav_controller_output_in_guided_with_zero_bearing_under_heading_control(harness):
    h = harness.ready_guided()
    h.send(h.gcs.set_attitude_target_encode(0, 1, 1, 39, [0.7071, 0, 0, 0.7071], 0, 0, 0, 0.5))
    counts = _rates(h, 2.0)
    assert counts["NAV_CONTROLLER_OUTPUT"] >= 2
    assert h.msgs("NAV_CONTROLLER_OUTPUT")[-1].nav_bearing == 0


def test_request_data_stream_changes_only_that_link(harness) -> None:
    h = harness.boot()
    h.ap.add_link(2)
    h.send(h.gcs.request_data_stream_encode(1, 1, 6, 5, 1))  # POSITION at 5 Hz on link 1
    assert h.ap.params.get("SR0_POSITION") == 5
    c1 = _rates(h, 4.0, link=1)
    assert 19 <= c1["GLOBAL_POSITION_INT"] <= 21
    c2 = Counter(m.get_type() for lk, m in h.out if lk == 2)
    assert 3 <= c2["GLOBAL_POSITION_INT"] <= 5
    h.send(h.gcs.request_data_stream_encode(1, 1, 0, 0, 0))  # all off
    counts = _rates(h, 3.0)
    assert set(counts) <= {"HEARTBEAT"}


def test_set_message_interval_overrides_and_disables(harness) -> None:
    h = harness.boot()
    assert h.command(511, 30, 100_000) == 0  # ATTITUDE at 10 Hz
    assert h.command(511, 24, -1) == 0  # GPS_RAW_INT off
    counts = _rates(h, 3.0)
    assert 29 <= counts["ATTITUDE"] <= 31
    assert counts["GPS_RAW_INT"] == 0
    assert h.command(511, 30, 0) == 0  # back to the default
    counts = _rates(h, 3.0)
    assert 2 <= counts["ATTITUDE"] <= 4


def test_time_boot_ms_and_system_time_follow_simulated_time(harness) -> None:
    h = harness.boot()
    h.run(5.0)
    st = h.msgs("SYSTEM_TIME")[-1]
    att = h.msgs("ATTITUDE")[-1]
    assert abs(st.time_boot_ms / 1000.0 - h.now) < 1.1
    assert abs(att.time_boot_ms / 1000.0 - h.now) < 1.1
    assert abs(st.time_unix_usec / 1e6 - (1_700_000_000 + st.time_boot_ms / 1000.0)) < 0.05


def test_ekf_flags_follow_the_real_boot_phases(make_harness) -> None:
    """1024 (uninitialised) -> 0 (initialised) -> 167 (aligned, GPS or not) -> 831 (good),
    the sequence a real ArduRover boat reports."""
    sc = dataclasses.replace(default_scenario(), sensors=SensorParams(gps_lock_time_s=8.0))
    h = make_harness(scenario=sc, ekf_settle_s=3.0)
    seen: list[tuple[float, int]] = []
    while h.now < 12.5:
        h.run(0.5)
        seen.append((h.now, h.msgs("EKF_STATUS_REPORT")[-1].flags) if
                    h.msgs("EKF_STATUS_REPORT") else (h.now, -1))
    phases = [flags for _, flags in seen if flags != -1]
    assert [f for i, f in enumerate(phases) if i == 0 or phases[i - 1] != f] == \
        [1024, 0, 167, 831]
    assert dict(seen)[7.5] == 167  # aligned but no GPS yet
    assert dict(seen)[10.0] == 167  # GPS fix, not settled
    assert dict(seen)[12.5] == 831
    h = make_harness().boot()
    h.run(1.1)
    assert h.msgs("EKF_STATUS_REPORT")[-1].flags == 831
    gps = h.msgs("GPS_RAW_INT")[-1]
    assert gps.fix_type == 3 and gps.satellites_visible > 5

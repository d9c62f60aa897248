"""Pre-flight findings from observations: each bad value names the parameter and the fix."""

from __future__ import annotations

import dataclasses

import pytest

from papf_companion.preflight.checks import (
    Observed,
    Settings,
    baud_of_code,
    passed,
    run_checks,
)

GOOD_PARAMS = {"FRAME_CLASS": 2, "WP_SPEED": 4.0, "FS_ACTION": 2, "FS_TIMEOUT": 1.5,
               "FS_GCS_ENABLE": 1, "FS_EKF_ACTION": 1, "FS_THR_ENABLE": 1, "SYSID_THISMAV": 1,
               "SERIAL2_PROTOCOL": 2, "SERIAL2_BAUD": 921, "AIS_TYPE": 1}
GOOD_COUNTS = {"GLOBAL_POSITION_INT": 25, "ATTITUDE": 50, "VFR_HUD": 10, "GPS_RAW_INT": 10}


def _observed(**over) -> Observed:
    obs = Observed(autopilot=3, vehicle_type=11, params=dict(GOOD_PARAMS), window_s=5.0,
                   counts=dict(GOOD_COUNTS), gps_fix_type=3, gps_satellites=12,
                   ekf_flags=831, prearm_ok=True, ais_mmsis={235000001})
    return dataclasses.replace(obs, **over)


def _by_name(findings) -> dict:
    return {f.name: f for f in findings}


def test_a_good_setup_passes_with_every_finding_ok():
    findings = run_checks(_observed(), Settings())
    assert passed(findings)
    assert all(f.ok for f in findings), [f.line() for f in findings if not f.ok]


@pytest.mark.parametrize(("name", "value", "fix"), [
    ("FRAME_CLASS", 1, "set FRAME_CLASS = 2"),
    ("WP_SPEED", 0.0, "set WP_SPEED"),
    ("WP_SPEED", 40.0, "<= 15"),
    ("FS_ACTION", 0, "set FS_ACTION = 2"),
    ("FS_ACTION", 5, "set FS_ACTION = 2"),
    ("FS_TIMEOUT", 20.0, "set FS_TIMEOUT <= 5"),
    ("FS_GCS_ENABLE", 0, "set FS_GCS_ENABLE = 1"),
    ("FS_EKF_ACTION", 0, "set FS_EKF_ACTION = 1"),
    ("SERIAL2_PROTOCOL", 1, "set SERIAL2_PROTOCOL = 2"),
    ("SYSID_THISMAV", 3, "set SYSID_THISMAV = 1"),
])
def test_a_bad_parameter_fails_naming_it_and_the_fix(name, value, fix):
    params = dict(GOOD_PARAMS, **{name: value})
    findings = run_checks(_observed(params=params), Settings())
    assert not passed(findings)
    finding = _by_name(findings)[name]
    assert not finding.ok and finding.required and fix in finding.text
    assert finding.line().startswith(f"FAIL {name}: ")


def test_a_missing_parameter_fails():
    params = {k: v for k, v in GOOD_PARAMS.items() if k != "FS_ACTION"}
    finding = _by_name(run_checks(_observed(params=params), Settings()))["FS_ACTION"]
    assert not finding.ok and "not reported" in finding.text


def test_guid_timeout_where_the_firmware_has_one():
    ok = run_checks(_observed(params=dict(GOOD_PARAMS, GUID_TIMEOUT=3.0)), Settings())
    assert _by_name(ok)["GUID_TIMEOUT"].ok
    short = run_checks(_observed(params=dict(GOOD_PARAMS, GUID_TIMEOUT=0.5)), Settings())
    assert "between 0.8 s" in _by_name(short)["GUID_TIMEOUT"].text
    slow = run_checks(_observed(), Settings(guidance_rate_hz=1.0))  # Rover's fixed 3 s
    assert not _by_name(slow)["GUID_TIMEOUT"].ok


def test_serial_baud_must_match_a_serial_url_and_is_advice_on_a_network_url():
    slow = dict(GOOD_PARAMS, SERIAL2_BAUD=57)
    net = _by_name(run_checks(_observed(params=slow), Settings()))["SERIAL2_BAUD"]
    assert not net.ok and not net.required and "921" in net.text
    wired = _by_name(run_checks(_observed(), Settings(url_baud=57600)))["SERIAL2_BAUD"]
    assert not wired.ok and wired.required and "set SERIAL2_BAUD = 57" in wired.text
    other_port = run_checks(_observed(), Settings(serial_port=1))
    assert "not reported" in _by_name(other_port)["SERIAL1_PROTOCOL"].text
    assert baud_of_code(921) == 921600 and baud_of_code(1500) == 1500000
    assert baud_of_code(115200) == 115200


def test_low_rates_fail_for_position_and_heading_and_warn_for_the_rest():
    counts = {"GLOBAL_POSITION_INT": 5, "ATTITUDE": 50, "VFR_HUD": 1, "GPS_RAW_INT": 10}
    by = _by_name(run_checks(_observed(counts=counts), Settings()))
    assert not by["rate GLOBAL_POSITION_INT"].ok and by["rate GLOBAL_POSITION_INT"].required
    assert "1.0 Hz over 5 s, asked 5 Hz" in by["rate GLOBAL_POSITION_INT"].text
    assert not by["rate VFR_HUD"].ok and not by["rate VFR_HUD"].required


def test_gps_ekf_and_prearm():
    by = _by_name(run_checks(_observed(gps_fix_type=1, ekf_flags=0, prearm_ok=False),
                             Settings()))
    assert not by["GPS"].ok and "3D fix" in by["GPS"].text
    assert not by["EKF"].ok and by["EKF"].required
    assert not by["pre-arm"].ok and not by["pre-arm"].required
    none = _by_name(run_checks(_observed(gps_fix_type=None, ekf_flags=None), Settings()))
    assert "no GPS_RAW_INT" in none["GPS"].text and "no EKF_STATUS_REPORT" in none["EKF"].text


def test_ais_is_advice():
    silent = _by_name(run_checks(_observed(ais_mmsis=set()), Settings()))["AIS"]
    assert not silent.ok and not silent.required and "contacts.nmea" in silent.text
    nmea = _by_name(run_checks(_observed(ais_mmsis=set()),
                               Settings(nmea_source="udp:0.0.0.0:10110")))["AIS"]
    assert nmea.ok and "udp:0.0.0.0:10110" in nmea.text
    assert passed(run_checks(_observed(ais_mmsis=set()), Settings()))


def test_not_ardupilot_fails():
    by = _by_name(run_checks(_observed(autopilot=12), Settings()))
    assert not by["autopilot"].ok

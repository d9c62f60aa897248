"""The guided timeout runs on simulated time and ends in a loiter, as on ArduRover."""

from __future__ import annotations

import math

import pytest


def _heading_target(h, heading_deg: float = 90.0, thrust: float = 0.5) -> None:
    yaw = math.radians(heading_deg)
    h.send(h.gcs.set_attitude_target_encode(0, 1, 1, 39, [math.cos(yaw / 2), 0, 0,
                                                          math.sin(yaw / 2)], 0, 0, 0, thrust))


def test_heading_target_expires_after_guid_timeout_simulated_seconds(harness) -> None:
    h = harness.ready_guided()
    _heading_target(h)
    sent_at = h.now
    h.clear()
    h.run_until(lambda: any("target not received" in t for t in h.texts()), 10.0)
    elapsed = h.now - sent_at
    assert 3.0 < elapsed <= 3.0 + 0.05
    assert "target not received last 3secs, stopping" in h.texts()
    assert h.ap.nav.submode == "loiter"
    assert h.ap.mode.name == "GUIDED"
    severities = [m.severity for m in h.msgs("STATUSTEXT") if "target not" in m.text]
    assert severities == [4]  # WARNING


def test_resending_keeps_the_target_alive(harness) -> None:
    h = harness.ready_guided()
    for _ in range(20):
        _heading_target(h)
        h.run(2.5)
    assert not any("target not received" in t for t in h.texts())
    assert h.ap.nav.submode == "heading"


def test_turn_rate_target_times_out_too_after_the_fixed_3_s(harness) -> None:
    """Rover's guided timeout is 3000 ms in ModeGuided::update, not a parameter: a PARAM_SET
    of GUID_TIMEOUT (Copter's name) changes nothing and gets no PARAM_VALUE."""
    h = harness.ready_guided()
    h.send(h.gcs.param_set_encode(1, 1, b"GUID_TIMEOUT", 1.5, 9))
    assert h.msgs("PARAM_VALUE") == []
    h.send(h.gcs.set_attitude_target_encode(0, 1, 1, 163, [1, 0, 0, 0], 0, 0, 0.1, 0.3))
    assert h.ap.nav.submode == "turn_rate"
    sent_at = h.now
    h.run_until(lambda: h.ap.nav.submode == "loiter", 5.0)
    assert h.now - sent_at == pytest.approx(3.0, abs=0.05)
    assert "target not received last 3secs, stopping" in h.texts()


def test_velocity_target_times_out_but_position_target_does_not(harness) -> None:
    h = harness.ready_guided()
    h.send(h.gcs.set_position_target_global_int_encode(0, 1, 1, 6, 3527, 0, 0, 0, 1.0, 0, 0,
                                                       0, 0, 0, 0, 0))
    h.run(3.2)
    assert h.ap.nav.submode == "loiter"
    lat, lon = h.scenario.frame.lat_lon(0.0, 300.0)
    h.send(h.gcs.set_position_target_global_int_encode(
        0, 1, 1, 6, 3580, round(lat * 1e7), round(lon * 1e7), 0, 0, 0, 0, 0, 0, 0, 0, 0))
    h.run(20)
    assert h.ap.nav.submode == "wp"

"""Odd and hostile telemetry through the whole service: one odd stamp, a spoofed heartbeat.

Each of these once steered the boat wrong or stopped it (see docs/deploy.md's failure table).
"""

from __future__ import annotations

from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink
from unit.service.test_service_core import (
    _msg,
    attitude,
    build_service,
    feed,
    hold_requests,
    position,
    start,
    targets,
)


def _run(svc: Any, wall: Any, t0: float, n: int) -> None:
    for i in range(n):
        t = t0 + 0.2 * i
        feed(svc, wall, t, 0.4 * t)


def test_one_fix_stamped_2_31_ms_ahead_does_not_freeze_the_estimate(tmp_path) -> None:
    svc, sent, wall = build_service(tmp_path, "{engagement: wait}")
    start(svc, wall)
    _run(svc, wall, 1.0, 20)
    far = 5.0 + 2**31 / 1000.0
    wall.t += 0.1
    svc.on_message(position(far, 5_000.0))  # a glitch kilometres off, days in the future
    before = len(targets(sent))
    _run(svc, wall, 5.2, 20)
    est = svc.core.sensing.filter.estimate(svc.now_s())
    assert est is not None and est.valid, est.reason
    assert est.pos_std_m < 5.0 and abs(est.y_m - 0.4 * 9.0) < 10.0  # not 5 km off
    assert len(targets(sent)) - before >= 15  # still steering, on the real position
    assert svc.events.counts.get("vehicle_rebooted", 0) == 0


def test_one_message_5_s_in_the_past_is_no_reboot_and_no_link_loss(tmp_path) -> None:
    svc, sent, wall = build_service(tmp_path, "{engagement: wait}")
    start(svc, wall)
    _run(svc, wall, 10.0, 20)
    svc.on_message(attitude(9.0, 0.0))  # 5 s behind the newest (13.8 s)
    _run(svc, wall, 14.0, 20)
    assert svc.events.counts.get("vehicle_rebooted", 0) == 0
    assert not hold_requests(sent)
    assert svc.link.connected


def test_one_message_100_s_ahead_is_no_hold(tmp_path) -> None:
    svc, sent, wall = build_service(tmp_path, "{engagement: wait}")
    start(svc, wall)
    _run(svc, wall, 10.0, 20)
    svc.on_message(attitude(113.8, 0.0))
    _run(svc, wall, 14.0, 20)
    assert not hold_requests(sent)
    assert len(targets(sent)) >= 30


def test_a_spoofed_gcs_heartbeat_from_1_1_is_not_the_vehicle_in_manual(tmp_path) -> None:
    svc, sent, wall = build_service(tmp_path, "{engagement: wait}")
    start(svc, wall)
    _run(svc, wall, 1.0, 10)
    spoof = _msg(mavlink.MAVLink_heartbeat_message(
        mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0, 3))
    svc.on_message(spoof)
    assert svc.link.mode_name == "GUIDED" and svc.link.armed
    before = len(targets(sent))
    _run(svc, wall, 3.0, 10)
    assert len(targets(sent)) - before >= 8

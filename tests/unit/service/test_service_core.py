"""The service's cycle in process: fed real pymavlink messages on a fake wall clock.

Fast checks of the rules that must never break: steer only on fresh data in GUIDED + armed,
stop and request HOLD when the position goes stale, never ask an operator-driven vehicle for
HOLD, and drop NaN telemetry with the field named.
"""

from __future__ import annotations

import math
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from papf_companion.service.app import CompanionService
from papf_companion.service.config import load_service_config

LAT0, LON0 = 50.78, -1.2
MAV = mavlink.MAVLink(None, 1, 1)


def _msg(m: Any) -> Any:
    m.pack(MAV)  # sets the header (source 1/1) as a received message has it
    return m


def heartbeat(mode: int, armed: bool) -> Any:
    base = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | (
        mavlink.MAV_MODE_FLAG_SAFETY_ARMED if armed else 0)
    return _msg(mavlink.MAVLink_heartbeat_message(
        mavlink.MAV_TYPE_SURFACE_BOAT, mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA, base, mode,
        mavlink.MAV_STATE_ACTIVE, 3))


def position(t_s: float, north_m: float, lat_e7: int | None = None) -> Any:
    """A fix `north_m` north of the origin; `lat_e7` given: that latitude at longitude 0."""
    lat = lat_e7 if lat_e7 is not None else int((LAT0 + north_m / 111_200.0) * 1e7)
    lon = 0 if lat_e7 is not None else int(LON0 * 1e7)
    return _msg(mavlink.MAVLink_global_position_int_message(
        int(t_s * 1000), lat, lon, 0, 0, 200, 0, 0, 0))


def attitude(t_s: float, yaw_rad: float) -> Any:
    return _msg(mavlink.MAVLink_attitude_message(int(t_s * 1000), 0.0, 0.0, yaw_rad,
                                                 0.0, 0.0, 0.0))


def param(name: str, value: float) -> Any:
    return _msg(mavlink.MAVLink_param_value_message(
        name.encode(), value, mavlink.MAV_PARAM_TYPE_REAL32, 100, 65535))


class Wall:
    def __init__(self) -> None:
        self.t = 1000.0

    def __call__(self) -> float:
        return self.t


@pytest.fixture
def service(tmp_path: Path) -> tuple[CompanionService, list[Any], Wall]:
    cfg_path = tmp_path / "service.yaml"
    cfg_path.write_text(f"""
origin: {{lat_deg: {LAT0}, lon_deg: {LON0}}}
goals: {{waypoints: [{{x_m: 0.0, y_m: 500.0}}]}}
guidance: {{engagement: wait}}
logs: {{tlog: false, events: false}}
""")
    wall = Wall()
    svc = CompanionService(load_service_config(cfg_path), wall=wall)
    sent: list[Any] = []
    svc._send = sent.append  # type: ignore[method-assign]
    svc.transport = SimpleNamespace(send=lambda data: None, peer="test")  # type: ignore[assignment]
    return svc, sent, wall


def feed(svc: CompanionService, wall: Wall, t_s: float, north_m: float, mode: int = 15,
         armed: bool = True) -> None:
    wall.t = 1000.0 + t_s
    svc.on_message(heartbeat(mode, armed))
    svc.on_message(attitude(t_s, 0.0))
    svc.on_message(position(t_s, north_m))


def targets(sent: list[Any]) -> list[Any]:
    return [m for m in sent if m.get_type() == "SET_ATTITUDE_TARGET"]


def hold_requests(sent: list[Any]) -> list[Any]:
    """First sends of DO_SET_MODE HOLD (resends carry confirmation > 0)."""
    return [m for m in sent if m.get_type() == "COMMAND_LONG" and m.confirmation == 0
            and m.command == mavlink.MAV_CMD_DO_SET_MODE and int(m.param2) == 4]


def start(svc: CompanionService, wall: Wall, mode: int = 15) -> None:
    svc.on_message(heartbeat(mode, True))
    svc.on_message(param("WP_SPEED", 2.0))
    svc.on_message(param("GUID_TIMEOUT", 3.0))


def test_steers_in_guided_and_armed_with_fresh_data(service) -> None:
    svc, sent, wall = service
    start(svc, wall)
    for i in range(10):
        feed(svc, wall, 1.0 + 0.2 * i, 0.4 * i)
    sent_targets = targets(sent)
    assert len(sent_targets) >= 8
    # heading north (compass 0): quaternion yaw ~0; thrust = speed / WP_SPEED in (0, 1]
    q = sent_targets[-1].q
    yaw = math.atan2(2 * (q[0] * q[3] + q[1] * q[2]), 1 - 2 * (q[2] ** 2 + q[3] ** 2))
    assert abs(yaw) < math.radians(10)
    assert 0.0 < sent_targets[-1].thrust <= 1.0


def test_no_targets_outside_guided_and_no_hold_either(service) -> None:
    svc, sent, wall = service
    start(svc, wall, mode=0)  # MANUAL: the operator drives
    for i in range(10):
        feed(svc, wall, 1.0 + 0.2 * i, 0.4 * i, mode=0)
    assert targets(sent) == []
    assert hold_requests(sent) == []
    # and stale data in MANUAL is none of our business either
    wall.t += 5.0
    svc.tick()
    assert hold_requests(sent) == []


def test_stale_position_stops_steering_and_requests_hold_once(service) -> None:
    svc, sent, wall = service
    start(svc, wall)
    for i in range(10):
        feed(svc, wall, 1.0 + 0.2 * i, 0.4 * i)
    n = len(targets(sent))
    # positions stop; heartbeats and attitude go on (a GPS fault, not a link fault)
    for i in range(1, 30):
        t = 2.8 + 0.2 * i
        wall.t = 1000.0 + t
        svc.on_message(heartbeat(15, True))
        svc.on_message(attitude(t, 0.0))
        svc.tick()
    after = targets(sent)[n:]
    # dead reckoning may cover at most max_estimate_age_s (1 s = 5 cycles) of the gap
    assert len(after) <= 6
    assert len(hold_requests(sent)) == 1
    assert svc.status.failsafe_events and "old" in svc.status.failsafe_events[0]["reason"]


def test_nan_and_zero_positions_are_rejected_and_not_steered_on(service) -> None:
    svc, sent, wall = service
    start(svc, wall)
    for i in range(10):
        wall.t = 1000.0 + 1.0 + 0.2 * i
        svc.on_message(heartbeat(15, True))
        svc.on_message(attitude(1.0 + 0.2 * i, math.nan))
        svc.on_message(position(1.0 + 0.2 * i, 0.0, lat_e7=0))
        svc.tick()
    assert targets(sent) == []
    assert any(k.startswith("GLOBAL_POSITION_INT.") for k in svc._rejected_counts)
    assert any(k.startswith("ATTITUDE.") for k in svc._rejected_counts)


def test_link_loss_stops_steering(service) -> None:
    svc, sent, wall = service
    start(svc, wall)
    for i in range(10):
        feed(svc, wall, 1.0 + 0.2 * i, 0.4 * i)
    n = len(targets(sent))
    for i in range(1, 40):  # nothing at all arrives for 8 s
        wall.t = 1000.0 + 2.8 + 0.2 * i
        svc.tick()
    # total silence: dead reckoning for at most max_estimate_age_s + SILENCE_GRACE_S = 2 s
    assert len(targets(sent)) - n <= 11
    reasons = [e["reason"] for e in svc.status.failsafe_events]
    assert reasons and any(w in reasons[0] for w in ("link lost", "old", "invalid"))
    assert not svc.link.connected


def test_a_vehicle_found_in_guided_is_not_put_in_hold_before_we_ever_steered(service) -> None:
    svc, sent, wall = service
    # GUIDED + armed from the first heartbeat, positions flowing, parameters not yet read
    for i in range(10):
        feed(svc, wall, 1.0 + 0.2 * i, 0.4 * i)
    assert targets(sent) == [] and hold_requests(sent) == []
    svc.on_message(param("WP_SPEED", 2.0))
    for i in range(10, 20):
        feed(svc, wall, 1.0 + 0.2 * i, 0.4 * i)
    assert len(targets(sent)) >= 8
    assert hold_requests(sent) == []


def test_a_vehicle_up_for_minutes_is_not_taken_for_a_lost_link(service) -> None:
    svc, _sent, wall = service
    wall.t = 1000.0
    svc.on_message(heartbeat(15, True))  # no timestamp: timed on the unsynced clock
    wall.t = 1000.05
    svc.on_message(position(600.0, 0.0))  # the vehicle has been up for 10 minutes
    svc.tick()
    assert svc.link.connected
    assert not [e for e in svc.status.failsafe_events if e["reason"] == "link lost"]

"""The service's cycle in process: fed real pymavlink messages on a fake wall clock.

Fast checks of the rules that must never break: steer only on fresh data in GUIDED + armed,
stop and request HOLD when the position goes stale, never ask an operator-driven vehicle for
HOLD, and drop NaN telemetry with the field named. Under takeover, a booting vehicle is asked
for nothing until it reports itself armable, and a refused arm is asked again after a back-off;
GUID_TIMEOUT, which Rover does not have, is asked for once.
"""

from __future__ import annotations

import itertools
import math
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink
from support.events import Events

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


def build_service(tmp_path: Path, guidance: str) -> tuple[CompanionService, list[Any], Wall]:
    """A service 500 m short of its goal, with what it sends kept in a list."""
    cfg_path = tmp_path / "service.yaml"
    cfg_path.write_text(f"""
origin: {{lat_deg: {LAT0}, lon_deg: {LON0}}}
goals: {{waypoints: [{{x_m: 0.0, y_m: 500.0}}]}}
guidance: {guidance}
logs: {{tlog: false, events: false}}
""")
    wall = Wall()
    svc = CompanionService(load_service_config(cfg_path), wall=wall)
    sent: list[Any] = []
    svc.send = sent.append  # type: ignore[method-assign]
    svc.transport = SimpleNamespace(send=lambda data: None, peer="test")  # type: ignore[assignment]
    return svc, sent, wall


@pytest.fixture
def service(tmp_path: Path) -> tuple[CompanionService, list[Any], Wall]:
    return build_service(tmp_path, "{engagement: wait}")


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
    assert any(k.startswith("GLOBAL_POSITION_INT.") for k in svc.core.sensing.rejected_counts)
    assert any(k.startswith("ATTITUDE.") for k in svc.core.sensing.rejected_counts)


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


# -- takeover while the autopilot boots ------------------------------------------------------
EKF_ALIGNED = 167  # attitude and velocities, constant-position mode: no GPS position yet
EKF_GOOD = 831  # absolute horizontal position: GUIDED and arming can work
PREARM = mavlink.MAV_SYS_STATUS_PREARM_CHECK
REFUSAL = "Arm: AHRS: not using configured AHRS type"


def ekf(flags: int) -> Any:
    return _msg(mavlink.MAVLink_ekf_status_report_message(flags, 0.0, 0.0, 0.0, 0.0, 0.0))


def sys_status(prearm_ok: bool) -> Any:
    return _msg(mavlink.MAVLink_sys_status_message(PREARM, PREARM, PREARM if prearm_ok else 0,
                                                   0, 12600, 0, 100, 0, 0, 0, 0, 0, 0))


def statustext(text: str) -> Any:
    return _msg(mavlink.MAVLink_statustext_message(mavlink.MAV_SEVERITY_CRITICAL,
                                                   text.encode()))


def ack(command: int, result: int) -> Any:
    return _msg(mavlink.MAVLink_command_ack_message(command, result, 0, 0, 1, 191))


def commands(sent: list[Any], command: int) -> list[Any]:
    """First sends of a COMMAND_LONG (resends carry confirmation > 0)."""
    return [m for m in sent if m.get_type() == "COMMAND_LONG" and m.command == command
            and m.confirmation == 0]


def guided_requests(sent: list[Any]) -> list[Any]:
    return [m for m in commands(sent, mavlink.MAV_CMD_DO_SET_MODE) if int(m.param2) == 15]


def arm_requests(sent: list[Any]) -> list[Any]:
    return [m for m in commands(sent, mavlink.MAV_CMD_COMPONENT_ARM_DISARM) if m.param1 == 1]


def takeover_service(tmp_path: Path) -> tuple[CompanionService, list[Any], Wall, Events]:
    svc, sent, wall = build_service(tmp_path, "{engagement: takeover, arm: true}")
    events = Events()
    svc.events = events  # type: ignore[assignment]
    return svc, sent, wall, events


def test_takeover_waits_for_the_booting_vehicle_then_retries_a_refused_arm(
        tmp_path: Path) -> None:
    svc, sent, wall, events = takeover_service(tmp_path)
    hold, guided = 4, 15
    state = {"mode": hold, "armed": False, "ekf": EKF_ALIGNED, "prearm": False,
             "refuse_arm": True}
    arm_times: list[float] = []

    def vehicle_step(t_s: float) -> None:
        """One 0.2 s frame of an ArduRover that answers what the service sent."""
        n_before = len(sent)
        feed(svc, wall, t_s, 0.0, mode=state["mode"], armed=state["armed"])
        if round(t_s * 5) % 5 == 0:  # 1 Hz: the readiness reports
            svc.on_message(ekf(state["ekf"]))
            svc.on_message(sys_status(state["prearm"]))
        for m in sent[n_before:]:
            if m.get_type() != "COMMAND_LONG":
                continue
            if m.command == mavlink.MAV_CMD_DO_SET_MODE and state["ekf"] == EKF_GOOD:
                state["mode"] = int(m.param2)
                svc.on_message(ack(m.command, mavlink.MAV_RESULT_ACCEPTED))
            elif m.command == mavlink.MAV_CMD_COMPONENT_ARM_DISARM and m.confirmation == 0:
                arm_times.append(t_s)
                if state["refuse_arm"]:
                    svc.on_message(statustext(REFUSAL))
                    svc.on_message(ack(m.command, mavlink.MAV_RESULT_FAILED))
                else:
                    state["armed"] = True
                    svc.on_message(ack(m.command, mavlink.MAV_RESULT_ACCEPTED))

    svc.on_message(heartbeat(hold, False))
    svc.on_message(param("WP_SPEED", 2.0))
    t = 0.0
    for _ in range(100):  # 20 s of boot: EKF without a position, pre-arm checks failing
        t = round(t + 0.2, 3)
        vehicle_step(t)
    assert guided_requests(sent) == [] and arm_requests(sent) == []
    not_ready = [e for e in events.of("arming") if e["state"] == "not_ready"]
    assert not_ready and "EKF" in not_ready[-1]["reason"]
    state["ekf"] = EKF_GOOD  # the EKF uses the GPS; the pre-arm bit follows a second later
    for _ in range(5):
        t = round(t + 0.2, 3)
        vehicle_step(t)
    assert guided_requests(sent) == []
    state["prearm"] = True
    for _ in range(100):  # 20 s: GUIDED is accepted, every arm is refused
        t = round(t + 0.2, 3)
        vehicle_step(t)
    assert len(guided_requests(sent)) == 1 and state["mode"] == guided
    assert len(arm_times) >= 3, arm_times
    gaps = [b - a for a, b in itertools.pairwise(arm_times)]
    assert gaps[0] >= 2.0 - 1e-6 and all(b > a for a, b in itertools.pairwise(gaps))
    refused = [e for e in events.of("arming") if e["state"] == "refused"]
    assert [e["text"] for e in refused] == [REFUSAL]  # each distinct text once
    assert targets(sent) == []
    state["refuse_arm"] = False  # whatever it was has cleared: the next attempt arms
    for _ in range(200):
        t = round(t + 0.2, 3)
        vehicle_step(t)
        if targets(sent):
            break
    assert state["armed"] and targets(sent), "never armed and steered"
    assert len(guided_requests(sent)) == 1


# -- GUID_TIMEOUT: Copter's parameter; Rover's guided timeout is fixed in firmware ----------
def param_reads(sent: list[Any], name: str) -> list[Any]:
    return [m for m in sent if m.get_type() == "PARAM_REQUEST_READ"
            and m.param_id.rstrip("\x00") == name]


def test_a_vehicle_without_guid_timeout_is_asked_once_and_rovers_3_s_assumed(
        tmp_path: Path) -> None:
    svc, sent, wall, events = takeover_service(tmp_path)
    svc.on_message(heartbeat(15, True))
    svc.on_message(param("WP_SPEED", 2.0))  # GUID_TIMEOUT is never answered
    for i in range(60):  # 12 s of vehicle time, the timers ticking
        feed(svc, wall, 1.0 + 0.2 * i, 0.4 * i)
        svc.tick()
    assert len(param_reads(sent, "GUID_TIMEOUT")) == 1
    assert [e for e in events.of("warning") if "GUID_TIMEOUT" in e["text"]] == []
    (chosen,) = events.of("guid_timeout")
    assert chosen["timeout_s"] == 3.0 and "no GUID_TIMEOUT parameter" in chosen["source"]
    assert svc.core.params.guid_timeout_s() == 3.0
    assert len(targets(sent)) > 40  # and it steers as usual


def test_a_guid_timeout_parameter_is_used_where_the_vehicle_has_one(tmp_path: Path) -> None:
    svc, _sent, wall, events = takeover_service(tmp_path)
    svc.on_message(heartbeat(15, True))
    svc.on_message(param("WP_SPEED", 2.0))
    svc.on_message(param("GUID_TIMEOUT", 4.5))
    for i in range(20):
        feed(svc, wall, 1.0 + 0.2 * i, 0.4 * i)
        svc.tick()
    (chosen,) = events.of("guid_timeout")
    assert chosen == {"t_s": chosen["t_s"], "timeout_s": 4.5, "source": "GUID_TIMEOUT parameter"}
    assert svc.core.params.guid_timeout_s() == 4.5
    assert events.of("warning") == []

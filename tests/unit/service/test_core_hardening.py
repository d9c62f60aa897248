"""The guidance core's hardening wiring, alone: an outage's HOLD withdrawn once its cause has
cleared, an autopilot restart told apart from an operator, bad-data totals, an override."""

from __future__ import annotations

from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink
from unit.service.test_guidance_core import Driver, attitude, heartbeat, param, position

from papf_companion.service.config import load_service_config
from papf_companion.service.core import GuidanceCore
from papf_companion.service.vehicle_time import VehicleTime

HOLD = mavlink.ROVER_MODE_HOLD


def blackout(d: Driver, until_s: float, newest_s: float) -> None:
    """Nothing arrives: only the timers run (every 0.1 s of vehicle time)."""
    while d.t_s < until_s:
        d.t_s = round(d.t_s + 0.1, 3)
        d.outputs.append(d.core.tick(VehicleTime(d.t_s, newest_s)))


def resume(d: Driver, n: int, north0_m: float) -> None:
    t0 = d.t_s
    for i in range(n):
        d.t_s = round(t0 + 0.2 * (i + 1), 3)
        d.give(heartbeat())
        d.give(attitude(d.t_s))
        d.give(position(d.t_s, north0_m + 0.4 * i))
        d.outputs.append(d.core.tick(d.time()))


def _after(d: Driver, start: int) -> list[Any]:
    return [m for o in d.outputs[start:] for m in o.messages
            if m.get_type() == "COMMAND_LONG" and m.command == mavlink.MAV_CMD_DO_SET_MODE
            and int(m.param2) == HOLD]


def test_a_hold_asked_for_in_an_outage_is_withdrawn_once_the_cause_clears(tmp_path) -> None:
    d = Driver(tmp_path)
    d.start()
    d.sail()
    assert d.core.status.engaged
    last = d.t_s
    blackout(d, last + 4.5, last)  # past the link timeout (3 s): the link is lost
    assert d.mode_requests(HOLD), "no HOLD asked for in the outage"
    assert [e for e in d.logs("link") if e.get("state") == "lost"]
    mark = len(d.outputs)
    resume(d, 15, 4.0)
    assert not _after(d, mark), "the HOLD was delivered after the outage"
    withdrawn = [e for e in d.logs("request") if e.get("state") == "withdrawn"]
    assert withdrawn and withdrawn[0]["mode"] == "HOLD", d.logs("request")
    assert d.core.status.engaged, "guidance did not resume"
    assert mavlink.MAV_CMD_DO_SET_MODE not in d.core.link.pending_commands


def test_a_short_outage_s_hold_is_withdrawn_before_its_resend(tmp_path) -> None:
    d = Driver(tmp_path)
    d.start()
    d.sail()
    last = d.t_s
    blackout(d, last + 2.3, last)  # stale position (HOLD), link not yet lost
    assert d.mode_requests(HOLD)
    assert not [e for e in d.logs("link") if e.get("state") == "lost"]
    mark = len(d.outputs)
    resume(d, 15, 4.0)
    assert not _after(d, mark)
    assert [e for e in d.logs("request") if e.get("state") == "withdrawn"]
    assert d.core.status.engaged


def test_a_hold_still_needed_after_the_outage_is_asked_for_again(tmp_path) -> None:
    d = Driver(tmp_path)
    d.start()
    d.sail()
    last = d.t_s
    blackout(d, last + 4.5, last)
    mark = len(d.outputs)
    for _ in range(10):  # heartbeats return, positions do not: the cause remains
        d.t_s = round(d.t_s + 0.2, 3)
        d.give(heartbeat())
        d.outputs.append(d.core.tick(d.time()))
    assert _after(d, mark), "the HOLD still needed was not asked for again"
    assert not [e for e in d.logs("request") if e.get("state") == "withdrawn"]


def test_a_hold_the_vehicle_acknowledged_stands(tmp_path) -> None:
    d = Driver(tmp_path)
    d.start()
    d.sail()
    last = d.t_s
    blackout(d, last + 2.3, last)
    assert d.mode_requests(HOLD)
    ack = mavlink.MAVLink_command_ack_message(mavlink.MAV_CMD_DO_SET_MODE,
                                              mavlink.MAV_RESULT_ACCEPTED)
    ack.pack(mavlink.MAVLink(None, 1, 1))
    d.give(ack)
    resume(d, 5, 4.0)
    assert not [e for e in d.logs("request") if e.get("state") == "withdrawn"]


INITIALISING = mavlink.ROVER_MODE_INITIALIZING


def booting_heartbeat() -> Any:
    """What ArduPilot's heartbeat says while it boots: INITIALISING, disarmed, BOOT."""
    hb = mavlink.MAVLink_heartbeat_message(
        mavlink.MAV_TYPE_SURFACE_BOAT, mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA,
        mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, INITIALISING, mavlink.MAV_STATE_BOOT, 3)
    hb.pack(mavlink.MAVLink(None, 1, 1))
    return hb


def restart(d: Driver, *, boot_mode: int) -> None:
    """The autopilot restarts mid-run: a few booting heartbeats, then its boot mode."""
    for _ in range(3):
        d.t_s = round(d.t_s + 0.2, 3)
        d.give(booting_heartbeat())
        d.outputs.append(d.core.tick(d.time()))
    for _ in range(10):
        d.t_s = round(d.t_s + 0.2, 3)
        d.give(heartbeat(boot_mode, armed=False))
        d.outputs.append(d.core.tick(d.time()))


def test_an_autopilot_restart_is_logged_as_the_vehicle_s_not_the_operator_s(tmp_path) -> None:
    """Before: "GUIDED->INITIALISING by operator", and a disarm by the operator."""
    d = Driver(tmp_path)
    d.start()
    d.sail()
    assert d.core.status.engaged
    restart(d, boot_mode=mavlink.ROVER_MODE_MANUAL)
    modes = [e for e in d.logs("mode") if e["new"] == "INITIALISING"]
    assert modes and modes[0]["by"] == "vehicle", d.logs("mode")
    assert modes[0]["reason"] == "autopilot restarted"
    disarms = [e for e in d.logs("armed") if e["armed"] is False]
    assert disarms and all(e["by"] == "vehicle" for e in disarms), disarms
    assert all(e["by"] != "operator" for e in d.logs("mode") + d.logs("armed"))
    assert not d.core.engagement.operator_override
    assert not d.core.status.engaged


class TakeoverDriver(Driver):
    def __init__(self, tmp_path: Any) -> None:
        super().__init__(tmp_path)
        cfg_path = tmp_path / "service.yaml"
        cfg_path.write_text(cfg_path.read_text().replace("engagement: wait",
                                                         "engagement: takeover"))
        self.core = GuidanceCore(load_service_config(cfg_path))
        self.core.transport_open = True
        self.outputs = [self.core.out.take()]


def sail_in(d: Driver, mode: int, armed: bool, n: int, north0_m: float) -> None:
    """Telemetry with the vehicle in `mode` (nobody changes it)."""
    t0 = d.t_s
    for i in range(n):
        d.t_s = round(t0 + 0.2 * (i + 1), 3)
        d.give(heartbeat(mode, armed))
        d.give(attitude(d.t_s))
        d.give(position(d.t_s, north0_m))
        d.outputs.append(d.core.tick(d.time()))


def guided_requests(d: Driver, start: int) -> list[Any]:
    return [m for o in d.outputs[start:] for m in o.messages
            if m.get_type() == "COMMAND_LONG" and m.command == mavlink.MAV_CMD_DO_SET_MODE
            and int(m.param2) == mavlink.ROVER_MODE_GUIDED]


def test_takeover_runs_its_start_up_procedure_again_after_a_restart(tmp_path) -> None:
    d = TakeoverDriver(tmp_path)
    d.start()
    d.sail()
    assert d.core.status.engaged
    mark = len(d.outputs)
    restart(d, boot_mode=mavlink.ROVER_MODE_MANUAL)
    sail_in(d, mavlink.ROVER_MODE_MANUAL, False, 10, 4.0)
    assert guided_requests(d, mark), "takeover did not ask for GUIDED again after the restart"
    assert not d.core.engagement.operator_override


def test_wait_waits_for_the_operator_after_a_restart(tmp_path) -> None:
    d = Driver(tmp_path)
    d.start()
    d.sail()
    mark = len(d.outputs)
    restart(d, boot_mode=mavlink.ROVER_MODE_MANUAL)
    sail_in(d, mavlink.ROVER_MODE_MANUAL, False, 10, 4.0)
    asked = [m for o in d.outputs[mark:] for m in o.messages if m.get_type() == "COMMAND_LONG"
             and m.command in (mavlink.MAV_CMD_DO_SET_MODE,
                               mavlink.MAV_CMD_COMPONENT_ARM_DISARM)]
    assert not asked, asked
    assert not d.core.status.engaged


def test_an_implausible_wp_speed_is_explained_in_the_warning(tmp_path) -> None:
    d = Driver(tmp_path)
    d.give(heartbeat())
    d.give(param("WP_SPEED", 1e30))
    d.give(param("GUID_TIMEOUT", 3.0))
    d.sail()
    assert not d.sent("SET_ATTITUDE_TARGET")
    texts = [e["text"] for e in d.logs("warning") if "WP_SPEED" in e["text"]]
    assert texts and "plausible" in texts[0], texts


def test_a_home_position_off_the_globe_is_rejected_naming_the_field(tmp_path) -> None:
    d = Driver(tmp_path)
    d.start()
    home = mavlink.MAVLink_home_position_message(0, 0, 0, 0.0, 0.0, 0.0, [1.0, 0, 0, 0],
                                                 0.0, 0.0, 0.0)
    home.pack(mavlink.MAVLink(None, 1, 1))
    d.give(home)
    rejected = [e for e in d.logs("rejected") if e["message"] == "HOME_POSITION"]
    assert rejected and rejected[0]["field"] == "latitude", d.logs("rejected")
    assert d.core.sensing.rejected_counts == {"HOME_POSITION.latitude": 1}


def test_a_nav_bearing_while_we_send_heading_targets_is_an_override(tmp_path) -> None:
    """ArduRover's nav_bearing is 0 under guided heading control: a bearing means it
    navigates to a point someone else sent. Logged, said on the console, told as intent."""
    d = Driver(tmp_path)
    d.start()
    d.sail()
    assert d.core.status.engaged
    nav = mavlink.MAVLink_nav_controller_output_message(0.0, 0.0, 165, 165, 0, 0.0, 0.0, 0.0)
    nav.pack(mavlink.MAVLink(None, 1, 1))
    d.give(nav)
    d.give(nav)
    found = [e for e in d.logs("override") if e["active"]]
    assert len(found) == 1, d.logs("override")  # once, not per report
    assert "bearing 165" in found[0]["reason"]
    assert any("overridden" in n for o in d.outputs for n in o.notices)
    intents = [i for o in d.outputs for i in o.intents if i.kind == "override"]
    assert intents and intents[0].severity == 4
    d.sail()  # the heading is on our targets again: cleared
    assert [e for e in d.logs("override") if not e["active"]]


def test_a_position_target_the_service_never_sent_is_an_override(tmp_path) -> None:
    d = Driver(tmp_path)
    d.start()
    d.sail()
    pt = mavlink.MAVLink_position_target_global_int_message(
        int(d.t_s * 1000), mavlink.MAV_FRAME_GLOBAL_INT, 0, 0, 0, 0.0, 0, 0, 0, 0, 0, 0,
        0.0, 0.0)
    pt.pack(mavlink.MAVLink(None, 1, 1))
    d.give(pt)
    assert [e for e in d.logs("override") if e["active"]], d.logs("override")


def test_streams_for_override_evidence_are_requested_at_link_up(tmp_path) -> None:
    d = Driver(tmp_path)
    d.start()
    for _ in range(12):  # the requests go one at a time, each after the last one's answer
        for m in list(d.core.link.pending_commands):
            ack = mavlink.MAVLink_command_ack_message(m, mavlink.MAV_RESULT_ACCEPTED)
            ack.pack(mavlink.MAVLink(None, 1, 1))
            d.give(ack)
    asked = {int(m.param1) for m in d.sent("COMMAND_LONG")
             if m.command == mavlink.MAV_CMD_SET_MESSAGE_INTERVAL}
    assert {62, 87} <= asked, asked

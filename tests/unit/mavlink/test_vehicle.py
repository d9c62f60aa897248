"""VehicleLink: discovery, liveness, mode/arming, commands and parameters with retries."""

from __future__ import annotations

import math
from typing import Any

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from papf_companion.mavlink import messages
from papf_companion.mavlink.codec import MavCodec
from papf_companion.mavlink.events import (
    ArmedChanged,
    CommandResult,
    LinkLost,
    LinkUp,
    ModeChanged,
    ParamReceived,
    ParamRequestFailed,
    StatusText,
    VehicleRebooted,
)
from papf_companion.mavlink.vehicle import VehicleLink

ARMED = mavlink.MAV_MODE_FLAG_SAFETY_ARMED | mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED


def _from(system: int, component: int, msg: Any) -> Any:
    """``msg`` as it arrives from (system, component): packed and parsed for real."""
    (decoded,) = MavCodec().feed(msg.pack(mavlink.MAVLink(None, system, component)))
    return decoded


def _autopilot_hb(mode: int = 4, base_mode: int = 1, system: int = 1) -> Any:
    return _from(system, 1, mavlink.MAVLink_heartbeat_message(
        mavlink.MAV_TYPE_SURFACE_BOAT, mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA, base_mode, mode,
        mavlink.MAV_STATE_STANDBY, 3))


def _ack(command: int, result: int, target: tuple[int, int] = (1, 191)) -> Any:
    return _from(1, 1, mavlink.MAVLink_command_ack_message(command, result, 0, 0, *target))


def _up(link: VehicleLink, now_s: float = 0.0) -> VehicleLink:
    link.on_message(_autopilot_hb(), now_s)
    return link


def test_learns_the_autopilot_and_ignores_gcs_own_echo_and_others() -> None:
    link = VehicleLink()
    gcs = _from(255, 190, mavlink.MAVLink_heartbeat_message(6, 8, 0, 0, 0, 3))
    echo = _from(1, 191, messages.companion_heartbeat())
    assert link.on_message(gcs, 0.0) == [] and link.on_message(echo, 0.1) == []
    assert link.target is None and not link.connected
    events = link.on_message(_autopilot_hb(mode=4), 0.2)
    assert events == [LinkUp(1, 1), ModeChanged(None, "HOLD"), ArmedChanged(False)]
    assert (link.vehicle_type, link.system_status) == (11, mavlink.MAV_STATE_STANDBY)
    other = _autopilot_hb(mode=15, system=2)
    assert link.on_message(other, 0.3) == [] and link.mode_name == "HOLD"
    assert link.counters["other_source"] == 3


def test_wanted_system_id_is_respected() -> None:
    link = VehicleLink(target_system=2)
    assert link.on_message(_autopilot_hb(system=1), 0.0) == []
    assert link.on_message(_autopilot_hb(system=2), 0.0)[0] == LinkUp(2, 1)


@pytest.mark.parametrize("timeout_s", [3.0, 1.0])
def test_link_lost_after_the_timeout_and_back_up(timeout_s: float) -> None:
    link = _up(VehicleLink(link_timeout_s=timeout_s), now_s=10.0)
    assert link.tick(10.0 + timeout_s - 0.01)[0] == []
    events, _ = link.tick(10.0 + timeout_s + 0.5)
    assert events == [LinkLost(pytest.approx(timeout_s + 0.5))]
    assert not link.connected
    assert link.tick(20.0)[0] == []  # reported once
    assert link.on_message(_autopilot_hb(), 21.0) == [LinkUp(1, 1)]


def test_mode_and_arming_changes() -> None:
    link = _up(VehicleLink())
    assert link.on_message(_autopilot_hb(mode=15), 1.0) == [ModeChanged("HOLD", "GUIDED")]
    assert link.on_message(_autopilot_hb(mode=15, base_mode=ARMED), 2.0) == \
        [ArmedChanged(True)]
    assert link.on_message(_autopilot_hb(mode=15, base_mode=ARMED), 3.0) == []
    assert (link.mode, link.mode_name, link.armed) == (15, "GUIDED", True)


def test_companion_heartbeat_once_per_interval_when_asked() -> None:
    assert VehicleLink().tick(0.0)[1] == []  # by default the caller sends its own
    link = VehicleLink(heartbeat_interval_s=1.0)
    beats = [t for t in (0.0, 0.5, 0.99, 1.0, 1.7, 2.0, 2.2)
             if any(msg.get_type() == "HEARTBEAT" for msg in link.tick(t)[1])]
    assert beats == [0.0, 1.0, 2.0]


def test_command_retries_with_confirmation_then_times_out() -> None:
    link = _up(VehicleLink())
    first = messages.set_mode(1, 1, 15)
    assert link.send_command(first, 0.0) == [first]
    sent = []
    events = []
    for t in (0.5, 1.0, 1.5, 2.0, 3.0, 3.5, 4.0):
        ev, out = link.tick(t)
        events += ev
        sent += [(t, msg.confirmation) for msg in out if msg.get_type() == "COMMAND_LONG"]
        link.on_message(_autopilot_hb(), t)
    assert sent == [(1.0, 1), (2.0, 2), (3.0, 3)]
    assert events == [CommandResult(176, -1, False, True)]
    assert link.pending_commands == ()


def test_ack_completes_and_duplicates_or_foreign_acks_are_ignored() -> None:
    link = _up(VehicleLink(link_timeout_s=100.0))
    link.send_command(messages.arm(1, 1, True), 0.0)
    assert link.on_message(_ack(400, 0, target=(255, 190)), 0.1) == []  # for a GCS
    assert link.on_message(_ack(400, 0), 0.2) == [CommandResult(400, 0, True, False)]
    assert link.on_message(_ack(400, 0), 0.3) == []
    assert (link.counters["ack_not_for_us"], link.counters["ack_unexpected"]) == (1, 1)
    assert link.tick(5.0)[0] == []


@pytest.mark.parametrize("result", [1, 2, 3, 4])
def test_refusals_are_reported_not_retried(result: int) -> None:
    link = _up(VehicleLink())
    link.send_command(messages.set_mode(1, 1, 10), 0.0)
    assert link.on_message(_ack(176, result), 0.2) == [CommandResult(176, result, False, False)]
    assert [m for m in link.tick(1.5)[1] if m.get_type() == "COMMAND_LONG"] == []


def test_in_progress_stops_resends_until_the_final_ack() -> None:
    link = _up(VehicleLink())
    link.send_command(messages.command_long(1, 1, 241), 0.0)
    assert link.on_message(_ack(241, mavlink.MAV_RESULT_IN_PROGRESS), 0.5) == []
    for t in (1.0, 2.0, 3.0):
        link.on_message(_autopilot_hb(), t)
        events, out = link.tick(t)
        assert events == [] and not [m for m in out if m.get_type() == "COMMAND_LONG"]
    assert link.on_message(_ack(241, 0), 3.2) == [CommandResult(241, 0, True, False)]


def test_in_progress_without_a_final_ack_times_out() -> None:
    link = _up(VehicleLink(command_timeout_s=1.0, command_retries=1))
    link.send_command(messages.command_long(1, 1, 241), 0.0)
    link.on_message(_ack(241, mavlink.MAV_RESULT_IN_PROGRESS), 0.5)
    link.on_message(_autopilot_hb(), 2.0)
    assert link.tick(2.4)[0] == []
    assert link.tick(2.5)[0] == [CommandResult(241, -1, False, True)]


def test_send_command_refuses_other_messages() -> None:
    with pytest.raises(ValueError, match="COMMAND_LONG or COMMAND_INT"):
        VehicleLink().send_command(messages.companion_heartbeat(), 0.0)


def _param(name: str, value: float) -> Any:
    return _from(1, 1, mavlink.MAVLink_param_value_message(name.encode(), value, 9, 900, 65535))


def test_params_wait_for_the_link_then_retry_until_answered() -> None:
    link = VehicleLink(param_timeout_s=1.0)
    assert link.request_params(["WP_SPEED", "GUID_TIMEOUT"], 0.0) == []
    _up(link, 0.5)
    out = link.tick(0.5)[1]
    assert sorted(m.param_id for m in out if m.get_type() == "PARAM_REQUEST_READ") == \
        ["GUID_TIMEOUT", "WP_SPEED"]
    assert link.on_message(_param("WP_SPEED", 5.0), 0.6) == [ParamReceived("WP_SPEED", 5.0)]
    assert [m for m in link.tick(1.0)[1] if m.get_type() == "PARAM_REQUEST_READ"] == []
    again = [m.param_id for m in link.tick(1.6)[1] if m.get_type() == "PARAM_REQUEST_READ"]
    assert again == ["GUID_TIMEOUT"]
    assert link.params == {"WP_SPEED": 5.0}
    assert link.pending_params == ("GUID_TIMEOUT",)


def test_a_parameter_that_never_comes_is_reported() -> None:
    link = _up(VehicleLink(param_timeout_s=1.0, param_retries=2, link_timeout_s=100.0))
    requests = len(link.request_params(["NO_SUCH"], 0.0))
    failed = []
    for t in range(1, 6):
        events, out = link.tick(float(t))
        requests += sum(m.get_type() == "PARAM_REQUEST_READ" for m in out)
        failed += events
    assert requests == 3
    assert failed == [ParamRequestFailed("NO_SUCH", 3)]


def test_an_optional_parameter_is_asked_for_once() -> None:
    """retries=0: a parameter the firmware may not have (Rover has no GUID_TIMEOUT)."""
    link = _up(VehicleLink(param_timeout_s=1.0, param_retries=5, link_timeout_s=100.0))
    requests = len(link.request_params(["GUID_TIMEOUT"], 0.0, retries=0))
    requests += len(link.request_params(["WP_SPEED"], 0.0))
    failed = []
    for t in range(1, 10):
        events, out = link.tick(float(t))
        requests += sum(m.get_type() == "PARAM_REQUEST_READ" and m.param_id == "GUID_TIMEOUT"
                        for m in out)
        failed += [e for e in events if isinstance(e, ParamRequestFailed)]
    assert requests == 2  # one each before the ticks; WP_SPEED's re-reads are not counted
    assert failed == [ParamRequestFailed("GUID_TIMEOUT", 1), ParamRequestFailed("WP_SPEED", 6)]


def _ekf(flags: int) -> Any:
    return _from(1, 1, mavlink.MAVLink_ekf_status_report_message(flags, 0, 0, 0, 0, 0))


def _sys_status(present: int, health: int) -> Any:
    return _from(1, 1, mavlink.MAVLink_sys_status_message(present, present, health, 0, 0, 0,
                                                          0, 0, 0, 0, 0, 0, 0))


def test_readiness_from_the_ekf_flags_and_the_prearm_bit() -> None:
    link = _up(VehicleLink())
    assert link.readiness().ready is None  # nothing reported yet
    prearm = mavlink.MAV_SYS_STATUS_PREARM_CHECK
    link.on_message(_sys_status(0, 0), 0.1)  # a SYS_STATUS without the bit says nothing
    assert link.readiness().ready is None
    for flags, why in [(1024, "not initialised"), (0, "no absolute position"),
                       (167, "no absolute position"),  # aligned, constant-position mode
                       (831 | 128, "no absolute position")]:
        link.on_message(_ekf(flags), 0.2)
        ready = link.readiness()
        assert ready.ready is False and why in ready.reason, (flags, ready)
    link.on_message(_ekf(831), 0.3)  # attitude, velocity, absolute position
    assert link.readiness().ready is True
    link.on_message(_sys_status(prearm, 0), 0.4)
    ready = link.readiness()
    assert ready.ready is False and "pre-arm" in ready.reason
    link.on_message(_sys_status(prearm, prearm), 0.5)
    assert link.readiness().ready is True


def test_no_param_attempts_are_spent_while_the_link_is_down() -> None:
    link = _up(VehicleLink(param_retries=1, link_timeout_s=1.0))
    assert len(link.request_params(["WP_SPEED"], 0.0)) == 1
    assert link.tick(2.0)[0] == [LinkLost(pytest.approx(2.0))]
    for t in (5.0, 8.0):
        events, out = link.tick(t)
        assert events == [] and all(m.get_type() == "HEARTBEAT" for m in out)
    link.on_message(_autopilot_hb(), 10.0)
    assert [m.param_id for m in link.tick(10.0)[1] if m.get_type() == "PARAM_REQUEST_READ"] \
        == ["WP_SPEED"]
    link.on_message(_autopilot_hb(), 10.9)
    assert link.tick(11.0)[0] == [ParamRequestFailed("WP_SPEED", 2)]


def test_bad_param_name_fails_at_the_call() -> None:
    with pytest.raises(ValueError, match="parameter name"):
        VehicleLink().request_params([""], 0.0)


def _text(text: str, chunk_id: int = 0, seq: int = 0, severity: int = 6) -> Any:
    return _from(1, 1, mavlink.MAVLink_statustext_message(severity, text.encode(), chunk_id,
                                                          seq))


def test_statustext_plain_chunked_and_lost_last_chunk() -> None:
    link = _up(VehicleLink(link_timeout_s=100.0))
    assert link.on_message(_text("ArduPilot Ready"), 0.0) == [StatusText(6, "ArduPilot Ready")]
    long_text = "PreArm: " + "x" * 70
    assert link.on_message(_text(long_text[:50], 7, 0, 2), 0.1) == []
    assert link.on_message(_text(long_text[50:], 7, 1, 2), 0.2) == [StatusText(2, long_text)]
    link.on_message(_text("y" * 50, 8, 0), 1.0)
    assert link.tick(2.0)[0] == []
    assert link.tick(3.5)[0] == [StatusText(6, "y" * 50)]
    assert [t.text for t in link.statustexts] == ["ArduPilot Ready", long_text, "y" * 50]


def test_messages_from_others_do_not_count() -> None:
    link = _up(VehicleLink())
    assert link.on_message(_from(255, 190, mavlink.MAVLink_statustext_message(6, b"gcs")),
                           0.0) == []


def _attitude(boot_ms: int) -> Any:
    return _from(1, 1, mavlink.MAVLink_attitude_message(boot_ms, 0, 0, 0, 0, 0, 0))


def test_reboot_when_boot_time_goes_back_in_a_consistent_stream() -> None:
    link = _up(VehicleLink())
    assert link.on_message(_attitude(100_000), 0.0) == []
    assert link.on_message(_attitude(99_950), 0.1) == []  # messages slightly out of order
    assert link.on_message(_attitude(1_200), 0.2) == []  # one message: not yet
    assert link.on_message(_attitude(1_300), 0.3) == []
    assert link.on_message(_attitude(1_400), 0.4) == [VehicleRebooted()]
    assert link.time_boot_ms == 1_400
    link.on_message(_attitude(2**32 - 500), 0.5)
    link.on_message(_attitude(2**32 - 400), 0.6)
    assert link.on_message(_attitude(2**32 - 300), 0.7) == []  # a stream far ahead: followed
    assert link.on_message(_attitude(300), 0.8) == []  # uint32 wrap after 49.7 days


def test_one_message_stamped_in_the_past_is_not_a_reboot() -> None:
    link = _up(VehicleLink())
    link.on_message(_attitude(100_000), 0.0)
    assert link.on_message(_attitude(95_000), 0.1) == []  # 5 s in the past, alone
    assert link.on_message(_attitude(100_100), 0.2) == []
    assert link.counters["bad_boot_time"] == 1 and link.time_boot_ms == 100_100


def test_the_firmware_banner_confirms_a_reboot_at_once() -> None:
    link = _up(VehicleLink())
    link.on_message(_attitude(600_000), 0.0)
    banner = _from(1, 1, mavlink.MAVLink_statustext_message(6, b"ArduRover V4.5.7 (2a3dc4b7)"))
    link.on_message(banner, 0.1)
    assert link.on_message(_attitude(1_500), 0.2) == [VehicleRebooted()]


def test_a_spoofed_heartbeat_from_the_autopilots_ids_changes_nothing() -> None:
    """(1,1) of type GCS with autopilot INVALID is not the vehicle in MANUAL, disarmed."""
    link = _up(VehicleLink())
    link.on_message(_autopilot_hb(mode=15, base_mode=ARMED), 1.0)
    assert (link.mode_name, link.armed) == ("GUIDED", True)
    spoof = _from(1, 1, mavlink.MAVLink_heartbeat_message(
        mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0, 3))
    assert link.on_message(spoof, 1.1) == []
    assert (link.mode_name, link.armed) == ("GUIDED", True)
    assert link.counters["bad_identity"] == 1
    assert link.last_heartbeat_s == 1.0  # nor does it keep the link alive


def test_a_component_other_than_1_is_not_locked_on_by_default() -> None:
    """A (1,2) "autopilot" heard first is not the autopilot; (1,1) is then found."""
    link = VehicleLink()
    other = _from(1, 2, mavlink.MAVLink_heartbeat_message(
        mavlink.MAV_TYPE_SURFACE_BOAT, mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA, 0, 0, 0, 3))
    assert link.on_message(other, 0.0) == [] and link.target is None
    assert link.on_message(_autopilot_hb(), 0.1)[0] == LinkUp(1, 1)


def test_non_ardupilot_autopilots_need_the_override() -> None:
    px4 = _from(1, 1, mavlink.MAVLink_heartbeat_message(
        mavlink.MAV_TYPE_SURFACE_BOAT, mavlink.MAV_AUTOPILOT_PX4, 0, 0, 0, 3))
    assert VehicleLink().on_message(px4, 0.0) == []
    link = VehicleLink(autopilot_ids=None)
    assert link.on_message(px4, 0.0)[0] == LinkUp(1, 1)
    onboard = _from(1, 5, mavlink.MAVLink_heartbeat_message(
        mavlink.MAV_TYPE_SURFACE_BOAT, mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA, 0, 0, 0, 3))
    assert VehicleLink(autopilot_component=5).on_message(onboard, 0.0)[0] == LinkUp(1, 5)


def test_bad_times_and_settings_are_refused() -> None:
    with pytest.raises(ValueError, match="now_s must be finite"):
        VehicleLink().tick(math.nan)
    with pytest.raises(ValueError, match="link_timeout_s must be"):
        VehicleLink(link_timeout_s=0.0)
    with pytest.raises(ValueError, match="command_retries must be"):
        VehicleLink(command_retries=-1)


# -- against sitl_boat's autopilot, bytes both ways, simulated time -------------------------
def test_boot_guided_arm_heading_and_hold_on_the_simulated_boat(driver: Any) -> None:
    s = driver.boot()
    assert s.link.target == (1, 1)
    s.peer.send(s.link.request_params(["WP_SPEED"], s.peer.now_s))
    s.run_until(lambda: "WP_SPEED" in s.link.params, 3.0)
    wp_speed = s.link.params["WP_SPEED"]
    assert wp_speed == pytest.approx(s.peer.ap.wp_speed_mps)
    assert s.command(messages.set_mode(1, 1, messages.mode_number("GUIDED"))) == \
        CommandResult(176, 0, True, False)
    assert s.command(messages.arm(1, 1, True)) == CommandResult(400, 0, True, False)
    s.run_until(lambda: s.link.mode_name == "GUIDED" and s.link.armed, 2.0)
    heading_enu = math.radians(30.0)  # 60 deg compass
    for _ in range(100):  # 10 s at 10 Hz, a planner's rate
        s.peer.send([messages.attitude_target_heading(
            1, 1, heading_enu, 0.8 * wp_speed, wp_speed, s.link.time_boot_ms or 0)])
        s.run(0.1)
    compass_deg = math.degrees(s.peer.world.compass_heading_rad()) % 360.0
    assert compass_deg == pytest.approx(60.0, abs=5.0)
    assert s.peer.world.state.speed_mps > 0.5 * wp_speed
    assert s.command(messages.set_mode(1, 1, messages.mode_number("HOLD"))).accepted
    s.run_until(lambda: s.link.mode_name == "HOLD", 2.0)
    kinds = {type(e) for e in s.events}
    assert {LinkUp, ModeChanged, ArmedChanged, ParamReceived, StatusText} <= kinds


def test_guided_before_the_position_estimate_is_accepted_but_arming_is_refused(
        make_driver: Any) -> None:
    """As on ArduRover: a disarmed vehicle takes GUIDED at once; arming waits for the EKF."""
    s = make_driver()
    s.run_until(lambda: s.link.mode_name not in (None, "INITIALISING"), 5.0)
    assert not s.peer.ap.est.position_ok
    assert s.command(messages.set_mode(1, 1, 15)).accepted
    result = s.command(messages.arm(1, 1, True))
    assert (result.result, result.accepted) == (mavlink.MAV_RESULT_FAILED, False)


def test_lost_command_frames_are_resent(driver: Any) -> None:
    s = driver.boot()
    lost = []

    def drop_first_two(msg: Any) -> bool:
        if msg.get_type() == "COMMAND_LONG" and len(lost) < 2:
            lost.append(msg.confirmation)
            return True
        return False

    s.peer.drop_up = drop_first_two
    assert s.command(messages.set_mode(1, 1, 15)).accepted
    assert lost == [0, 1]
    assert [m.confirmation for m in s.peer.sent if m.get_type() == "COMMAND_LONG"] == [0, 1, 2]


def test_silent_vehicle_is_link_lost_in_vehicle_time(driver: Any) -> None:
    s = driver.boot()
    s.peer.drop_down = lambda msg: True
    events = s.run(3.5)
    assert [e for e in events if isinstance(e, LinkLost)] == [LinkLost(pytest.approx(3.02,
                                                                                      abs=0.05))]


@pytest.mark.parametrize("value", [1e30, 0.0, -2.0, 51.0])
def test_an_implausible_wp_speed_is_refused_counted_and_explained(value: float) -> None:
    link = _up(VehicleLink())
    events = link.on_message(_param("WP_SPEED", value), 0.1)
    assert len(events) == 1 and math.isnan(events[0].value)
    assert math.isnan(link.params["WP_SPEED"])
    assert link.counters["bad_param"] == 1
    assert "WP_SPEED" in link.param_problems["WP_SPEED"] and "plausible" in \
        link.param_problems["WP_SPEED"]
    link.on_message(_param("WP_SPEED", 2.5), 0.2)
    assert link.params["WP_SPEED"] == 2.5 and "WP_SPEED" not in link.param_problems


def test_a_withdrawn_command_is_not_resent_late() -> None:
    """A HOLD asked for during an outage must not arrive after the outage is over."""
    link = _up(VehicleLink(command_timeout_s=1.0, command_retries=3))
    link.send_command(messages.set_mode(1, 1, 4), 0.0)
    assert link.cancel_command(mavlink.MAV_CMD_DO_SET_MODE)
    events, out = link.tick(1.5)
    assert [m for m in out if m.get_type() == "COMMAND_LONG"] == []
    assert not [e for e in events if isinstance(e, CommandResult)]
    assert link.pending_commands == () and not link.cancel_command(mavlink.MAV_CMD_DO_SET_MODE)


def test_a_reboot_seen_in_the_heartbeat_is_the_vehicles_doing() -> None:
    """GUIDED -> INITIALISING and the disarm with it are a restart, not the operator."""
    link = _up(VehicleLink())
    link.on_message(_autopilot_hb(mode=15, base_mode=ARMED), 0.5)
    link.on_message(_attitude(600_000), 0.6)
    boot = _from(1, 1, mavlink.MAVLink_heartbeat_message(
        mavlink.MAV_TYPE_SURFACE_BOAT, mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA, 1,
        mavlink.ROVER_MODE_INITIALIZING, mavlink.MAV_STATE_BOOT, 3))
    events = link.on_message(boot, 1.0)
    assert ModeChanged("GUIDED", "INITIALISING", reboot=True) in events
    assert ArmedChanged(False, reboot=True) in events
    assert link.on_message(_attitude(900), 1.1) == [VehicleRebooted()]  # at once
    # the boot then selects the initial mode: not a restart, and old is INITIALISING
    events = link.on_message(_autopilot_hb(mode=0), 2.0)
    assert events == [ModeChanged("INITIALISING", "MANUAL")]

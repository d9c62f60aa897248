"""Modes, arming and pre-arm checks, HEARTBEAT contents."""

from __future__ import annotations

from sitl_boat.autopilot import Mode


def test_boot_heartbeat_is_a_disarmed_boat_in_manual(harness) -> None:
    h = harness
    h.run(1.1)
    hb = h.msgs("HEARTBEAT")[-1]
    assert (hb.type, hb.autopilot) == (11, 3)
    assert hb.custom_mode == 0
    assert hb.base_mode == 1 | 64  # custom mode + manual input, not armed
    assert hb.system_status == 4


def test_guided_before_position_estimate_is_failed(harness) -> None:
    h = harness.past_init()
    assert not h.ap.est.position_ok
    assert h.set_mode(Mode.GUIDED) == 4
    assert "Flight mode change failed" in h.texts()
    h.boot()
    assert h.set_mode(Mode.GUIDED) == 0


def test_arming_needs_gps_and_position_unless_forced(harness) -> None:
    h = harness.past_init()
    assert h.arm() == 4
    assert "PreArm: GPS 1: Bad fix" in h.texts()
    sys_status = h.msgs("SYS_STATUS")
    assert not sys_status or not sys_status[-1].onboard_control_sensors_health & 0x10000000
    assert h.arm(force=True) == 0
    assert h.ap.armed
    assert h.arm() == 0  # already armed: ACCEPTED
    assert h.command(400, 0) == 0
    assert not h.ap.armed
    assert h.command(400, 3) == 3  # neither arm nor disarm


def test_arming_after_boot_and_heartbeat_bits(harness) -> None:
    h = harness.boot()
    h.run(1.0)
    assert h.msgs("SYS_STATUS")[-1].onboard_control_sensors_health & 0x10000000
    assert h.arm() == 0
    assert h.set_mode(Mode.GUIDED) == 0
    h.clear()
    h.run(1.05)
    hb = h.msgs("HEARTBEAT")[-1]
    assert hb.custom_mode == 15
    assert hb.base_mode == 1 | 8 | 128
    assert h.set_mode(Mode.HOLD) == 0
    h.clear()
    h.run(1.05)
    hb = h.msgs("HEARTBEAT")[-1]
    assert (hb.custom_mode, hb.base_mode, hb.system_status) == (4, 1 | 128, 3)


def test_legacy_set_mode_ack_carries_command_11(harness) -> None:
    h = harness.boot()
    h.send(h.gcs.set_mode_encode(1, 1, 15))
    ack = h.msgs("COMMAND_ACK")[-1]
    assert (ack.command, ack.result) == (11, 0)
    assert h.ap.mode == Mode.GUIDED
    h.send(h.gcs.set_mode_encode(1, 0, 4))  # no custom-mode flag -> DENIED
    assert h.msgs("COMMAND_ACK")[-1].result == 2


def test_unknown_or_unavailable_mode_numbers_fail(harness) -> None:
    h = harness.boot()
    for number in (2, 6, 9, 13, 16, 99):
        assert h.set_mode(number) == 4, number
    assert h.command(176, 0, 15) == 2  # custom mode flag missing


def test_auto_without_mission_fails(harness) -> None:
    h = harness.boot()
    assert h.set_mode(Mode.AUTO) == 4
    assert "No Mission. Can't set AUTO." in h.texts()


def test_rtl_drives_home_and_loiters(harness) -> None:
    h = harness.ready_guided()
    h.world.set_position(30.0, -60.0)
    h.run(2.0)
    assert h.command(20) == 0
    assert h.ap.mode == Mode.RTL
    h.run_until(lambda: "Reached destination" in h.texts(), 120.0)
    home = h.ap.home
    s = h.world.state
    assert abs(s.x_east_m - home.x_east_m) < 4 and abs(s.y_north_m - home.y_north_m) < 4
    assert h.ap.nav.submode == "loiter"


def test_disarmed_vehicle_does_not_move(harness) -> None:
    h = harness.boot()
    assert h.set_mode(Mode.GUIDED) == 0
    h.send(h.gcs.set_attitude_target_encode(0, 1, 1, 39, [1, 0, 0, 0], 0, 0, 0, 1.0))
    h.run(2.0)
    assert h.world.own.speed_mps < 0.2

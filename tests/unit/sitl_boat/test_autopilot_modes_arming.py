"""Modes, arming and pre-arm checks, HEARTBEAT contents."""

from __future__ import annotations

import dataclasses

from sitl_boat.autopilot import Mode
from sitl_boat.scenario import SensorParams, default_scenario


def test_boot_heartbeat_is_a_disarmed_boat_in_manual(harness) -> None:
    h = harness
    h.run(1.1)
    hb = h.msgs("HEARTBEAT")[-1]
    assert (hb.type, hb.autopilot) == (11, 3)
    assert hb.custom_mode == 0
    assert hb.base_mode == 1 | 64  # custom mode + manual input, not armed
    assert hb.system_status == 4


PREARM = 0x10000000  # MAV_SYS_STATUS_PREARM_CHECK


def _late_gps(make_harness, lock_s: float):
    """A harness whose GPS takes ``lock_s`` to its fix (and whose EKF then waits 10 s)."""
    sc = dataclasses.replace(default_scenario(),
                             sensors=SensorParams(gps_lock_time_s=lock_s, gps_rate_hz=5.0))
    return make_harness(scenario=sc, ekf_settle_s=10.0)


def test_guided_is_accepted_disarmed_before_the_estimate_and_arming_waits(make_harness) -> None:
    """Mode::enter skips its estimate checks while disarmed and ModeGuided::_enter always
    succeeds (a boat with no location yet stops instead of loitering), so GUIDED is ACCEPTED
    as soon as the boot is over. Arming is what waits: FAILED, with AP_Arming's "Arm: ..."
    texts (severity CRITICAL) after the ACK, until the EKF uses the GPS."""
    h = make_harness(ekf_settle_s=10.0).past_init()
    assert not h.ap.est.have_fix
    assert h.set_mode(Mode.GUIDED) == 0
    assert h.ap.mode == Mode.GUIDED and h.ap.nav.submode == "stop"
    assert "Flight mode change failed" not in h.texts()
    h.clear()
    assert h.arm() == 4
    assert h.texts() == ["Arm: GPS 1: Bad fix"]
    assert [m.severity for m in h.msgs("STATUSTEXT")] == [2]
    assert [m.get_type() for _, m in h.out] == ["COMMAND_ACK", "STATUSTEXT"]
    h.run_until(lambda: h.ap.est.have_fix, 5.0)
    h.run(0.5)
    assert not h.ap.est.position_ok and h.ap.home is not None
    h.clear()
    assert h.arm() == 4
    assert h.texts() == ["Arm: AHRS: not using configured AHRS type"]
    h.boot()
    h.clear()
    assert h.arm() == 0
    assert h.texts() == ["Throttle armed"]
    assert [m.get_type() for _, m in h.out] == ["COMMAND_ACK", "STATUSTEXT"]
    assert h.ap.armed and h.ap.mode == Mode.GUIDED


def test_guided_after_the_gps_fix_loiters_and_a_timeout_without_location_stops(
        make_harness) -> None:
    h = _late_gps(make_harness, 3.0).past_init()
    assert h.set_mode(Mode.GUIDED) == 0 and h.ap.nav.submode == "stop"
    h.send(h.gcs.set_attitude_target_encode(0, 1, 1, 39, [1, 0, 0, 0], 0, 0, 0, 0.5))
    assert h.ap.nav.submode == "heading"  # targets are taken, disarmed or not
    h.run(1.5)
    assert "target not received last 3secs, stopping" not in h.texts()
    h.run_until(lambda: "target not received last 3secs, stopping" in h.texts(), 3.0)
    assert h.ap.est.have_fix and h.ap.nav.submode == "loiter"  # a location by now
    h2 = _late_gps(make_harness, 8.0).past_init()
    assert h2.set_mode(Mode.GUIDED) == 0
    h2.send(h2.gcs.set_attitude_target_encode(0, 1, 1, 39, [1, 0, 0, 0], 0, 0, 0, 0.5))
    h2.run_until(lambda: "target not received last 3secs, stopping" in h2.texts(), 4.0)
    assert not h2.ap.est.have_fix and h2.ap.nav.submode == "stop"


def test_disarmed_mode_changes_follow_each_modes_own_enter(make_harness) -> None:
    """Disarmed, only a mode's _enter can refuse: LOITER needs a location (ModeLoiter: the
    stopping point), RTL home, SMART_RTL an EKF origin and a path, AUTO a mission."""
    h = make_harness(ekf_settle_s=10.0).past_init()
    assert not h.ap.est.have_fix
    for mode in (Mode.LOITER, Mode.RTL, Mode.SMART_RTL, Mode.AUTO):
        assert h.set_mode(mode) == 4, mode
    for mode in (Mode.ACRO, Mode.STEERING, Mode.SIMPLE, Mode.HOLD, Mode.GUIDED, Mode.MANUAL):
        assert h.set_mode(mode) == 0, mode
    h.run_until(lambda: h.ap.est.have_fix, 5.0)
    h.run(0.5)
    assert not h.ap.est.position_ok and h.ap.home is not None
    assert h.set_mode(Mode.LOITER) == 0 and h.ap.nav.submode == "loiter"
    assert h.set_mode(Mode.RTL) == 0
    assert h.set_mode(Mode.SMART_RTL) == 4


def test_armed_mode_changes_need_the_estimate(make_harness) -> None:
    """Armed, Mode::enter asks POSITION_MODES (SIMPLE among them) for a position estimate and
    ACRO/STEERING for a velocity, which EKF3 flags from its alignment (5.9 s) on."""
    h = _late_gps(make_harness, 8.0).past_init()
    assert h.arm() == 0  # MANUAL needs neither: no GPS or AHRS check
    assert h.ap.armed
    h.clear()
    assert h.set_mode(Mode.GUIDED) == 4
    assert h.texts() == ["Flight mode change failed"]
    assert h.set_mode(Mode.ACRO) == 4  # EKF not aligned yet: no velocity
    assert h.set_mode(Mode.HOLD) == 0 and h.set_mode(Mode.MANUAL) == 0
    h.run_until(lambda: h.now >= 6.0, 6.0)
    assert not h.ap.est.have_fix
    assert h.set_mode(Mode.ACRO) == 0 and h.set_mode(Mode.STEERING) == 0
    for mode in (Mode.SIMPLE, Mode.LOITER, Mode.GUIDED, Mode.AUTO):
        assert h.set_mode(mode) == 4, mode
    h.boot()
    assert h.set_mode(Mode.GUIDED) == 0


def test_rtl_and_smart_rtl_are_not_armable_and_smart_rtl_needs_an_armed_start(harness) -> None:
    h = harness.boot()
    assert h.set_mode(Mode.SMART_RTL) == 4  # AP_SmartRTL starts its path at arming
    assert h.set_mode(Mode.RTL) == 0
    h.clear()
    assert h.arm() == 4
    assert h.texts() == ["Arm: Mode not armable"]
    assert h.set_mode(Mode.HOLD) == 0 and h.arm() == 0
    assert h.set_mode(Mode.SMART_RTL) == 0


def test_forced_unchecked_and_repeated_arming(make_harness) -> None:
    h = make_harness(ekf_settle_s=10.0).past_init()
    assert h.set_mode(Mode.GUIDED) == 0
    h.clear()
    assert h.arm(force=True) == 0  # 21196 skips the checks
    assert h.texts() == ["Throttle armed"]
    assert h.arm() == 0  # already armed: ACCEPTED, nothing said
    assert h.command(400, 0) == 0 and not h.ap.armed
    assert h.command(400, 0) == 0  # already disarmed
    assert h.texts() == ["Throttle armed", "Throttle disarmed"]
    assert h.command(400, 3) == 3  # neither arm nor disarm
    h.send(h.gcs.param_set_encode(1, 1, b"ARMING_CHECK", 0, 6))
    h.clear()
    assert h.arm() == 0
    assert h.texts() == ["Warning: Arming Checks Disabled", "Throttle armed"]
    h.send(h.gcs.param_set_encode(1, 1, b"ARMING_CHECK", 1, 6))
    assert h.command(400, 0) == 0
    h.send(h.gcs.param_set_encode(1, 1, b"WP_SPEED", 0, 9))
    h.clear()
    assert h.arm() == 4  # every failing group is reported
    assert h.texts() == ["Arm: GPS 1: Bad fix", "Arm: WP_SPEED too low"]


def test_prearm_bit_and_prearm_texts_follow_the_checks_at_1_hz(make_harness) -> None:
    """GCS::update_sensor_status_flags: the pre-arm bit is present always, enabled while
    ARMING_CHECK is not 0, healthy while armed or while the checks passed at their last
    1 Hz run. AP_Arming::update repeats failures as "PreArm: ..." every 30 s, and 4 s after
    the last display when they have just started to fail."""
    h = make_harness(ekf_settle_s=100.0).past_init()
    h.run(1.5)
    st = h.msgs("SYS_STATUS")[-1]
    assert st.onboard_control_sensors_enabled & PREARM
    assert st.onboard_control_sensors_health & PREARM  # MANUAL: nothing to wait for
    assert not [t for t in h.texts() if t.startswith("PreArm")]
    assert h.set_mode(Mode.GUIDED) == 0
    h.clear()
    h.run(3.05)
    st = h.msgs("SYS_STATUS")[-1]
    assert st.onboard_control_sensors_enabled & PREARM
    assert not st.onboard_control_sensors_health & PREARM
    assert h.texts() == ["PreArm: AHRS: not using configured AHRS type"]
    first = next(m for _, m in h.out if m.get_type() == "STATUSTEXT")
    assert first.severity == 2
    shown_at = h.now
    h.clear()
    h.run_until(lambda: bool(h.texts()), 40.0)
    assert 30.0 < h.now - shown_at <= 32.0
    assert h.texts() == ["PreArm: AHRS: not using configured AHRS type"]
    assert h.arm(force=True) == 0
    h.clear()
    h.run(1.1)
    assert h.msgs("SYS_STATUS")[-1].onboard_control_sensors_health & PREARM  # armed
    h.send(h.gcs.param_set_encode(1, 1, b"ARMING_CHECK", 0, 6))
    h.clear()
    h.run(1.1)
    st = h.msgs("SYS_STATUS")[-1]
    assert st.onboard_control_sensors_present & PREARM
    assert not st.onboard_control_sensors_enabled & PREARM
    assert not st.onboard_control_sensors_health & PREARM


def test_arming_after_boot_and_heartbeat_bits(harness) -> None:
    h = harness.boot()
    h.run(1.0)
    assert h.msgs("SYS_STATUS")[-1].onboard_control_sensors_health & PREARM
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

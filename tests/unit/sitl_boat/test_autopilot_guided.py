"""Guided targets: Rover's type_mask rules, mode gating, waypoints (sans-IO, real World)."""

from __future__ import annotations

import math

import pytest

from sitl_boat.autopilot import Mode
from sitl_boat.autopilot.guided import (
    HeadingSpeed,
    PositionTarget,
    Refused,
    TurnRateSpeed,
    from_attitude_target,
    from_position_target_global,
    from_position_target_local,
)


def quat_for_yaw(yaw_rad: float) -> list[float]:
    return [math.cos(yaw_rad / 2), 0.0, 0.0, math.sin(yaw_rad / 2)]


# --- pure rules ------------------------------------------------------------------------------
def test_attitude_mask_39_is_heading_and_thrust_times_wp_speed() -> None:
    t = from_attitude_target(39, tuple(quat_for_yaw(math.radians(90))), 0.0, 0.5, 4.0)
    assert isinstance(t, HeadingSpeed)
    assert math.degrees(t.heading_rad) == pytest.approx(90.0)
    assert t.speed_mps == pytest.approx(2.0)


def test_attitude_mask_7_uses_quaternion_and_clamps_thrust() -> None:
    t = from_attitude_target(7, tuple(quat_for_yaw(math.radians(-45))), 0.0, 3.0, 2.0)
    assert isinstance(t, HeadingSpeed)
    assert math.degrees(t.heading_rad) == pytest.approx(315.0)
    assert t.speed_mps == pytest.approx(2.0)
    reverse = from_attitude_target(7, (1.0, 0.0, 0.0, 0.0), 0.0, -7.0, 2.0)
    assert isinstance(reverse, HeadingSpeed) and reverse.speed_mps == pytest.approx(-2.0)


def test_attitude_mask_163_is_yaw_rate() -> None:
    t = from_attitude_target(163, (1.0, 0.0, 0.0, 0.0), 0.2, 0.25, 2.0)
    assert t == TurnRateSpeed(0.2, 0.5)


def test_attitude_throttle_ignore_drops_target() -> None:
    assert from_attitude_target(39 | 64, (1.0, 0.0, 0.0, 0.0), 0.0, 0.5, 2.0) is None


def test_velocity_only_heading_from_atan2_and_speed_capped() -> None:
    t = from_position_target_global(3527, 6, 0, 0, 0.0, 3.0, 0.0, 0.0, 2.0)
    assert isinstance(t, HeadingSpeed)
    assert math.degrees(t.heading_rad) == pytest.approx(90.0)
    assert t.speed_mps == pytest.approx(2.0)
    # velocity-only never reverses: a southward NED velocity is heading 180 forward
    south = from_position_target_global(3527, 6, 0, 0, -1.0, 0.0, 0.0, 0.0, 2.0)
    assert isinstance(south, HeadingSpeed)
    assert math.degrees(south.heading_rad) == pytest.approx(180.0)
    assert south.speed_mps == pytest.approx(1.0)


def test_velocity_plus_yaw_uses_yaw_and_sign_of_vx() -> None:
    fwd = from_position_target_local(2503, 1, 0, 0, 1.5, 0.0, math.radians(30), 0, 0, 0, 0,
                                     (0.0, 0.0), 2.0)
    assert isinstance(fwd, HeadingSpeed)
    assert math.degrees(fwd.heading_rad) == pytest.approx(30.0)
    assert fwd.speed_mps == pytest.approx(1.5)
    back = from_position_target_local(2503, 1, 0, 0, -1.5, 0.0, math.radians(30), 0, 0, 0,
                                      0, (0.0, 0.0), 2.0)
    assert isinstance(back, HeadingSpeed) and back.speed_mps == pytest.approx(-1.5)


def test_velocity_plus_yaw_rate() -> None:
    t = from_position_target_global(0b010111000111, 6, 0, 0, 1.0, 0.0, 0.0, -0.1, 2.0)
    assert t == TurnRateSpeed(-0.1, 1.0)


def test_acceleration_not_ignored_is_refused_with_text() -> None:
    t = from_position_target_local(3135, 1, 0, 0, 1.0, 0.0, 0, 0, 0, 0, 0, (0.0, 0.0), 2.0)
    assert isinstance(t, Refused)
    assert t.text == "Ignoring SET_POSITION_TARGET_LOCAL_NED; set ACC_IGNORE in mask"


def test_masks_are_read_in_pairs() -> None:
    # only bit 3 of the velocity pair set -> velocity ignored; only bit 6 -> accel ignored
    t = from_position_target_global((1 << 0) | (1 << 1) | (1 << 3) | (1 << 6) | (1 << 11),
                                    6, 0, 0, 1.0, 1.0, math.radians(10), 0.0, 2.0)
    assert isinstance(t, HeadingSpeed)
    assert t.speed_mps == 0.0 and math.degrees(t.heading_rad) == pytest.approx(10.0)
    # the z bits alone (2, 5, 8) do not ignore anything in 2-D
    pos = from_position_target_global(4 | 32 | 256 | 64 | 128 | (1 << 10) | (1 << 11) | 8 | 16,
                                      6, 500_000_000, 10_000_000, 0, 0, 0, 0, 2.0)
    assert pos == PositionTarget(lat_e7=500_000_000, lon_e7=10_000_000)


def test_local_ned_needs_origin_and_supported_frame() -> None:
    assert from_position_target_local(3576, 1, 10, 0, 0, 0, 0, 0, 0, 0, 0, None, 2.0) is None
    assert from_position_target_local(3576, 5, 10, 0, 0, 0, 0, 0, 0, 0, 0, (0, 0), 2.0) is None
    pos = from_position_target_local(3576, 1, 10, 5, 0, 0, 0, 0, 100, 100, 0, (1.0, 2.0), 2.0)
    assert pos == PositionTarget(1.0 + 5, 2.0 + 10)
    off = from_position_target_local(3576, 7, 10, 5, 0, 0, 0, 0, 100, 100, 0, (1.0, 2.0), 2.0)
    assert off == PositionTarget(105.0, 110.0)
    body = from_position_target_local(3576, 9, 10, 0, 0, 0, 0, 0, 0, 0, math.pi / 2,
                                      (0.0, 0.0), 2.0)
    assert isinstance(body, PositionTarget)
    assert body.x_east_m == pytest.approx(10.0) and body.y_north_m == pytest.approx(0.0)


def test_global_int_bad_latlon_is_dropped() -> None:
    assert from_position_target_global(3580, 6, 950_000_000, 0, 0, 0, 0, 0, 2.0) is None
    assert from_position_target_global(3580, 1, 500_000_000, 0, 0, 0, 0, 0, 2.0) is None


# --- through the autopilot ---------------------------------------------------------------
def test_targets_outside_guided_are_silently_dropped(harness) -> None:
    h = harness.boot()
    assert h.arm() == 0
    h.clear()
    h.send(h.gcs.set_attitude_target_encode(0, 1, 1, 39, quat_for_yaw(1.0), 0, 0, 0, 0.5))
    h.send(h.gcs.set_position_target_global_int_encode(0, 1, 1, 6, 3527, 0, 0, 0, 1, 0, 0,
                                                       0, 0, 0, 0, 0))
    assert h.out == []
    assert h.ap.nav.submode == "stop"
    assert h.ap.counters.dropped_guided == 2


def test_heading_hold_turns_the_boat_and_holds(harness) -> None:
    h = harness.ready_guided()
    h.ap.params.set("WP_SPEED", 2.0)
    for _ in range(60):  # 30 s at 2 Hz
        h.send(h.gcs.set_attitude_target_encode(0, 1, 1, 39, quat_for_yaw(math.radians(90)),
                                                0, 0, 0, 0.75))
        h.run(0.5)
    assert abs(h.heading_deg - 90.0) < 5.0
    assert h.world.own.speed_mps == pytest.approx(1.5, abs=0.3)
    hud = h.msgs("VFR_HUD")[-1]
    assert abs(hud.heading - 90) <= 5


def test_guided_entry_loiters_at_position(harness) -> None:
    h = harness.ready_guided()
    assert h.ap.nav.submode == "loiter"
    h.run(10)
    assert math.hypot(h.world.state.x_east_m, h.world.state.y_north_m) < 5.0


def test_position_target_goes_there_reports_seq_0_and_loiters(harness) -> None:
    h = harness.ready_guided()
    lat, lon = h.scenario.frame.lat_lon(0.0, 40.0)
    h.send(h.gcs.set_position_target_global_int_encode(
        0, 1, 1, 6, 3580, round(lat * 1e7), round(lon * 1e7), 0, 0, 0, 0, 0, 0, 0, 0, 0))
    assert h.ap.nav.submode == "wp"
    h.run_until(lambda: bool(h.msgs("MISSION_ITEM_REACHED")), 90.0)
    assert h.msgs("MISSION_ITEM_REACHED")[0].seq == 0
    assert h.world.state.y_north_m == pytest.approx(40.0, abs=4.0)
    assert h.ap.nav.submode == "loiter"
    # a position target never times out
    assert not any("target not received" in t for t in h.texts())


def test_acc_not_ignored_sends_statustext_through_autopilot(harness) -> None:
    h = harness.ready_guided()
    h.clear()
    h.send(h.gcs.set_position_target_local_ned_encode(0, 1, 1, 1, 0b110000000111, 0, 0, 0,
                                                      1, 0, 0, 0, 0, 0, 0, 0))
    assert h.texts() == ["Ignoring SET_POSITION_TARGET_LOCAL_NED; set ACC_IGNORE in mask"]
    assert h.ap.nav.submode == "loiter"


def test_velocity_yaw_negative_vx_reverses(harness) -> None:
    h = harness.ready_guided()
    for _ in range(20):
        h.send(h.gcs.set_position_target_local_ned_encode(0, 1, 1, 1, 2503, 0, 0, 0, -1.0, 0,
                                                          0, 0, 0, 0, 0.0, 0))
        h.run(0.5)
    own = h.world.own
    assert own.surge_mps < -0.3  # astern
    assert abs(math.remainder(own.heading_rad, 2 * math.pi)) < math.radians(10)


def test_do_change_speed_fails_under_heading_control(harness) -> None:
    h = harness.ready_guided()
    assert h.command(178, 1, 1.0) == 0  # loitering: accepted
    h.send(h.gcs.set_attitude_target_encode(0, 1, 1, 39, quat_for_yaw(0.0), 0, 0, 0, 0.5))
    assert h.ap.nav.submode == "heading"
    assert h.command(178, 1, 1.0) == 4
    assert h.ap.mode == Mode.GUIDED


def test_acc_ignore_text_wording_and_severity_match_rover(harness) -> None:
    """GCS_MAVLINK_Rover::send_acc_ignore_must_be_set_message: MAV_SEVERITY_INFO (6),
    "Ignoring %s; set ACC_IGNORE in mask" with the message name."""
    h = harness.ready_guided()
    h.clear()
    h.send(h.gcs.set_position_target_global_int_encode(0, 1, 1, 6, 0b110000000111, 0, 0, 0,
                                                       1, 0, 0, 0, 0, 0, 0, 0))
    texts = h.msgs("STATUSTEXT")
    assert h.texts() == ["Ignoring SET_POSITION_TARGET_GLOBAL_INT; set ACC_IGNORE in mask"]
    assert {m.severity for m in texts} == {6}

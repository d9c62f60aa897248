"""Message builders: SI in, MAVLink units out, and ArduRover reading them as intended.

ArduRover's reading of guided targets is sitl_boat's (``sitl_boat.autopilot.guided``, which
mirrors Rover/GCS_MAVLink_Rover.cpp), so the expectations come from the vehicle side, not
from this module's own formulas.
"""

from __future__ import annotations

import math
import struct
from typing import Any

import pytest
from hypothesis import given
from hypothesis import strategies as st
from pymavlink.dialects.v20 import ardupilotmega as mavlink
from pymavlink.quaternion import QuaternionBase

from papf_companion.mavlink import messages as m
from papf_companion.mavlink.codec import MavCodec
from sitl_boat.autopilot import guided


def _wire(msg: Any) -> Any:
    """Through the wire and back, as the vehicle sees it."""
    (decoded,) = mavlink.MAVLink(None).parse_buffer(MavCodec().encode(msg))
    return decoded


def _angle_close(a: float, b: float) -> bool:
    return abs(math.remainder(a - b, 2.0 * math.pi)) < 1e-6


@pytest.mark.parametrize(("enu_deg", "compass_deg"), [
    (0.0, 90.0), (90.0, 0.0), (180.0, -90.0), (-90.0, 180.0), (45.0, 45.0), (-45.0, 135.0),
])
def test_enu_compass_known_points(enu_deg: float, compass_deg: float) -> None:
    assert math.degrees(m.enu_to_compass_rad(math.radians(enu_deg))) == \
        pytest.approx(compass_deg)
    assert math.degrees(m.compass_to_enu_rad(math.radians(compass_deg))) == \
        pytest.approx(math.degrees(math.remainder(math.radians(enu_deg), 2 * math.pi)))


@given(st.floats(-20.0, 20.0))
def test_angle_round_trip_and_range(angle_rad: float) -> None:
    compass = m.enu_to_compass_rad(angle_rad)
    assert -math.pi < compass <= math.pi
    assert _angle_close(m.compass_to_enu_rad(compass), angle_rad)


def test_angles_refuse_nan() -> None:
    with pytest.raises(ValueError, match="heading_enu_rad must be finite"):
        m.enu_to_compass_rad(math.nan)


def test_companion_heartbeat_is_an_onboard_controller() -> None:
    hb = _wire(m.companion_heartbeat())
    assert (hb.type, hb.autopilot) == (18, 8)
    assert hb.get_srcComponent() == 191


def test_modes() -> None:
    assert m.ROVER_MODES[15] == "GUIDED" and m.ROVER_MODES[16] == "INITIALISING"
    assert [m.mode_number(n) for n in ("MANUAL", "hold", "Auto", "RTL", "SMART_RTL",
                                       "GUIDED", "LOITER", "ACRO", "STEERING")] == \
        [0, 4, 10, 11, 12, 15, 5, 1, 3]
    with pytest.raises(ValueError, match="unknown Rover mode 'CRUISE'; use one of MANUAL"):
        m.mode_number("CRUISE")
    assert m.mode_name(99) == "MODE_99"


def test_set_mode_and_arm_commands() -> None:
    mode = _wire(m.set_mode(1, 1, 15))
    assert (mode.command, mode.param1, mode.param2) == (176, 1.0, 15.0)
    assert (mode.target_system, mode.target_component, mode.confirmation) == (1, 1, 0)
    arm = _wire(m.arm(1, 1, True))
    assert (arm.command, arm.param1, arm.param2) == (400, 1.0, 0.0)
    forced = _wire(m.arm(1, 1, False, force=True))
    assert (forced.param1, forced.param2) == (0.0, 21196.0)


def test_command_long_params_and_limits() -> None:
    cmd = _wire(m.command_long(1, 1, 20, 1.5))
    assert (cmd.command, cmd.param1, cmd.param7) == (20, 1.5, 0.0)
    with pytest.raises(ValueError, match="at most 7 params"):
        m.command_long(1, 1, 20, *([0.0] * 8))
    with pytest.raises(ValueError, match="param2 must be finite"):
        m.command_long(1, 1, 20, 0.0, math.inf)
    with pytest.raises(ValueError, match="target_system must be"):
        m.command_long(300, 1, 20)
    with pytest.raises(ValueError, match=r"command must be a whole number in 0\.\.65535"):
        m.command_long(1, 1, math.nan)  # type: ignore[arg-type]


def test_message_interval_in_microseconds_and_zero_disables() -> None:
    five = _wire(m.set_message_interval(1, 1, 33, 5.0))
    assert (five.command, five.param1, five.param2) == (511, 33.0, 200_000.0)
    off = _wire(m.set_message_interval(1, 1, 301, 0.0))
    assert off.param2 == -1.0
    with pytest.raises(ValueError, match="rate_hz must be >= 0"):
        m.set_message_interval(1, 1, 33, -1.0)


def test_request_data_stream() -> None:
    on = _wire(m.request_data_stream(1, 1, 6, 4.0))
    assert (on.req_stream_id, on.req_message_rate, on.start_stop) == (6, 4, 1)
    off = _wire(m.request_data_stream(1, 1, 6, 0.0))
    assert (off.req_message_rate, off.start_stop) == (0, 0)
    assert _wire(m.request_data_stream(1, 1, 6, 0.2)).req_message_rate == 1


def test_param_request_read_by_name() -> None:
    req = _wire(m.param_request_read(1, 1, "WP_SPEED"))
    assert (req.param_id, req.param_index) == ("WP_SPEED", -1)
    with pytest.raises(ValueError, match=r"1\.\.16 ASCII"):
        m.param_request_read(1, 1, "A_NAME_LONGER_THAN_16")


@pytest.mark.parametrize("heading_enu_deg", [0.0, 90.0, 135.0, -170.0, 270.0])
def test_attitude_target_is_read_by_rover_as_compass_heading_and_speed(
        heading_enu_deg: float) -> None:
    msg = _wire(m.attitude_target_heading(1, 1, math.radians(heading_enu_deg), 1.5, 3.0, 1234))
    assert msg.type_mask == 7
    assert msg.time_boot_ms == 1234
    target = guided.from_attitude_target(msg.type_mask, tuple(msg.q), msg.body_yaw_rate,
                                         msg.thrust, wp_speed_mps=3.0)
    assert isinstance(target, guided.HeadingSpeed)
    compass = math.radians(90.0 - heading_enu_deg)
    assert _angle_close(target.heading_rad, compass)
    assert target.speed_mps == pytest.approx(1.5)


@given(st.floats(-math.pi, math.pi))
def test_yaw_quaternion_is_pymavlinks(yaw_rad: float) -> None:
    expected = [float(v) for v in QuaternionBase([0.0, 0.0, yaw_rad]).q]
    assert struct.pack("<4d", *m.yaw_quaternion(yaw_rad)) == struct.pack("<4d", *expected)


def test_attitude_thrust_is_clamped_to_forward_full_scale() -> None:
    assert _wire(m.attitude_target_heading(1, 1, 0.0, 9.0, 3.0, 0)).thrust == 1.0
    assert _wire(m.attitude_target_heading(1, 1, 0.0, -1.0, 3.0, 0)).thrust == 0.0
    with pytest.raises(ValueError, match="wp_speed_mps must be > 0"):
        m.attitude_target_heading(1, 1, 0.0, 1.0, 0.0, 0)
    with pytest.raises(ValueError, match="speed_mps must be finite"):
        m.attitude_target_heading(1, 1, 0.0, math.nan, 2.0, 0)
    with pytest.raises(ValueError, match="time_boot_ms must be"):
        m.attitude_target_heading(1, 1, 0.0, 1.0, 2.0, -5)


@pytest.mark.parametrize("heading_enu_deg", [0.0, -90.0, 180.0, 100.0])
def test_velocity_yaw_target_goes_forward_on_rover(heading_enu_deg: float) -> None:
    msg = _wire(m.position_target_velocity_yaw(1, 1, math.radians(heading_enu_deg), 2.0, 99))
    assert msg.coordinate_frame == mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
    acc_bits = (mavlink.POSITION_TARGET_TYPEMASK_AX_IGNORE
                | mavlink.POSITION_TARGET_TYPEMASK_AY_IGNORE)
    assert msg.type_mask & acc_bits == acc_bits
    assert (msg.vx, msg.vy) == (2.0, 0.0)
    target = guided.from_position_target_global(msg.type_mask, msg.coordinate_frame,
                                                msg.lat_int, msg.lon_int, msg.vx, msg.vy,
                                                msg.yaw, msg.yaw_rate, speed_max_mps=5.0)
    assert isinstance(target, guided.HeadingSpeed)
    assert _angle_close(target.heading_rad, math.radians(90.0 - heading_enu_deg))
    assert target.speed_mps == pytest.approx(2.0)  # positive: ahead, never astern


def test_velocity_yaw_target_never_reverses_and_refuses_nan() -> None:
    assert _wire(m.position_target_velocity_yaw(1, 1, 0.0, -3.0, 0)).vx == 0.0
    with pytest.raises(ValueError, match="heading_enu_rad must be finite"):
        m.position_target_velocity_yaw(1, 1, math.nan, 1.0, 0)


def test_mission_download_messages() -> None:
    assert _wire(m.mission_request_list(1, 1)).mission_type == 0
    req = _wire(m.mission_request_int(1, 1, 7))
    assert (req.get_type(), req.seq) == ("MISSION_REQUEST_INT", 7)
    ack = _wire(m.mission_ack(1, 1))
    assert (ack.type, ack.mission_type) == (0, 0)
    with pytest.raises(ValueError, match="seq must be"):
        m.mission_request_int(1, 1, -1)

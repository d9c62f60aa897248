"""The mode names `analyze` gives without mavutil are mavutil's, for every vehicle type."""

from __future__ import annotations

import subprocess
import sys

from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from papf_companion.analysis.mode_names import mode_string

CUSTOM = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED


def _messages() -> list[object]:
    out: list[object] = []
    types = sorted(v for k, v in vars(mavlink).items() if k.startswith("MAV_TYPE_")
                   and isinstance(v, int) and k != "MAV_TYPE_ENUM_END")
    for autopilot in (mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA, mavlink.MAV_AUTOPILOT_GENERIC):
        for mav_type in [*types, 255]:
            for base_mode in (0, CUSTOM, CUSTOM | mavlink.MAV_MODE_FLAG_SAFETY_ARMED, 0x51):
                for custom_mode in range(0, 40):
                    out.append(mavlink.MAVLink_heartbeat_message(
                        mav_type, autopilot, base_mode, custom_mode, 4, 3))
    for main in range(0, 10):  # PX4: main mode in bits 16-23, sub mode in 24-31
        for sub in range(0, 10):
            for base_mode in (0, CUSTOM):
                out.append(mavlink.MAVLink_heartbeat_message(
                    mavlink.MAV_TYPE_QUADROTOR, mavlink.MAV_AUTOPILOT_PX4, base_mode,
                    (sub << 24) | (main << 16), 4, 3))
    return out


def test_every_type_and_mode_is_named_as_mavutil_names_it() -> None:
    messages = _messages()
    assert len(messages) > 10_000
    assert [mode_string(m) for m in messages] == [mavutil.mode_string_v10(m)
                                                   for m in messages]


def test_high_latency_reports_are_named_as_mavutil_names_them() -> None:
    for autopilot in (mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA, mavlink.MAV_AUTOPILOT_PX4):
        for custom_mode in (4, 15, 99):
            msg = mavlink.MAVLink_high_latency2_message(
                0, mavlink.MAV_TYPE_SURFACE_BOAT, autopilot, custom_mode, *[0] * 23)
            assert mode_string(msg) == mavutil.mode_string_v10(msg)


def test_analyze_does_not_import_mavutil() -> None:
    check = ("import sys; from papf_companion.analysis.summary import analyze; "
             "from papf_companion.analysis.tlog import read_tlog; "
             "print('pymavlink.mavutil' in sys.modules)")
    done = subprocess.run([sys.executable, "-c", check], capture_output=True, text=True,
                          check=True, timeout=120)
    assert done.stdout.strip() == "False"

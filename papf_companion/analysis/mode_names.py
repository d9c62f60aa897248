"""Flight mode names from a heartbeat, as pymavlink's `mavutil.mode_string_v10` gives them.

The tables and rules are pymavlink's (2.4.x `mavutil`: ArduPilot's modes per MAV_TYPE, PX4's
packed main and sub modes, a user's `~/.pymavlink/custom_mode_map.json` added the same way),
copied so that `analyze` does not import `mavutil` for them: that module loads ssl, sockets,
its expression parser and a second (MAVLink 1) dialect, about a tenth of the command's CPU
before the first record is read. A test compares every vehicle type and mode number with
`mavutil.mode_string_v10`.
"""

from __future__ import annotations

import json
import os
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

PLANE = {0: "MANUAL", 1: "CIRCLE", 2: "STABILIZE", 3: "TRAINING", 4: "ACRO", 5: "FBWA",
         6: "FBWB", 7: "CRUISE", 8: "AUTOTUNE", 10: "AUTO", 11: "RTL", 12: "LOITER",
         13: "TAKEOFF", 14: "AVOID_ADSB", 15: "GUIDED", 16: "INITIALISING", 17: "QSTABILIZE",
         18: "QHOVER", 19: "QLOITER", 20: "QLAND", 21: "QRTL", 22: "QAUTOTUNE", 23: "QACRO",
         24: "THERMAL", 25: "LOITERALTQLAND", 26: "AUTOLAND"}
COPTER = {0: "STABILIZE", 1: "ACRO", 2: "ALT_HOLD", 3: "AUTO", 4: "GUIDED", 5: "LOITER",
          6: "RTL", 7: "CIRCLE", 8: "POSITION", 9: "LAND", 10: "OF_LOITER", 11: "DRIFT",
          13: "SPORT", 14: "FLIP", 15: "AUTOTUNE", 16: "POSHOLD", 17: "BRAKE", 18: "THROW",
          19: "AVOID_ADSB", 20: "GUIDED_NOGPS", 21: "SMART_RTL", 22: "FLOWHOLD", 23: "FOLLOW",
          24: "ZIGZAG", 25: "SYSTEMID", 26: "AUTOROTATE", 27: "AUTO_RTL", 28: "TURTLE",
          29: "RATE_ACRO"}
ROVER = {0: "MANUAL", 1: "ACRO", 2: "LEARNING", 3: "STEERING", 4: "HOLD", 5: "LOITER",
         6: "FOLLOW", 7: "SIMPLE", 8: "DOCK", 9: "CIRCLE", 10: "AUTO", 11: "RTL",
         12: "SMART_RTL", 15: "GUIDED", 16: "INITIALISING"}
TRACKER = {0: "MANUAL", 1: "STOP", 2: "SCAN", 4: "GUIDED", 10: "AUTO", 16: "INITIALISING"}
SUB = {0: "STABILIZE", 1: "ACRO", 2: "ALT_HOLD", 3: "AUTO", 4: "GUIDED", 7: "CIRCLE",
       9: "SURFACE", 16: "POSHOLD", 19: "MANUAL"}
BLIMP = {0: "LAND", 1: "MANUAL", 2: "VELOCITY", 3: "LOITER", 4: "RTL", 5: "AUTO", 6: "HOLD"}

_BY_TYPE_NAMES: tuple[tuple[dict[int, str], tuple[str, ...]], ...] = (
    (COPTER, ("HELICOPTER", "TRICOPTER", "QUADROTOR", "HEXAROTOR", "OCTOROTOR", "DECAROTOR",
              "DODECAROTOR", "COAXIAL")),
    (PLANE, ("FIXED_WING", "VTOL_TILTROTOR")),
    (ROVER, ("GROUND_ROVER", "SURFACE_BOAT")),
    (TRACKER, ("ANTENNA_TRACKER",)),
    (SUB, ("SUBMARINE",)),
    (BLIMP, ("AIRSHIP",)),
    # renamed enumerations, where the dialect still has them
    (PLANE, ("VTOL_DUOROTOR", "VTOL_TAILSITTER_DUOROTOR", "VTOL_QUADROTOR",
             "VTOL_TAILSITTER_QUADROTOR")),
)
CUSTOM_MAP_PATH = os.path.join("~", ".pymavlink", "custom_mode_map.json")
"""pymavlink's file of extra or replaced mode tables, {MAV_TYPE: {mode number: name}}."""


def _by_type() -> dict[int, dict[int, str]]:
    out: dict[int, dict[int, str]] = {}
    for table, names in _BY_TYPE_NAMES:
        for name in names:
            value = getattr(mavlink, f"MAV_TYPE_{name}", None)
            if value is not None:
                out[value] = table
    try:
        with open(os.path.expanduser(CUSTOM_MAP_PATH)) as f:
            custom = json.load(f)
        extra = {int(t): {int(n): str(s) for n, s in m.items()} for t, m in custom.items()}
    except Exception:  # no file, or one pymavlink would not use either: the default tables
        return out
    return {**out, **extra}


BY_TYPE = _by_type()
"""Mode tables by MAV_TYPE, as pymavlink's `mavutil.AP_MAV_TYPE_MODE_MAP`."""

_PX4_MAIN = {1: "MANUAL", 5: "ACRO", 8: "RATTITUDE", 7: "STABILIZED", 2: "ALTCTL",
             3: "POSCTL", 6: "OFFBOARD"}
_PX4_AUTO = 4
_PX4_AUTO_SUB = {4: "MISSION", 2: "TAKEOFF", 3: "LOITER", 8: "FOLLOWME", 5: "RTL", 6: "LAND",
                 7: "RTGS"}


def px4_mode(custom_mode: int) -> str:
    """PX4's mode from its packed custom mode (main mode in bits 16-23, sub mode 24-31)."""
    main = (custom_mode & 0xFF0000) >> 16
    sub = (custom_mode & 0xFF000000) >> 24
    if main in _PX4_MAIN:
        return _PX4_MAIN[main]
    if main == _PX4_AUTO and sub in _PX4_AUTO_SUB:
        return _PX4_AUTO_SUB[sub]
    return "UNKNOWN"


def mode_string(msg: Any) -> str:
    """The mode a HEARTBEAT (or HIGH_LATENCY2) reports, named for its vehicle type."""
    high_latency = msg.get_type() == "HIGH_LATENCY2"
    if msg.autopilot == mavlink.MAV_AUTOPILOT_PX4:
        return f"Mode({msg.custom_mode})" if high_latency else px4_mode(msg.custom_mode)
    if not high_latency and not msg.base_mode & mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
        return f"Mode(0x{msg.base_mode:08x})"
    table = BY_TYPE.get(msg.type)
    if table and msg.custom_mode in table:
        return table[msg.custom_mode]
    return f"Mode({msg.custom_mode})"

"""Defaults shared by the analysis and its command line (kept import-free for a fast start)."""

from __future__ import annotations

NEAR_MISS_M = 5.0
"""Closer than this to an obstacle or a contact, without touching, is a near miss."""
LINK_GAP_S = 1.0
"""Heartbeat silence beyond the usual interval by more than this is a link gap."""
TARGET_TYPES = ("SET_ATTITUDE_TARGET", "SET_POSITION_TARGET_GLOBAL_INT",
                "SET_POSITION_TARGET_LOCAL_NED")
"""The guided targets a vehicle can be sent."""
DECODED_TYPES = (
    "HEARTBEAT", "GLOBAL_POSITION_INT", "GPS_RAW_INT", "ATTITUDE", "SYSTEM_TIME",
    "NAV_CONTROLLER_OUTPUT", "STATUSTEXT", "AUTOPILOT_VERSION", "PARAM_VALUE", "HOME_POSITION",
    "AIS_VESSEL", *TARGET_TYPES,
)
"""The only types the analysis decodes; everything else is counted and CRC-checked."""

"""Which system in the log is the vehicle, what it is, and which firmware it runs.

A tlog mixes the autopilot with ground stations, companions, cameras and gimbals (each with its
own heartbeat). The vehicle is the heartbeat source with a real autopilot and a vehicle type;
when several qualify, the one that sent the most heartbeats. Firmware comes from
AUTOPILOT_VERSION when the log has it, else from the boot banner STATUSTEXT
("ArduRover V4.7.0-dev (90700977)").
"""

from __future__ import annotations

import re
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

NOT_VEHICLE_TYPES = frozenset({
    mavlink.MAV_TYPE_GCS,
    mavlink.MAV_TYPE_ONBOARD_CONTROLLER,
    mavlink.MAV_TYPE_GIMBAL,
    mavlink.MAV_TYPE_ADSB,
    mavlink.MAV_TYPE_CAMERA,
    mavlink.MAV_TYPE_CHARGING_STATION,
    mavlink.MAV_TYPE_FLARM,
    mavlink.MAV_TYPE_SERVO,
    mavlink.MAV_TYPE_ODID,
    mavlink.MAV_TYPE_BATTERY,
})
_BANNER = re.compile(
    r"^(?P<name>Ardu[A-Za-z]+|APM:[A-Za-z]+|Blimp|AntennaTracker|PX4\w*)\s+"
    r"V?(?P<version>\d+\.\d+(?:\.\d+)?)(?P<suffix>[-\w]*(?:\s+(?:BETA|RC|ALPHA|DEV)\d*)?)"
    r"(?:\s+\((?P<git>[0-9a-fA-F]{6,})\))?",
)
_RELEASE_TYPES = {0: "dev", 64: "alpha", 128: "beta", 192: "rc", 255: "official"}
_COPTERS = ("QUADROTOR", "HEXAROTOR", "OCTOROTOR", "TRICOPTER", "COAXIAL", "HELICOPTER",
            "DODECAROTOR", "DECAROTOR")
ARDUPILOT_FIRMWARE = {
    **{getattr(mavlink, f"MAV_TYPE_{t}"): "ArduCopter" for t in _COPTERS},
    mavlink.MAV_TYPE_GROUND_ROVER: "ArduRover",
    mavlink.MAV_TYPE_SURFACE_BOAT: "ArduRover",
    mavlink.MAV_TYPE_FIXED_WING: "ArduPlane",
    mavlink.MAV_TYPE_VTOL_DUOROTOR: "ArduPlane",
    mavlink.MAV_TYPE_VTOL_QUADROTOR: "ArduPlane",
    mavlink.MAV_TYPE_VTOL_TILTROTOR: "ArduPlane",
    mavlink.MAV_TYPE_SUBMARINE: "ArduSub",
    mavlink.MAV_TYPE_ANTENNA_TRACKER: "AntennaTracker",
    mavlink.MAV_TYPE_AIRSHIP: "Blimp",
}
"""ArduPilot's firmware for each vehicle type it reports (one build per vehicle family)."""


@dataclass(frozen=True)
class Vehicle:
    """The vehicle's MAVLink address and what its heartbeats say it is."""

    system: int
    component: int
    mav_type: int
    autopilot: int
    heartbeats: int
    types_seen: tuple[int, ...] = ()

    def sent(self, msg: Any) -> bool:
        """True when `msg` came from the vehicle."""
        return bool(msg.get_srcSystem() == self.system and msg.get_srcComponent() == self.component)


def enum_name(enum: str, value: int, prefix: str) -> str:
    """A MAVLink enum value's name without its prefix ("SURFACE_BOAT"), or the number."""
    entry = mavlink.enums.get(enum, {}).get(value)
    if entry is None:
        return f"{enum}({value})"
    name = str(entry.name)
    return name[len(prefix):] if name.startswith(prefix) else name


def identify_vehicle(heartbeats: Sequence[Any]) -> Vehicle | None:
    """The vehicle among the heartbeat sources (None when no source looks like one)."""
    counts: Counter[tuple[int, int]] = Counter()
    fallback: Counter[tuple[int, int]] = Counter()
    for hb in heartbeats:
        key = (hb.get_srcSystem(), hb.get_srcComponent())
        if hb.type in NOT_VEHICLE_TYPES:
            continue
        fallback[key] += 1
        if hb.autopilot != mavlink.MAV_AUTOPILOT_INVALID:
            counts[key] += 1
    chosen = counts or fallback
    if not chosen:
        return None
    (system, component), n = chosen.most_common(1)[0]
    mine = [hb for hb in heartbeats
            if (hb.get_srcSystem(), hb.get_srcComponent()) == (system, component)
            and hb.type not in NOT_VEHICLE_TYPES]
    types = Counter(hb.type for hb in mine)
    autopilots = Counter(hb.autopilot for hb in mine)
    return Vehicle(system, component, types.most_common(1)[0][0],
                   autopilots.most_common(1)[0][0], n, tuple(sorted(types)))


def from_vehicle(vehicle: Vehicle | None, msgs: Sequence[Any]) -> list[Any]:
    """The messages the vehicle sent (all of them when no vehicle was identified)."""
    if vehicle is None:
        return list(msgs)
    return [m for m in msgs if vehicle.sent(m)]


def to_vehicle(vehicle: Vehicle | None, msgs: Sequence[Any]) -> list[Any]:
    """The messages addressed to the vehicle or broadcast (all when no vehicle was identified)."""
    if vehicle is None:
        return list(msgs)
    return [m for m in msgs if m.target_system in (0, vehicle.system)]


def vehicle_doc(vehicle: Vehicle | None) -> dict[str, Any] | None:
    """The summary's `vehicle` section: its address, type, autopilot and heartbeat count."""
    if vehicle is None:
        return None
    return {
        "system": vehicle.system, "component": vehicle.component,
        "type": enum_name("MAV_TYPE", vehicle.mav_type, "MAV_TYPE_"),
        "type_id": vehicle.mav_type,
        "types_seen": [enum_name("MAV_TYPE", t, "MAV_TYPE_") for t in vehicle.types_seen],
        "autopilot": enum_name("MAV_AUTOPILOT", vehicle.autopilot, "MAV_AUTOPILOT_"),
        "autopilot_id": vehicle.autopilot,
        "heartbeats": vehicle.heartbeats,
    }


def decode_sw_version(flight_sw_version: int) -> tuple[str, str]:
    """AUTOPILOT_VERSION.flight_sw_version -> ("4.7.0", "dev"): bytes major, minor, patch, type."""
    major = (flight_sw_version >> 24) & 0xFF
    minor = (flight_sw_version >> 16) & 0xFF
    patch = (flight_sw_version >> 8) & 0xFF
    kind = flight_sw_version & 0xFF
    return f"{major}.{minor}.{patch}", _RELEASE_TYPES.get(kind, f"type {kind}")


def _git_hash(raw: Any) -> str:
    if isinstance(raw, list | tuple | bytes | bytearray):
        text = bytes(int(b) & 0xFF for b in raw).split(b"\x00", 1)[0]
        return text.decode("ascii", errors="replace") if text.isascii() else text.hex()
    return str(raw)


def firmware_name(vehicle: Vehicle | None) -> str | None:
    """ArduPilot's firmware name for the vehicle's type (None for other autopilots)."""
    if vehicle is None or vehicle.autopilot != mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA:
        return None
    return ARDUPILOT_FIRMWARE.get(vehicle.mav_type)


def firmware(
    versions: Sequence[Any], statustexts: Sequence[Any], vehicle: Vehicle | None
) -> dict[str, Any] | None:
    """Firmware name, version, release type and git hash, from the best source the log has.

    The name comes from the boot banner, else from the vehicle type (an ArduPilot boat runs
    ArduRover): AUTOPILOT_VERSION has no name in it.
    """
    banner: dict[str, Any] | None = None
    for st in statustexts:
        if vehicle is not None and st.get_srcSystem() != vehicle.system:
            continue
        m = _BANNER.match(str(st.text).strip())
        if m:
            suffix = m["suffix"].strip(" -").lower()
            banner = {"name": m["name"], "name_source": "STATUSTEXT", "version": m["version"],
                      "release": suffix or None, "git_hash": m["git"],
                      "banner": str(st.text).strip(), "source": "STATUSTEXT"}
            break
    for av in versions:
        if vehicle is not None and not vehicle.sent(av):
            continue
        version, release = decode_sw_version(int(av.flight_sw_version))
        if version == "0.0.0":
            continue
        name = banner["name"] if banner else firmware_name(vehicle)
        out: dict[str, Any] = {
            "name": name,
            "name_source": "STATUSTEXT" if banner else ("vehicle type" if name else None),
            "version": version,
            "release": release,
            "git_hash": _git_hash(av.flight_custom_version) or None,
            "banner": banner["banner"] if banner else None,
            "source": "AUTOPILOT_VERSION",
        }
        return out
    return banner

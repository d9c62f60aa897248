"""MAVLink messages -> SI samples for estimation: the one place that knows MAVLink's units.

Each `decode_*` takes a pymavlink message and returns a sample or a `Rejected` naming the field
at fault; none of them raises, because one bad telemetry message must never stop the service.
Latitude/longitude stay degrees; velocities become m/s north/east; every angle becomes ENU
radians (counter-clockwise from east) in (-pi, pi]: compass and NED yaw are converted here.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from typing import Any, ParamSpec, TypeVar

from papf_companion.estimation.samples import (
    AisSample,
    GpsQuality,
    HeadingSample,
    PositionSample,
    Rejected,
)
from papf_companion.planning.angles import wrap_pi

MAX_BOAT_SPEED_MPS = 50.0
"""Own-ship ground speeds above this are a glitch, not a boat (about 97 kn)."""
MAX_AIS_SPEED_MPS = 40.0
"""Contact speeds above this (about 78 kn) are implausible for surface traffic."""
MAX_YAW_RATE_RADPS = 5.0
"""Own-ship yaw rates above this (about 290 deg/s) are a glitch."""
MIN_FIX_TYPE = 3
"""GPS_FIX_TYPE_3D_FIX: anything less is not a position to steer by."""

UINT16_UNKNOWN = 65535
UINT8_UNKNOWN = 255
INT8_UNKNOWN = -128
DEG_E7 = 1e-7
# AIS encodes "not available" as lat 91 deg / lon 181 deg; AP_AIS passes them on as degE7.
AIS_LAT_NOT_AVAILABLE_E7 = 910_000_000
AIS_LON_NOT_AVAILABLE_E7 = 1_810_000_000
AIS_ANGLE_NOT_AVAILABLE_CDEG = 36000  # COG 3600 (0.1 deg) and heading 511 both land >= this
AIS_TURN_RATE_DEG_PER_UNIT = 0.01
"""ArduPilot's AP_AIS fills AIS_VESSEL.turn_rate in cdeg/s (its decode says so), although the
MAVLink definition says 0.1 deg/s; we follow the producer we actually talk to."""
MAX_MMSI = 999_999_999
AIS_MAX_BOW_STERN_M = 511
"""AIS carries the distance from the reference point to bow and to stern in 9 bits."""
AIS_MAX_PORT_STARBOARD_M = 63
"""... and to port and to starboard in 6 bits: anything larger is not from AIS."""

# AIS_FLAGS (pymavlink's ardupilotmega dialect, enum AIS_FLAGS)
AIS_FLAGS_POSITION_ACCURACY = 1
AIS_FLAGS_VALID_COG = 2
AIS_FLAGS_VALID_VELOCITY = 4
AIS_FLAGS_HIGH_VELOCITY = 8
AIS_FLAGS_VALID_TURN_RATE = 16
AIS_FLAGS_TURN_RATE_SIGN_ONLY = 32
AIS_FLAGS_VALID_DIMENSIONS = 64
AIS_FLAGS_VALID_CALLSIGN = 2048
AIS_FLAGS_VALID_NAME = 4096
AIS_NAV_STATUS_UNKNOWN = 15

Sample = PositionSample | HeadingSample | GpsQuality | AisSample
_NUMBER = (int, float)  # isinstance with a tuple: a `|` union is rebuilt at every call
P = ParamSpec("P")
R = TypeVar("R")


class _RejectedError(Exception):
    """Internal: carries a Rejected out of nested checks; never leaves this module."""

    def __init__(self, field: str, value: object, reason: str):
        super().__init__(reason)
        self.rejected = Rejected(field, value, reason)


def _guard(expected: str) -> Callable[[Callable[P, R]], Callable[P, R | Rejected]]:
    """Check the message type and turn every internal failure into a Rejected."""

    def wrap(fn: Callable[P, R]) -> Callable[P, R | Rejected]:
        @functools.wraps(fn)
        def decoded(*args: P.args, **kwargs: P.kwargs) -> R | Rejected:
            msg = args[0] if args else kwargs.get("msg")
            get_type = getattr(msg, "get_type", None)
            if get_type is None:
                return Rejected("message", type(msg).__name__, "not a pymavlink message")
            if get_type() != expected:
                return Rejected("mavpackettype", get_type(), f"expected {expected}")
            try:
                return fn(*args, **kwargs)
            except _RejectedError as bad:
                return bad.rejected

        return decoded

    return wrap


_MISSING = object()


def _get(msg: Any, name: str) -> Any:
    value = getattr(msg, name, _MISSING)
    if value is _MISSING:
        raise _RejectedError(name, None, f"{msg.get_type()} has no field {name!r}")
    return value


def _number(msg: Any, name: str, low: float, high: float, what: str) -> float:
    value = _get(msg, name)
    if isinstance(value, bool) or not isinstance(value, _NUMBER):
        raise _RejectedError(name, value, f"{what} is not a number")
    if not math.isfinite(value):
        raise _RejectedError(name, value, f"{what} is not a finite number")
    if not low <= value <= high:
        raise _RejectedError(name, value, f"{what} {value!r} is outside [{low:g}, {high:g}]")
    return float(value)


def _lat_lon(msg: Any) -> tuple[float, float]:
    lat_e7 = _number(msg, "lat", -math.inf, math.inf, "latitude (degE7)")
    lon_e7 = _number(msg, "lon", -math.inf, math.inf, "longitude (degE7)")
    if lat_e7 == 0 and lon_e7 == 0:
        raise _RejectedError("lat", 0, "lat/lon are 0, 0: the sender has no position fix")
    lat, lon = lat_e7 * DEG_E7, lon_e7 * DEG_E7
    if not -90.0 <= lat <= 90.0:
        raise _RejectedError("lat", int(lat_e7), f"latitude {lat:g} deg is outside [-90, 90]")
    if not -180.0 <= lon <= 180.0:
        raise _RejectedError("lon", int(lon_e7), f"longitude {lon:g} deg is outside [-180, 180]")
    return lat, lon


def _compass_to_enu(compass_deg: float) -> float:
    """Compass/NED heading (clockwise from north, degrees) -> ENU radians in (-pi, pi]."""
    return wrap_pi(math.radians(90.0 - compass_deg))


def _check_speed(field: str, value: object, speed_mps: float, limit_mps: float) -> None:
    if speed_mps > limit_mps:
        raise _RejectedError(field, value, f"speed {speed_mps:.1f} m/s is above the plausible "
                   f"{limit_mps:g} m/s")


def _text(value: Any) -> str:
    if isinstance(value, bytes | bytearray):
        value = bytes(value).decode("ascii", errors="replace")
    return str(value or "").replace("\x00", "").rstrip("@ ").strip()


@_guard("GLOBAL_POSITION_INT")
def decode_global_position_int(
    msg: Any, max_speed_mps: float = MAX_BOAT_SPEED_MPS
) -> PositionSample | Rejected:
    """The autopilot's fused position (degE7) and NED ground velocity (cm/s)."""
    lat, lon = _lat_lon(msg)
    vx = _number(msg, "vx", -32768, 32767, "north velocity (cm/s)") / 100.0
    vy = _number(msg, "vy", -32768, 32767, "east velocity (cm/s)") / 100.0
    _check_speed("vx,vy", (msg.vx, msg.vy), math.hypot(vx, vy), max_speed_mps)
    return PositionSample(lat, lon, vx, vy, "GLOBAL_POSITION_INT")


@_guard("GLOBAL_POSITION_INT")
def decode_global_position_int_heading(msg: Any) -> HeadingSample | Rejected:
    """The autopilot's heading from GLOBAL_POSITION_INT.hdg (cdeg, 65535 = unknown)."""
    hdg = _number(msg, "hdg", 0, UINT16_UNKNOWN, "heading (cdeg)")
    if hdg == UINT16_UNKNOWN:
        raise _RejectedError("hdg", UINT16_UNKNOWN, "heading not available (65535)")
    if hdg > 36000:
        raise _RejectedError("hdg", int(hdg), f"heading {hdg:g} cdeg is outside [0, 36000]")
    return HeadingSample(_compass_to_enu(hdg / 100.0), None, "GLOBAL_POSITION_INT")


@_guard("GPS_RAW_INT")
def decode_gps_raw_int(
    msg: Any, max_speed_mps: float = MAX_BOAT_SPEED_MPS
) -> PositionSample | Rejected:
    """The receiver's raw fix: only 3D fixes; velocity from speed (cm/s) and COG (cdeg)."""
    fix = int(_number(msg, "fix_type", 0, 255, "fix type"))
    if fix < MIN_FIX_TYPE:
        raise _RejectedError("fix_type", fix, f"no 3D fix (GPS fix_type {fix} < {MIN_FIX_TYPE})")
    lat, lon = _lat_lon(msg)
    vel = _number(msg, "vel", 0, UINT16_UNKNOWN, "ground speed (cm/s)")
    cog = _number(msg, "cog", 0, UINT16_UNKNOWN, "course over ground (cdeg)")
    if cog != UINT16_UNKNOWN and cog > 36000:
        raise _RejectedError("cog", int(cog), f"course {cog:g} cdeg is outside [0, 36000]")
    vel_north: float | None = None
    vel_east: float | None = None
    if vel != UINT16_UNKNOWN:
        speed = vel / 100.0
        _check_speed("vel", int(vel), speed, max_speed_mps)
        if speed == 0.0:
            vel_north, vel_east = 0.0, 0.0
        elif cog != UINT16_UNKNOWN:
            course = math.radians(cog / 100.0)
            vel_north, vel_east = speed * math.cos(course), speed * math.sin(course)
    h_acc = getattr(msg, "h_acc", 0) or 0  # MAVLink 2 extension: 0 when not sent
    vel_acc = getattr(msg, "vel_acc", 0) or 0
    return PositionSample(
        lat, lon, vel_north, vel_east, "GPS_RAW_INT",
        pos_std_m=h_acc / 1000.0 if h_acc > 0 else None,
        vel_std_mps=vel_acc / 1000.0 if vel_acc > 0 else None,
    )


@_guard("GPS_RAW_INT")
def decode_gps_quality(msg: Any) -> GpsQuality | Rejected:
    """Fix type, satellites (255 = unknown) and HDOP (eph / 100; 65535 = unknown)."""
    fix = int(_number(msg, "fix_type", 0, 255, "fix type"))
    sats = int(_number(msg, "satellites_visible", 0, 255, "satellites"))
    eph = _number(msg, "eph", 0, UINT16_UNKNOWN, "HDOP x 100")
    return GpsQuality(
        fix,
        None if sats == UINT8_UNKNOWN else sats,
        None if eph == UINT16_UNKNOWN else eph / 100.0,
    )


@_guard("ATTITUDE")
def decode_attitude(msg: Any) -> HeadingSample | Rejected:
    """Heading from ATTITUDE.yaw (NED rad, -pi..pi) and yaw rate from yawspeed (NED rad/s)."""
    yaw = _number(msg, "yaw", -math.pi - 1e-3, math.pi + 1e-3, "yaw (rad)")
    yaw_rate = _number(msg, "yawspeed", -MAX_YAW_RATE_RADPS, MAX_YAW_RATE_RADPS,
                       "yaw rate (rad/s)")
    # NED yaw turns clockwise about a downward axis; ENU heading turns the other way.
    return HeadingSample(wrap_pi(math.pi / 2.0 - yaw), -yaw_rate, "ATTITUDE")


@_guard("VFR_HUD")
def decode_vfr_hud(msg: Any) -> HeadingSample | Rejected:
    """Heading from VFR_HUD.heading: whole compass degrees, a coarse fallback."""
    hdg = _number(msg, "heading", 0, 360, "heading (deg)")
    return HeadingSample(_compass_to_enu(hdg), None, "VFR_HUD")


def _ais_dimensions(msg: Any, flags: int) -> tuple[float | None, float | None]:
    if not flags & AIS_FLAGS_VALID_DIMENSIONS:
        return None, None
    bow = _number(msg, "dimension_bow", 0, AIS_MAX_BOW_STERN_M, "bow dimension (m)")
    stern = _number(msg, "dimension_stern", 0, AIS_MAX_BOW_STERN_M, "stern dimension (m)")
    port = _number(msg, "dimension_port", 0, AIS_MAX_PORT_STARBOARD_M, "port dimension (m)")
    starboard = _number(msg, "dimension_starboard", 0, AIS_MAX_PORT_STARBOARD_M,
                        "starboard dimension (m)")
    length, beam = bow + stern, port + starboard
    # The LARGE_* flags mean "at least this": the values are still the best lower bound.
    return (length if length > 0 else None), (beam if beam > 0 else None)


@_guard("AIS_VESSEL")
def decode_ais_vessel(msg: Any, max_speed_mps: float = MAX_AIS_SPEED_MPS) -> AisSample | Rejected:
    """One AIS_VESSEL (301), honouring AIS_FLAGS and AIS's "not available" values."""
    mmsi = int(_number(msg, "MMSI", 0, 2**32 - 1, "MMSI"))
    if not 1 <= mmsi <= MAX_MMSI:
        raise _RejectedError("MMSI", mmsi, f"MMSI {mmsi} is not a 1 to 9 digit identity")
    flags = int(_number(msg, "flags", 0, UINT16_UNKNOWN, "flags"))
    if _get(msg, "lat") == AIS_LAT_NOT_AVAILABLE_E7:
        raise _RejectedError("lat", msg.lat, "position not available (AIS latitude 91 deg)")
    if _get(msg, "lon") == AIS_LON_NOT_AVAILABLE_E7:
        raise _RejectedError("lon", msg.lon, "position not available (AIS longitude 181 deg)")
    lat, lon = _lat_lon(msg)

    speed: float | None = None
    if flags & AIS_FLAGS_VALID_VELOCITY:
        velocity = _number(msg, "velocity", 0, UINT16_UNKNOWN, "speed (cm/s)")
        if flags & AIS_FLAGS_HIGH_VELOCITY:
            raise _RejectedError("velocity", int(velocity), "AIS high-velocity flag (over 102 kn): "
                       "implausible for surface traffic")
        speed = velocity / 100.0
        if speed > max_speed_mps:
            raise _RejectedError("velocity", int(velocity), f"speed {speed:.1f} m/s is above the "
                       f"plausible {max_speed_mps:g} m/s; check the autopilot's AIS units "
                       "(not rescaled here)")
    cog_enu: float | None = None
    if flags & AIS_FLAGS_VALID_COG:
        cog = _number(msg, "COG", 0, UINT16_UNKNOWN, "course over ground (cdeg)")
        cog_enu = _compass_to_enu(cog / 100.0) if cog < AIS_ANGLE_NOT_AVAILABLE_CDEG else None
    heading = _number(msg, "heading", 0, UINT16_UNKNOWN, "heading (cdeg)")
    heading_enu = (
        _compass_to_enu(heading / 100.0) if heading < AIS_ANGLE_NOT_AVAILABLE_CDEG else None
    )
    turn_rate: float | None = None
    if flags & AIS_FLAGS_VALID_TURN_RATE and not flags & AIS_FLAGS_TURN_RATE_SIGN_ONLY:
        rot = _number(msg, "turn_rate", -128, 127, "turn rate")
        if rot != INT8_UNKNOWN:
            # AIS turn rate is positive to starboard (clockwise); ENU is counter-clockwise.
            turn_rate = math.radians(-rot * AIS_TURN_RATE_DEG_PER_UNIT)
    length, beam = _ais_dimensions(msg, flags)
    nav = int(_number(msg, "navigational_status", 0, 255, "navigational status"))
    return AisSample(
        mmsi=mmsi,
        lat_deg=lat,
        lon_deg=lon,
        cog_enu_rad=cog_enu,
        speed_mps=speed,
        heading_enu_rad=heading_enu,
        turn_rate_radps=turn_rate,
        length_m=length,
        beam_m=beam,
        name=_text(_get(msg, "name")) if flags & AIS_FLAGS_VALID_NAME else "",
        callsign=_text(_get(msg, "callsign")) if flags & AIS_FLAGS_VALID_CALLSIGN else "",
        nav_status=nav if nav <= AIS_NAV_STATUS_UNKNOWN else AIS_NAV_STATUS_UNKNOWN,
        tslc_s=_number(msg, "tslc", 0, UINT16_UNKNOWN, "time since last contact (s)"),
        vessel_type=int(_number(msg, "type", 0, 255, "vessel type")),
        position_accurate=bool(flags & AIS_FLAGS_POSITION_ACCURACY),
    )


@_guard("HOME_POSITION")
def decode_home_position(msg: Any) -> tuple[float, float] | Rejected:
    """HOME_POSITION's latitude and longitude (degE7) in degrees, range-checked: the origin
    of the local frame must never come from a field outside the globe."""
    lat_e7 = _number(msg, "latitude", -900_000_000, 900_000_000, "home latitude (degE7)")
    lon_e7 = _number(msg, "longitude", -1_800_000_000, 1_800_000_000,
                     "home longitude (degE7)")
    if lat_e7 == 0 and lon_e7 == 0:
        raise _RejectedError("latitude", 0, "home is 0, 0: the autopilot has no home yet")
    return lat_e7 * DEG_E7, lon_e7 * DEG_E7


# Shorter names for the two position decoders.
decode_global_position = decode_global_position_int
decode_gps_raw = decode_gps_raw_int

_DECODERS: dict[str, tuple[Callable[[Any], Sample | Rejected], ...]] = {
    "GLOBAL_POSITION_INT": (decode_global_position_int, decode_global_position_int_heading),
    "GPS_RAW_INT": (decode_gps_quality, decode_gps_raw_int),
    "ATTITUDE": (decode_attitude,),
    "VFR_HUD": (decode_vfr_hud,),
    "AIS_VESSEL": (decode_ais_vessel,),
}


def decode_message(msg: Any) -> tuple[Sample | Rejected, ...]:
    """Every estimation sample one message carries (empty for messages estimation ignores)."""
    get_type = getattr(msg, "get_type", None)
    if get_type is None:
        return ()
    return tuple(decoder(msg) for decoder in _DECODERS.get(get_type(), ()))

"""The autopilot's parameter table and the values behind PARAM_VALUE.

Values are stored as float32 because that is what PARAM_VALUE carries. An integer parameter
set from a float is converted as AP_Param::set_float does: 0.01 is added (subtracted for a
negative value) in float32, the result constrained to the type's range and then truncated
toward zero, so 4.6 becomes 4, 4.995 becomes 5 and -2.7 becomes -2; a ground station reads
back exactly what the vehicle will use.
"""

from __future__ import annotations

import math
import struct
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from enum import IntEnum


class ParamType(IntEnum):
    """MAV_PARAM_TYPE values ArduPilot uses."""

    INT8 = 2
    INT16 = 4
    INT32 = 6
    REAL32 = 9


_INT_RANGE = {
    ParamType.INT8: (-128, 127),
    ParamType.INT16: (-32768, 32767),
    ParamType.INT32: (-2147483648, 2147483647),
}

# Stream-rate parameter suffixes in ArduPilot's order (GCS_MAVLINK_Parameters::var_info), with
# ArduRover's defaults: 1 Hz for every telemetry group, 10 for PARAMS, 0 (off) for ADSB.
STREAM_PARAM_DEFAULTS: tuple[tuple[str, float], ...] = (
    ("RAW_SENS", 1.0), ("EXT_STAT", 1.0), ("RC_CHAN", 1.0), ("RAW_CTRL", 1.0),
    ("POSITION", 1.0), ("EXTRA1", 1.0), ("EXTRA2", 1.0), ("EXTRA3", 1.0),
    ("PARAMS", 10.0), ("ADSB", 0.0),
)
STREAM_CHANNELS = 4
"""SR0_ .. SR3_: one stream-rate block per MAVLink channel (link), as on a 4-port autopilot."""


@dataclass(frozen=True, slots=True)
class ParamSpec:
    """One parameter: its name, MAVLink type, default and whether a ground station may set it."""

    name: str
    ptype: ParamType
    default: float
    read_only: bool = False
    minimum: float = -math.inf
    maximum: float = math.inf
    doc: str = ""


def _f32(value: float) -> float:
    return struct.unpack("<f", struct.pack("<f", value))[0]


ROUNDING_ADDITION = _f32(0.01)


def ap_param_to_int(value: float, lo: int, hi: int) -> int:
    """AP_Param::set_float for an integer type: v = value +- 0.01 (float32), constrained to
    [lo, hi], then the C float-to-int conversion, which truncates toward zero."""
    v = _f32(value)
    v = _f32(v + (ROUNDING_ADDITION if v >= 0 else -ROUNDING_ADDITION))
    v = min(max(v, float(lo)), float(hi))
    return int(v)


def autopilot_param_specs() -> list[ParamSpec]:
    """ArduRover parameters this simulator honours (defaults are the firmware's). Only
    parameters a Rover has: a name outside the table gets no PARAM_VALUE, as on the vehicle
    (GUID_TIMEOUT, for one, is Copter's; Rover's guided timeout is fixed)."""
    specs = [
        ParamSpec("ARMING_CHECK", ParamType.INT32, 1, doc="0 skips the pre-arm checks"),
        ParamSpec("CRUISE_SPEED", ParamType.REAL32, 2.0, minimum=0, doc="m/s (manual modes)"),
        ParamSpec("FRAME_CLASS", ParamType.INT8, 2, read_only=True, doc="2 = boat"),
        ParamSpec("INITIAL_MODE", ParamType.INT8, 0, doc="mode number entered at boot"),
        ParamSpec("LOIT_RADIUS", ParamType.REAL32, 2.0, minimum=0, doc="m"),
        ParamSpec("LOIT_SPEED_GAIN", ParamType.REAL32, 0.5, minimum=0, doc="m/s per m"),
        ParamSpec("LOIT_TYPE", ParamType.INT8, 0, doc="0 forward or reverse, 1 forward only"),
        # Rover::init_ardupilot sets the default to 1 (loiter) on boats; the real boat reads 1
        ParamSpec("MIS_DONE_BEHAVE", ParamType.INT8, 1, minimum=0, maximum=3,
                  doc="after the last mission item, staying in AUTO: 0 stop, 1 loiter; "
                      "2 switch to ACRO, 3 to MANUAL"),
        ParamSpec("RTL_SPEED", ParamType.REAL32, 0.0, minimum=0, doc="m/s, 0 = WP_SPEED"),
        ParamSpec("SYSID_MYGCS", ParamType.INT16, 255),
        ParamSpec("SYSID_THISMAV", ParamType.INT16, 1, read_only=True),
        ParamSpec("WP_RADIUS", ParamType.REAL32, 2.0, minimum=0.1, doc="m"),
        # AR_WPNav's default (AR_WPNAV_SPEED_DEFAULT); ArduPilot's SITL parameter files set 5
        ParamSpec("WP_SPEED", ParamType.REAL32, 2.0, minimum=0, doc="m/s"),
        # Stored and reported only (nothing here acts on them), so a pre-flight check has the
        # values a real Rover would give; defaults are ArduRover's.
        ParamSpec("AIS_TYPE", ParamType.INT8, 0, doc="0 none, 1 NMEA AIVDM receiver"),
        ParamSpec("FS_ACTION", ParamType.INT8, 2, minimum=0, maximum=6,
                  doc="0 nothing, 1 RTL, 2 Hold, 3 SmartRTL or RTL, 4 SmartRTL or Hold, "
                      "5 terminate, 6 Loiter or Hold"),
        ParamSpec("FS_EKF_ACTION", ParamType.INT8, 1, minimum=0, maximum=2,
                  doc="0 disabled, 1 Hold, 2 report only"),
        ParamSpec("FS_GCS_ENABLE", ParamType.INT8, 0, minimum=0, maximum=2,
                  doc="0 off, 1 on, 2 on but continue an AUTO mission"),
        ParamSpec("FS_THR_ENABLE", ParamType.INT8, 1, minimum=0, maximum=2,
                  doc="RC throttle failsafe"),
        ParamSpec("FS_TIMEOUT", ParamType.REAL32, 1.5, minimum=1, maximum=100, doc="s"),
    ]
    for port, baud in ((0, 115), (1, 57), (2, 57)):
        specs.append(ParamSpec(f"SERIAL{port}_PROTOCOL", ParamType.INT8, 2, minimum=-1,
                               maximum=50, doc="1 MAVLink1, 2 MAVLink2, 40 AIS"))
        specs.append(ParamSpec(f"SERIAL{port}_BAUD", ParamType.INT32, baud, minimum=1,
                               maximum=2_000_000, doc="57 = 57600, 921 = 921600"))
    for chan in range(STREAM_CHANNELS):
        for suffix, default in STREAM_PARAM_DEFAULTS:
            specs.append(ParamSpec(f"SR{chan}_{suffix}", ParamType.INT16, default,
                                   minimum=0, maximum=50, doc="Hz"))
    return specs


class ParamError(ValueError):
    """A parameter override names an unknown or read-only parameter or an invalid value."""


class ParamStore:
    """Ordered parameter table with float32 values, indices and change notification."""

    def __init__(self, specs: Iterable[ParamSpec]) -> None:
        self._specs: dict[str, ParamSpec] = {}
        for spec in specs:
            if len(spec.name) > 16:
                raise ValueError(f"parameter name longer than 16 characters: {spec.name}")
            self._specs[spec.name] = spec
        self._names = list(self._specs)
        self._index = {name: i for i, name in enumerate(self._names)}
        self._values = {name: self._coerce(spec, spec.default) for name, spec in
                        self._specs.items()}
        self._listeners: list[Callable[[str, float], None]] = []

    def __len__(self) -> int:
        return len(self._names)

    def __contains__(self, name: object) -> bool:
        return name in self._specs

    @property
    def names(self) -> list[str]:
        return list(self._names)

    def spec(self, name: str) -> ParamSpec:
        return self._specs[name]

    def index(self, name: str) -> int:
        return self._index[name]

    def name_at(self, index: int) -> str | None:
        return self._names[index] if 0 <= index < len(self._names) else None

    def get(self, name: str) -> float:
        return self._values[name]

    def subscribe(self, listener: Callable[[str, float], None]) -> None:
        """Call ``listener(name, value)`` after every change."""
        self._listeners.append(listener)

    @staticmethod
    def _coerce(spec: ParamSpec, value: float) -> float:
        if spec.ptype in _INT_RANGE:
            lo, hi = _INT_RANGE[spec.ptype]
            as_int = ap_param_to_int(value, lo, hi)
            return float(min(max(as_int, spec.minimum), spec.maximum))
        return _f32(min(max(float(value), spec.minimum), spec.maximum))

    def set(self, name: str, value: float, *, force: bool = False) -> bool:
        """Set a value (rounded/clamped); False when unknown, read-only (unless forced) or NaN."""
        spec = self._specs.get(name)
        if spec is None or not math.isfinite(value) or (spec.read_only and not force):
            return False
        new = self._coerce(spec, value)
        if new != self._values[name]:
            self._values[name] = new
            for listener in self._listeners:
                listener(name, new)
        return True

    def apply_overrides(self, overrides: Mapping[str, float], source: str) -> None:
        """Apply scenario overrides, raising ParamError that names the key and the fix."""
        for name, value in overrides.items():
            spec = self._specs.get(name)
            if spec is None:
                close = [n for n in self._names if n.split("_")[0] == str(name).split("_")[0]]
                hint = f" (similar: {', '.join(close[:6])})" if close else ""
                raise ParamError(f"{source}: unknown parameter '{name}'{hint}; "
                                 "use a name from docs/sitl_boat.md")
            if isinstance(value, bool) or not isinstance(value, int | float) or \
                    not math.isfinite(value):
                raise ParamError(f"{source}: parameter '{name}' must be a finite number, "
                                 f"got {value!r}")
            if not spec.minimum <= value <= spec.maximum:
                raise ParamError(f"{source}: parameter '{name}'={value} is outside "
                                 f"[{spec.minimum:g}, {spec.maximum:g}]")
            self.set(name, float(value), force=True)

"""The typed SI values that cross into and out of estimation.

MAVLink units (degE7, cm/s, cdeg, compass and NED angles) never get past `decode`: everything
here is degrees for latitude/longitude, metres, seconds and ENU radians (counter-clockwise from
east). A message that cannot be trusted becomes a `Rejected` naming its field, so the service
can count and log bad input instead of catching exceptions.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any


@dataclass(frozen=True)
class Rejected:
    """A message (or sample) not used, and why: `field` is the MAVLink/sample field at fault."""

    field: str
    value: object
    reason: str


@dataclass(frozen=True)
class GpsQuality:
    """Receiver quality from GPS_RAW_INT; None where the receiver does not say."""

    fix_type: int
    satellites: int | None
    hdop: float | None


@dataclass(frozen=True)
class PositionSample:
    """One own-ship position fix with its ground velocity (None when not reported)."""

    lat_deg: float
    lon_deg: float
    vel_north_mps: float | None
    vel_east_mps: float | None
    source: str
    pos_std_m: float | None = None
    """The receiver's own horizontal accuracy (GPS_RAW_INT h_acc), when it gives one."""
    vel_std_mps: float | None = None
    """The receiver's own speed accuracy (GPS_RAW_INT vel_acc), when it gives one."""


@dataclass(frozen=True)
class HeadingSample:
    """Own-ship heading (where the bow points) and, when known, its rate (ENU, + = left)."""

    heading_enu_rad: float
    yaw_rate_radps: float | None
    source: str


@dataclass(frozen=True)
class AisSample:
    """One AIS_VESSEL report in SI units; None where AIS says "not available"."""

    mmsi: int
    lat_deg: float
    lon_deg: float
    cog_enu_rad: float | None
    speed_mps: float | None
    heading_enu_rad: float | None
    turn_rate_radps: float | None
    length_m: float | None
    beam_m: float | None
    name: str
    callsign: str
    nav_status: int
    tslc_s: float
    """Seconds since the receiver last heard this vessel: the report is that much older."""
    vessel_type: int = 0
    position_accurate: bool = False
    """AIS position accuracy flag: True = better than 10 m (DGNSS), False = worse."""


@dataclass(frozen=True)
class UpdateResult:
    """What a filter did with one sample.

    `reset`: the filter re-initialised after a run of consistent jumps. `ignored`: not used,
    but nothing is wrong (a fallback source standing by, a duplicate, an AIS re-send), so
    there is nothing to report.
    """

    accepted: bool
    reason: str
    reset: bool = False
    ignored: bool = False


def check_positive_params(params: Any, whole_numbers: tuple[str, ...] = ()) -> None:
    """Validate a frozen parameter dataclass: every field a finite number > 0, the fields
    named in `whole_numbers` whole numbers >= 1. Errors name the field."""
    for f in fields(params):
        value = getattr(params, f.name)
        if f.name in whole_numbers:
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"{f.name} must be a whole number >= 1, got {value!r}")
            continue
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ValueError(f"{f.name} must be a number, got {value!r}")
        if not math.isfinite(value) or value <= 0.0:
            raise ValueError(f"{f.name} must be a finite number > 0, got {value!r}")

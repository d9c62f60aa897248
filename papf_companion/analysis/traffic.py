"""AIS contacts in the log: one position series per MMSI from AIS_VESSEL reports.

Reports are validated like any input from a radio: positions out of range, "not available"
(lat 91 / lon 181) or exactly 0, 0 are dropped and counted; speed and course are kept only
when their AIS_FLAGS validity bits say so.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from pymavlink.dialects.v20 import ardupilotmega as mavlink

DEG_E7 = 1e-7
MAX_PLAUSIBLE_SOG_MPS = 60.0
"""Faster than any ship: the report's units are wrong (see docs/analysis.md)."""


@dataclass(frozen=True)
class Contact:
    """One vessel's reports in vehicle time; course ENU radians, NaN when not valid."""

    mmsi: int
    name: str
    source: str
    t_s: np.ndarray
    lat_deg: np.ndarray
    lon_deg: np.ndarray
    sog_mps: np.ndarray
    cog_enu_rad: np.ndarray
    rejected: int = 0


def _text(value: Any) -> str:
    if isinstance(value, bytes | bytearray):
        value = value.decode("ascii", errors="replace")
    return str(value).strip("\x00 @")


def ais_contacts(msgs: Sequence[Any], t_s: np.ndarray) -> list[Contact]:
    """Contacts by MMSI, reports in time order, exact duplicates (one report logged twice) once."""
    rows: dict[int, list[tuple[float, float, float, float, float]]] = {}
    names: dict[int, str] = {}
    rejected: dict[int, int] = {}
    for msg, t in zip(msgs, t_s, strict=True):
        mmsi = int(msg.MMSI)
        lat, lon = msg.lat * DEG_E7, msg.lon * DEG_E7
        if not (abs(lat) <= 90.0 and abs(lon) <= 180.0) or (lat == 0.0 and lon == 0.0):
            rejected[mmsi] = rejected.get(mmsi, 0) + 1
            continue
        flags = int(msg.flags)
        sog = msg.velocity / 100.0 if flags & mavlink.AIS_FLAGS_VALID_VELOCITY else math.nan
        if sog > MAX_PLAUSIBLE_SOG_MPS:
            sog = math.nan
        cog = (math.radians(90.0 - msg.COG / 100.0) if flags & mavlink.AIS_FLAGS_VALID_COG
               else math.nan)
        rows.setdefault(mmsi, []).append((float(t), lat, lon, sog, cog))
        name = _text(msg.name)
        if name:
            names[mmsi] = name
    out = []
    for mmsi in sorted(set(rows) | set(rejected)):
        r = sorted(set(rows.get(mmsi, [])), key=lambda row: row[0])
        a = np.array(r, dtype=float).reshape(-1, 5)
        out.append(Contact(mmsi, names.get(mmsi, ""), "AIS_VESSEL", a[:, 0], a[:, 1], a[:, 2],
                           a[:, 3], a[:, 4], rejected.get(mmsi, 0)))
    return out


def contact_from_reports(
    mmsi: int, name: str, source: str, rows: Sequence[tuple[float, float, float]]
) -> Contact:
    """A contact from (t_s, lat_deg, lon_deg) rows, e.g. the service's `contact` events."""
    a = np.array(sorted(rows), dtype=float).reshape(-1, 3)
    nan = np.full(len(a), np.nan)
    return Contact(mmsi, name, source, a[:, 0], a[:, 1], a[:, 2], nan, nan.copy())

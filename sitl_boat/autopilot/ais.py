"""Traffic reports -> AIS_VESSEL, the way ArduPilot's AP_AIS publishes what its receiver hears.

Reports are first quantised to the AIS position report's own resolution (1/10000 minute of
arc, 0.1 kn, 0.1 deg COG, whole-degree heading, the ROT "4.733 sqrt(deg/min)" code) and then
converted to MAVLink units exactly as AP_AIS::decode_position_report does (degE7, cm/s, cdeg,
cdeg/s clamped to int8), so a client sees the same numbers it would from a real receiver.
Sending follows AP_AIS::send: one vessel per call, round-robin over the receiver's list slots
(in the order vessels were first heard, a freed slot reused by the next new vessel), a vessel
only when it has changed since its last send or 30 s have passed; vessels silent for 600 s are
dropped. As in AP_AIS the send cursor and each vessel's last-send time are shared by all links:
a vessel sent on one link is not due on another until it changes or 30 s pass.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

KNOT_MPS = 0.514444
RESEND_S = 30.0
TIME_OUT_S = 600.0
LIST_MAX = 25
"""AIS_LIST_MAX default: the receiver's vessel list size."""

# AIS_FLAGS
FLAG_POSITION_ACCURACY = 1
FLAG_VALID_COG = 2
FLAG_VALID_VELOCITY = 4
FLAG_HIGH_VELOCITY = 8
FLAG_VALID_TURN_RATE = 16
FLAG_TURN_RATE_SIGN_ONLY = 32
FLAG_VALID_DIMENSIONS = 64
FLAG_LARGE_BOW_DIMENSION = 128
FLAG_LARGE_STERN_DIMENSION = 256
FLAG_LARGE_PORT_DIMENSION = 512
FLAG_LARGE_STARBOARD_DIMENSION = 1024
FLAG_VALID_CALLSIGN = 2048
FLAG_VALID_NAME = 4096


@dataclass(slots=True)
class AisVesselInfo:
    """AIS_VESSEL fields in MAVLink units, plus when the vessel was last heard."""

    mmsi: int
    lat_e7: int
    lon_e7: int
    cog_cdeg: int
    heading_cdeg: int
    velocity_cmps: int
    turn_rate_cdegps: int
    nav_status: int
    vessel_type: int
    bow_m: int
    stern_m: int
    port_m: int
    starboard_m: int
    callsign: str
    name: str
    flags: int
    last_update_s: float
    last_send_s: float | None = None
    """When AP_AIS last sent this vessel on any link (None: never)."""

    def message(self, now_s: float) -> mavlink.MAVLink_ais_vessel_message:
        tslc = int(min(max(now_s - self.last_update_s, 0.0), 65535.0))
        return mavlink.MAVLink_ais_vessel_message(
            self.mmsi, self.lat_e7, self.lon_e7, self.cog_cdeg, self.heading_cdeg,
            self.velocity_cmps, self.turn_rate_cdegps, self.nav_status, self.vessel_type,
            self.bow_m, self.stern_m, self.port_m, self.starboard_m,
            self.callsign.encode("ascii", "replace")[:7],
            self.name.encode("ascii", "replace")[:20], tslc, self.flags)


def _ais_text(value: Any, length: int) -> str:
    text = "" if value is None else str(value)
    allowed = "".join(c if 32 <= ord(c) < 96 else "?" for c in text.upper())
    return allowed[:length].rstrip()


def _latlon_e7(deg: float) -> int:
    ais_units = round(deg * 600000.0)  # 1/10000 minute
    return int(ais_units * (1e7 / 600000.0))


def _turn_rate(turn_rate_radps: float | None) -> tuple[int, int]:
    """(cdeg/s as AP_AIS stores it, flags) from a true turn rate."""
    if turn_rate_radps is None or not math.isfinite(turn_rate_radps):
        return 0, 0
    deg_per_min = math.degrees(turn_rate_radps) * 60.0
    code = round(4.733 * math.sqrt(abs(deg_per_min)))
    sign = 1 if deg_per_min > 0 else -1
    if code >= 127:
        return sign, FLAG_VALID_TURN_RATE | FLAG_TURN_RATE_SIGN_ONLY
    return int(sign * min((code / 4.733) ** 2 * (100.0 / 60.0), 126)), FLAG_VALID_TURN_RATE


def _dimensions(report: Any) -> tuple[int, int, int, int]:
    names = ("bow_m", "stern_m", "port_m", "starboard_m")
    direct = [getattr(report, n, None) for n in names]
    if None not in direct:
        return tuple(max(0, round(float(v))) for v in direct)  # type: ignore[return-value]
    dims = getattr(report, "dimensions", None)
    if dims is not None:
        values = [getattr(dims, n, None) for n in ("bow_m", "stern_m", "port_m",
                                                   "starboard_m")]
        if None in values and isinstance(dims, tuple | list) and len(dims) == 4:
            values = list(dims)
        if None not in values:
            return tuple(max(0, round(float(v))) for v in values)  # type: ignore[return-value]
    length = float(getattr(report, "length_m", 0.0) or 0.0)
    beam = float(getattr(report, "beam_m", 0.0) or 0.0)
    return round(length / 2), round(length / 2), round(beam / 2), round(beam / 2)


def vessel_info(report: Any, now_s: float) -> AisVesselInfo:
    """Quantise one world AIS report (SI units) into AIS_VESSEL fields."""
    flags = FLAG_POSITION_ACCURACY
    cog_cdeg = 0
    cog = getattr(report, "cog_rad", None)
    if cog is not None and math.isfinite(cog):
        cog_cdeg = (round(math.degrees(cog) * 10.0) % 3600) * 10
        flags |= FLAG_VALID_COG
    velocity = 0
    sog = getattr(report, "sog_mps", None)
    if sog is not None and math.isfinite(sog):
        sog_code = min(max(round(sog / KNOT_MPS * 10.0), 0), 1022)
        velocity = int(sog_code * 0.1 * KNOT_MPS * 100.0)
        flags |= FLAG_VALID_VELOCITY
        if sog_code == 1022:
            flags |= FLAG_HIGH_VELOCITY
    heading = getattr(report, "heading_rad", None)
    heading_cdeg = 51100 if heading is None or not math.isfinite(heading) else \
        (round(math.degrees(heading)) % 360) * 100
    turn_rate, turn_flags = _turn_rate(getattr(report, "turn_rate_radps", None))
    flags |= turn_flags
    bow, stern, port, starboard = _dimensions(report)
    bow, stern = min(bow, 511), min(stern, 511)
    port, starboard = min(port, 63), min(starboard, 63)
    if bow and stern and port and starboard:
        flags |= FLAG_VALID_DIMENSIONS
        flags |= FLAG_LARGE_BOW_DIMENSION if bow == 511 else 0
        flags |= FLAG_LARGE_STERN_DIMENSION if stern == 511 else 0
        flags |= FLAG_LARGE_PORT_DIMENSION if port == 63 else 0
        flags |= FLAG_LARGE_STARBOARD_DIMENSION if starboard == 63 else 0
    callsign = _ais_text(getattr(report, "callsign", ""), 7)
    name = _ais_text(getattr(report, "name", ""), 20)
    flags |= FLAG_VALID_CALLSIGN if callsign else 0
    flags |= FLAG_VALID_NAME if name else 0
    return AisVesselInfo(
        mmsi=int(report.mmsi) & 0xFFFFFFFF, lat_e7=_latlon_e7(report.lat_deg),
        lon_e7=_latlon_e7(report.lon_deg), cog_cdeg=cog_cdeg, heading_cdeg=heading_cdeg,
        velocity_cmps=velocity, turn_rate_cdegps=turn_rate,
        nav_status=int(getattr(report, "nav_status", 0) or 0) & 0xFF,
        vessel_type=int(getattr(report, "vessel_type", getattr(report, "ship_type", 0)) or 0)
        & 0xFF,
        bow_m=bow, stern_m=stern, port_m=port, starboard_m=starboard, callsign=callsign,
        name=name, flags=flags, last_update_s=now_s)


class AisTable:
    """The receiver's vessel list (AP_AIS::_list): fixed slots, shared by all links."""

    def __init__(self, max_items: int = LIST_MAX) -> None:
        self.max_items = max_items
        self.slots: list[AisVesselInfo | None] = []

    @property
    def vessels(self) -> dict[int, AisVesselInfo]:
        """The vessels heard, by MMSI, in slot order."""
        return {v.mmsi: v for v in self.slots if v is not None}

    def _slot_for(self, mmsi: int) -> int:
        """AP_AIS::get_vessel_index: the vessel's slot, else the first free one, else a new
        one while the list has room, else the slot of the vessel heard least recently."""
        free = None
        for i, info in enumerate(self.slots):
            if info is None:
                free = i if free is None else free
            elif info.mmsi == mmsi:
                return i
        if free is not None:
            return free
        if len(self.slots) < self.max_items:
            self.slots.append(None)
            return len(self.slots) - 1
        return min(range(len(self.slots)),
                   key=lambda i: self.slots[i].last_update_s)  # type: ignore[union-attr]

    def ingest(self, reports: list[Any], now_s: float) -> None:
        for report in reports:
            report_time = getattr(report, "report_time_s", None)
            stamp = now_s if report_time is None else min(float(report_time), now_s)
            info = vessel_info(report, stamp)
            index = self._slot_for(info.mmsi)
            old = self.slots[index]
            if old is not None and old.mmsi == info.mmsi:
                info.last_send_s = old.last_send_s
            self.slots[index] = info
        for i, info in enumerate(self.slots):
            if info is not None and now_s - info.last_update_s > TIME_OUT_S:
                self.slots[i] = None


class AisSender:
    """AP_AIS::send: one round-robin cursor over the list slots, shared by every link."""

    def __init__(self) -> None:
        self._send_index = -1

    def next_message(self, table: AisTable, now_s: float
                     ) -> mavlink.MAVLink_ais_vessel_message | None:
        slots = table.slots
        n = len(slots)
        for _ in range(n):
            self._send_index = (self._send_index + 1) % n
            info = slots[self._send_index]
            if info is None:
                continue
            last = info.last_send_s
            if last is None or last < info.last_update_s or now_s - last > RESEND_S:
                info.last_send_s = now_s
                return info.message(now_s)
        return None

"""NMEA 0183 AIS sentences (AIVDM/AIVDO) -> the AisSample the contact tracker already takes.

An AIS receiver or transponder on its own serial port, or a multiplexer (OpenCPN, Kplex,
SignalK) forwarding on UDP 10110, gives the same traffic ArduPilot would publish as
AIS_VESSEL, without routing it through the autopilot. pyais does the bit-level decoding;
this module adds what a live feed needs on top:

- checksums: a sentence whose checksum does not match is counted (`bad_checksum`) and
  dropped, never raised; so is one pyais cannot parse (`malformed`);
- multi-part messages (type 5 spans two sentences): fragments are gathered per channel and
  sequence id and decoded once complete; a fragment missing, out of order or older than
  `fragment_timeout_s` drops the group (`fragments_dropped`);
- static data by MMSI: name, call sign, ship type and dimensions from types 5, 19 and 24
  (parts A and B) are kept and attached to that vessel's position reports (types 1-3, 18,
  19), as AP_AIS does before it sends AIS_VESSEL;
- the own ship: AIVDO is the own transponder's report and never a contact; its MMSI (given,
  or learned from the first AIVDO) is ignored in AIVDM too (`own_ship`).

Values are converted exactly as `estimation.decode.decode_ais_vessel` does (SI units, ENU
radians, None for AIS "not available"). NMEA carries no report age, so `tslc_s` is 0: the
report is as old as the sentence.
"""

from __future__ import annotations

import math
from collections import Counter, OrderedDict
from dataclasses import dataclass, replace
from typing import Any

from pyais.exceptions import AISBaseException
from pyais.messages import AISSentence, NMEASentenceFactory

from papf_companion.estimation.decode import MAX_AIS_SPEED_MPS, MAX_MMSI
from papf_companion.estimation.samples import AisSample, Rejected
from papf_companion.planning.angles import wrap_pi

KNOT_MPS = 0.514444
SPEED_NOT_AVAILABLE_KN = 102.3
SPEED_HIGH_KN = 102.2
"""AIS SOG 1022: 102.2 kn or more."""
LAT_NOT_AVAILABLE_DEG = 91.0
LON_NOT_AVAILABLE_DEG = 181.0
COURSE_NOT_AVAILABLE_DEG = 360.0
HEADING_NOT_AVAILABLE_DEG = 511
NAV_STATUS_UNDEFINED = 15
POSITION_TYPES = frozenset({1, 2, 3, 18, 19})
STATIC_TYPES = frozenset({5, 19, 24})
FRAGMENT_TIMEOUT_S = 2.0
"""A multi-part message's sentences arrive back to back; a group older than this is lost."""
MAX_STATIC_VESSELS = 5000
"""Static records kept (least recently updated dropped first): bounded memory on a busy feed."""


@dataclass(frozen=True)
class StaticData:
    """What a vessel's static reports said; None/empty where it has not said it (yet)."""

    name: str = ""
    callsign: str = ""
    vessel_type: int = 0
    length_m: float | None = None
    beam_m: float | None = None


def _as_ap_ais_deg(deg: float) -> float:
    """The degrees AIS_VESSEL would carry for this AIS position: AP_AIS turns the report's
    1/10000 minute units into degE7 (truncating). The same report then gives the same
    latitude/longitude by either path, so the tracker recognises one that arrives both ways
    as a repeat instead of fusing it twice."""
    units = round(deg * 600000.0)
    return int(units * (1e7 / 600000.0)) * 1e-7


def _compass_to_enu(compass_deg: float) -> float:
    return wrap_pi(math.radians(90.0 - compass_deg))


def _text(value: Any) -> str:
    return str(value or "").replace("@", " ").strip()


def _dimensions(msg: Any) -> tuple[float | None, float | None]:
    """Hull length and beam from the distances to the position reference (0 = unknown)."""
    bow, stern = int(msg.to_bow or 0), int(msg.to_stern or 0)
    port, starboard = int(msg.to_port or 0), int(msg.to_starboard or 0)
    length, beam = bow + stern, port + starboard
    return (float(length) if length > 0 else None), (float(beam) if beam > 0 else None)


class NmeaAisDecoder:
    """Lines of NMEA in, AisSample (or Rejected, naming the field) out; never raises.

    `feed(data, now_s)` takes raw bytes as they arrive (a UDP datagram, a serial read):
    partial lines wait for the rest. `now_s` is only used to age out incomplete multi-part
    groups; the caller dates the samples it gets.
    """

    def __init__(self, own_mmsi: int | None = None, *,
                 max_speed_mps: float = MAX_AIS_SPEED_MPS,
                 fragment_timeout_s: float = FRAGMENT_TIMEOUT_S) -> None:
        if own_mmsi is not None and not 1 <= own_mmsi <= MAX_MMSI:
            raise ValueError(f"own_mmsi must be a 1 to 9 digit MMSI, got {own_mmsi!r}")
        self.own_mmsi = own_mmsi
        """Ignored in AIVDM; learned from the first AIVDO when not given."""
        self.max_speed_mps = max_speed_mps
        self.fragment_timeout_s = fragment_timeout_s
        self.counters: Counter[str] = Counter()
        """`sentences`, `bad_checksum`, `malformed`, `not_ais`, `unsupported_type`,
        `fragments_dropped`, `own_ship`, `position_reports`, `static_reports`, `rejected`."""
        self.static: OrderedDict[int, StaticData] = OrderedDict()
        self._groups: dict[tuple[str, str, int | None, int], tuple[float, list[AISSentence]]]
        self._groups = {}
        self._partial = b""

    # -- input -------------------------------------------------------------------------------
    def feed(self, data: bytes, now_s: float) -> list[AisSample | Rejected]:
        """Every sample in these bytes; an unterminated last line waits for more."""
        buf = self._partial + bytes(data)
        lines = buf.split(b"\n")
        self._partial = lines.pop()
        if len(self._partial) > 1024:  # no newline in 1 kB: not NMEA, do not grow forever
            self.counters["malformed"] += 1
            self._partial = b""
        out: list[AisSample | Rejected] = []
        for line in lines:
            out += self.feed_line(line, now_s)
        return out

    def flush(self, now_s: float) -> list[AisSample | Rejected]:
        """Decode a last line that came without its newline (end of a datagram)."""
        rest, self._partial = self._partial, b""
        return self.feed_line(rest, now_s) if rest.strip() else []

    def feed_line(self, line: bytes | str, now_s: float) -> list[AisSample | Rejected]:
        """One sentence (with or without its line end)."""
        raw = line.encode("ascii", "replace") if isinstance(line, str) else bytes(line)
        raw = raw.strip()
        if not raw:
            return []
        self.counters["sentences"] += 1
        try:
            sentence = NMEASentenceFactory.produce(raw)
        except (AISBaseException, ValueError, TypeError, IndexError):
            key = "malformed" if raw[:1] == b"!" or b"VD" in raw[:7] else "not_ais"
            self.counters[key] += 1
            return []
        if not isinstance(sentence, AISSentence):
            self.counters["not_ais"] += 1
            return []
        if not sentence.is_valid:
            self.counters["bad_checksum"] += 1
            return []
        whole = self._assemble(sentence, now_s)
        if whole is None:
            return []
        try:
            msg = whole.decode()
        except (AISBaseException, ValueError, TypeError, IndexError, KeyError):
            self.counters["unsupported_type" if whole.ais_id not in POSITION_TYPES | STATIC_TYPES
                          else "malformed"] += 1
            return []
        return self._message(msg, own=sentence.type.upper() == "VDO")

    # -- multi-part --------------------------------------------------------------------------
    def _assemble(self, sentence: AISSentence, now_s: float) -> AISSentence | None:
        for key, (started, _) in list(self._groups.items()):
            if now_s - started > self.fragment_timeout_s:
                del self._groups[key]
                self.counters["fragments_dropped"] += 1
        if sentence.frag_cnt == 1:
            return sentence
        key = (sentence.type, sentence.channel, sentence.seq_id, sentence.frag_cnt)
        group = self._groups.get(key)
        if sentence.frag_num == 1:
            if group is not None:
                self.counters["fragments_dropped"] += 1  # a new group before the old ended
            self._groups[key] = (now_s, [sentence])
            return None
        if group is None or group[1][-1].frag_num != sentence.frag_num - 1:
            self.counters["fragments_dropped"] += 1
            self._groups.pop(key, None)
            return None
        group[1].append(sentence)
        if sentence.frag_num < sentence.frag_cnt:
            return None
        del self._groups[key]
        return AISSentence.assemble_from_iterable(group[1])

    # -- messages ----------------------------------------------------------------------------
    def _message(self, msg: Any, own: bool) -> list[AisSample | Rejected]:
        kind = int(msg.msg_type)
        if kind not in POSITION_TYPES and kind not in STATIC_TYPES:
            self.counters["unsupported_type"] += 1
            return []
        mmsi = int(msg.mmsi)
        if own:
            if self.own_mmsi is None and 1 <= mmsi <= MAX_MMSI:
                self.own_mmsi = mmsi
            self.counters["own_ship"] += 1
            return []
        if mmsi == self.own_mmsi:
            self.counters["own_ship"] += 1
            return []
        if not 1 <= mmsi <= MAX_MMSI:
            self.counters["rejected"] += 1
            return [Rejected("mmsi", mmsi, f"MMSI {mmsi} is not a 1 to 9 digit identity")]
        if kind in STATIC_TYPES:
            self._static(kind, mmsi, msg)
            self.counters["static_reports"] += 1
        if kind not in POSITION_TYPES:
            return []
        self.counters["position_reports"] += 1
        sample = self._position(kind, mmsi, msg)
        if isinstance(sample, Rejected):
            self.counters["rejected"] += 1
        return [sample]

    def _static(self, kind: int, mmsi: int, msg: Any) -> None:
        old = self.static.pop(mmsi, StaticData())
        if kind == 24 and int(msg.partno) == 0:  # part A: the name only
            new = replace(old, name=_text(msg.shipname) or old.name)
        else:
            length, beam = _dimensions(msg) if hasattr(msg, "to_bow") else (None, None)
            new = StaticData(
                name=_text(getattr(msg, "shipname", "")) or old.name,
                callsign=_text(getattr(msg, "callsign", "")) or old.callsign,
                vessel_type=int(getattr(msg, "ship_type", 0) or 0) or old.vessel_type,
                length_m=length if length is not None else old.length_m,
                beam_m=beam if beam is not None else old.beam_m,
            )
        self.static[mmsi] = new
        while len(self.static) > MAX_STATIC_VESSELS:
            self.static.popitem(last=False)

    def _position(self, kind: int, mmsi: int, msg: Any) -> AisSample | Rejected:
        lat, lon = float(msg.lat), float(msg.lon)
        if lat == LAT_NOT_AVAILABLE_DEG or lon == LON_NOT_AVAILABLE_DEG:
            return Rejected("lat", lat, "position not available (AIS latitude 91 / "
                            "longitude 181 deg)")
        if not (-90.0 <= lat <= 90.0 and -180.0 <= lon <= 180.0):
            return Rejected("lat", (lat, lon), f"position {lat:g}, {lon:g} deg is outside "
                            "the globe")
        speed_kn = float(msg.speed)
        speed: float | None = None
        if speed_kn != SPEED_NOT_AVAILABLE_KN:
            if speed_kn >= SPEED_HIGH_KN:
                return Rejected("speed", speed_kn, "AIS SOG 102.2 kn or more: implausible for "
                                "surface traffic")
            speed = speed_kn * KNOT_MPS
            if speed > self.max_speed_mps:
                return Rejected("speed", speed_kn, f"speed {speed:.1f} m/s is above the "
                                f"plausible {self.max_speed_mps:g} m/s")
        course = float(msg.course)
        heading = int(msg.heading)
        turn_rate = None
        if kind <= 3:
            turn = msg.turn
            # pyais gives deg/min, or a TurnRate enum when the sender says only a sign or
            # nothing (ROT +-127, -128): neither is a rate to predict with.
            if type(turn) is float and math.isfinite(turn):
                turn_rate = math.radians(-turn / 60.0)  # + to starboard; ENU + is to port
        nav = int(msg.status) if kind <= 3 else NAV_STATUS_UNDEFINED
        static = self.static.get(mmsi, StaticData())
        return AisSample(
            mmsi=mmsi,
            lat_deg=_as_ap_ais_deg(lat),
            lon_deg=_as_ap_ais_deg(lon),
            cog_enu_rad=None if course >= COURSE_NOT_AVAILABLE_DEG else _compass_to_enu(course),
            speed_mps=speed,
            heading_enu_rad=None if heading >= 360 else _compass_to_enu(float(heading)),
            turn_rate_radps=turn_rate,
            length_m=static.length_m if static.beam_m is not None else None,
            beam_m=static.beam_m if static.length_m is not None else None,
            name=static.name,
            callsign=static.callsign,
            nav_status=nav if 0 <= nav <= NAV_STATUS_UNDEFINED else NAV_STATUS_UNDEFINED,
            tslc_s=0.0,
            vessel_type=static.vessel_type,
            position_accurate=bool(msg.accuracy),
        )

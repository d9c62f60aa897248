"""The simulated AIS receiver's traffic as NMEA 0183 AIVDM sentences on a UDP port.

What a real AIS receiver wired to the companion (or an OpenCPN/Kplex multiplexer forwarding
on UDP 10110) would give: every position report the world's traffic makes becomes one type 1
Class A position report, and each vessel's static and voyage data (type 5, two sentences)
follows its first report and then every `static_every_s` simulated seconds. The values are
the world's own reports, encoded by pyais at AIS resolution; the AIS_VESSEL path sees the
same reports (sitl_boat.autopilot.ais), so the two feeds agree.
"""

from __future__ import annotations

import contextlib
import math
import socket
from collections import Counter
from collections.abc import Iterable
from typing import Any

from pyais.encode import encode_dict

from sitl_boat.link import Endpoint

KNOT_MPS = 0.514444
STATIC_EVERY_S = 30.0
"""Type 5 goes out every 6 min on a real transponder; 30 s lets a short run see it often."""
ROT_SIGN_ONLY = 127
"""AIS ROT code for "turning faster than 5 deg per 30 s, no rate indicator"."""


def _rot_deg_per_min(turn_rate_radps: float) -> float:
    """The ROT value pyais encodes (deg/min, + to starboard), or +-127 for sign only."""
    if not math.isfinite(turn_rate_radps):
        return 0.0
    rot = math.degrees(turn_rate_radps) * 60.0
    if 4.733 * math.sqrt(abs(rot)) >= ROT_SIGN_ONLY - 0.5:
        return math.copysign(ROT_SIGN_ONLY, rot)
    if abs(rot) in (127.0, 128.0):  # pyais reads exactly these as codes, not rates
        rot = math.copysign(abs(rot) + 0.01, rot)
    return rot


def position_report(report: Any) -> dict[str, Any]:
    """A world AisReport (SI, compass radians) as the fields of an AIS type 1 message."""
    return {
        "type": 1,
        "mmsi": int(report.mmsi),
        "status": int(report.nav_status) & 0xF,
        "turn": _rot_deg_per_min(report.turn_rate_radps),
        "speed": min(max(report.sog_mps / KNOT_MPS, 0.0), 102.2),
        "accuracy": 1,
        "lon": float(report.lon_deg),
        "lat": float(report.lat_deg),
        "course": (math.degrees(report.cog_rad) % 360.0),
        "heading": round(math.degrees(report.heading_rad)) % 360,
        "second": int(report.report_time_s) % 60,
    }


def static_report(report: Any) -> dict[str, Any]:
    """The vessel's name, call sign, type and dimensions as an AIS type 5 message."""
    return {
        "type": 5,
        "mmsi": int(report.mmsi),
        "callsign": str(report.callsign or "")[:7],
        "shipname": str(report.name or "")[:20],
        "ship_type": int(report.ship_type) & 0xFF,
        "to_bow": min(max(round(report.bow_m), 0), 511),
        "to_stern": min(max(round(report.stern_m), 0), 511),
        "to_port": min(max(round(report.port_m), 0), 63),
        "to_starboard": min(max(round(report.starboard_m), 0), 63),
    }


class NmeaAisOut:
    """Sends the receiver's reports as AIVDM datagrams to one UDP address (one per message)."""

    def __init__(self, endpoint: Endpoint, static_every_s: float = STATIC_EVERY_S) -> None:
        if endpoint.kind != "udp":
            raise ValueError(f"NMEA output {endpoint}: only udp:HOST:PORT is supported")
        self.endpoint = endpoint
        self.static_every_s = static_every_s
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._sock.setblocking(False)
        self._last_static: dict[int, float] = {}
        self._seq = 0
        self._channel = 0
        self.counters: Counter[str] = Counter()
        """`sentences`, `datagrams`, `send_errors`."""

    def send(self, reports: Iterable[Any], now_s: float) -> None:
        """One type 1 per report, and a type 5 when that vessel's static data is due."""
        for report in reports:
            self._send_message(position_report(report))
            last = self._last_static.get(int(report.mmsi))
            if last is None or now_s - last >= self.static_every_s:
                self._last_static[int(report.mmsi)] = now_s
                self._send_message(static_report(report))

    def _send_message(self, fields: dict[str, Any]) -> None:
        channel = "AB"[self._channel]
        self._channel ^= 1
        sentences = encode_dict(fields, talker_id="AI", sentence_type="VDM",
                                radio_channel=channel, seq_id=self._seq)
        if len(sentences) > 1:
            self._seq = (self._seq + 1) % 10
        data = "".join(s + "\r\n" for s in sentences).encode("ascii")
        try:
            self._sock.sendto(data, (self.endpoint.host, self.endpoint.port))
        except OSError:  # nobody listening (ICMP refused) or a full buffer: a radio loses it
            self.counters["send_errors"] += 1
            return
        self.counters["sentences"] += len(sentences)
        self.counters["datagrams"] += 1

    def close(self) -> None:
        with contextlib.suppress(OSError):
            self._sock.close()

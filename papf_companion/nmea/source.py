"""Where an NMEA AIS feed comes from: `udp:HOST:PORT` (listen) or a serial device and baud.

UDP 10110 is the port OpenCPN, Kplex and SignalK forward NMEA on; an AIS receiver or
transponder on its own serial port talks at 38400 baud (the AIS "high speed" NMEA rate), so
that is the default when no baud is given.
"""

from __future__ import annotations

from dataclasses import dataclass

DEFAULT_NMEA_BAUD = 38400
DEFAULT_NMEA_PORT = 10110
FORMS = "udp:HOST:PORT (listen, e.g. udp:0.0.0.0:10110) or /dev/DEVICE[:BAUD] (default 38400)"


@dataclass(frozen=True)
class NmeaEndpoint:
    kind: str  # "udp" | "serial"
    host: str = ""
    port: int = 0
    device: str = ""
    baud: int = 0

    def __str__(self) -> str:
        if self.kind == "serial":
            return f"{self.device}:{self.baud}"
        return f"udp:{self.host}:{self.port}"


def _number(text: str, what: str, value: str, low: int, high: int) -> int:
    if not (value.isascii() and value.isdigit()) or not low <= int(value) <= high:
        raise ValueError(f"NMEA source '{text}': {what} '{value}' is not a whole number in "
                         f"{low}..{high}; accepted forms: {FORMS}")
    return int(value)


def parse_nmea_url(text: str) -> NmeaEndpoint:
    """Parse an NMEA source; ValueError naming the text and the accepted forms otherwise."""
    if not isinstance(text, str) or not text.strip():
        raise ValueError(f"NMEA source is empty; accepted forms: {FORMS}")
    s = text.strip()
    scheme, sep, rest = s.partition(":")
    if sep and scheme.lower() in ("udp", "udpin"):
        host, sep2, port = rest.rpartition(":")
        if not sep2 or not host:
            raise ValueError(f"NMEA source '{text}': expected udp:HOST:PORT; accepted forms: "
                             f"{FORMS}")
        return NmeaEndpoint("udp", host=host.strip("[]"),
                            port=_number(text, "port", port, 0, 65535))
    if sep and scheme.lower() == "serial":
        s = rest
    if s.startswith("/"):
        device, sep2, baud = s.rpartition(":")
        if sep2 and baud.isdigit():
            return NmeaEndpoint("serial", device=device,
                                baud=_number(text, "baud", baud, 1, 4_000_000))
        return NmeaEndpoint("serial", device=s, baud=DEFAULT_NMEA_BAUD)
    raise ValueError(f"NMEA source '{text}': unknown form; accepted forms: {FORMS}")

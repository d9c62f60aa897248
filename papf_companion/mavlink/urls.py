"""Connection URLs in the forms MAVProxy and pymavlink users already type.

``udp:`` means *listen*, as in ``mavutil.mavlink_connection``: the autopilot (or a router such
as mavlink-router / MAVProxy ``--out``) sends to us, and we answer whoever spoke last.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

DEFAULT_BAUD = 57600
"""The SiK telemetry radio and ArduPilot's SERIALn_BAUD default for telemetry ports."""

NET_KINDS = ("tcp", "udpin", "udpout")
KINDS = (*NET_KINDS, "serial")

ACCEPTED_FORMS = (
    "tcp:HOST:PORT, udpin:HOST:PORT, udpout:HOST:PORT, udp:HOST:PORT (= udpin), "
    "/dev/DEVICE[:BAUD], serial:DEVICE[:BAUD], COMn[:BAUD] (BAUD defaults to "
    f"{DEFAULT_BAUD})"
)

_COM_PORT = re.compile(r"^COM\d+$", re.IGNORECASE)
_MAX_BAUD = 20_000_000


@dataclass(frozen=True)
class Endpoint:
    """Where the autopilot is: a network address or a serial device."""

    kind: str  # "tcp" | "udpin" | "udpout" | "serial"
    host: str = ""
    port: int = 0
    device: str = ""
    baud: int = 0

    def __str__(self) -> str:
        if self.kind == "serial":
            return f"{self.device}:{self.baud}"
        host = f"[{self.host}]" if ":" in self.host else self.host
        return f"{self.kind}:{host}:{self.port}"


def _fail(text: str, problem: str) -> ValueError:
    return ValueError(f"connection URL '{text}': {problem}; accepted forms: {ACCEPTED_FORMS}")


def _parse_int(text: str, field: str, value: str, low: int, high: int) -> int:
    if not (value.isascii() and value.isdigit()):
        raise _fail(text, f"{field} '{value}' is not a whole number")
    number = int(value)
    if not low <= number <= high:
        raise _fail(text, f"{field} {number} is outside {low}..{high}")
    return number


def _parse_net(text: str, kind: str, rest: str) -> Endpoint:
    host, sep, port_text = rest.rpartition(":")
    if not sep:
        raise _fail(text, "missing ':PORT'")
    if host.startswith("[") and host.endswith("]"):
        host = host[1:-1]
    elif ":" in host:
        raise _fail(text, f"host '{host}' has a ':'; write an IPv6 address in brackets")
    if not host:
        raise _fail(text, "missing host (use 127.0.0.1 for this computer)")
    # port 0 only makes sense when we bind: any free port (what tests use)
    low = 0 if kind == "udpin" else 1
    return Endpoint(kind, host=host, port=_parse_int(text, "port", port_text, low, 65535))


def _parse_serial(text: str, rest: str) -> Endpoint:
    device, baud_text = rest, ""
    for sep in (",", ":"):  # MAVProxy writes DEVICE,BAUD; mavutil DEVICE:BAUD
        head, found, tail = rest.rpartition(sep)
        # /dev/serial/by-path/... names contain ':' themselves: only a numeric tail is a baud
        if found and head and (tail.isdigit() or not rest.startswith("/")):
            device, baud_text = head, tail
            break
    if not device:
        raise _fail(text, "missing serial device")
    if not device.startswith("/") and not _COM_PORT.match(device):
        raise _fail(text, f"serial device '{device}' is neither a /dev path nor COMn")
    baud = _parse_int(text, "baud", baud_text, 1, _MAX_BAUD) if baud_text else DEFAULT_BAUD
    return Endpoint("serial", device=device, baud=baud)


def parse_url(text: str) -> Endpoint:
    """Parse a connection URL; ValueError naming the URL and the accepted forms otherwise."""
    if not isinstance(text, str) or not text.strip():
        raise _fail(str(text), "empty")
    stripped = text.strip()
    scheme, sep, rest = stripped.partition(":")
    lower = scheme.lower()
    if sep and lower in ("tcp", "udpin", "udpout", "udp"):
        return _parse_net(text, "udpin" if lower == "udp" else lower, rest)
    if sep and lower == "serial":
        return _parse_serial(text, rest)
    if stripped.startswith("/") or _COM_PORT.match(scheme):
        return _parse_serial(text, stripped)
    raise _fail(text, f"unknown kind '{scheme}'")

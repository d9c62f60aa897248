"""Bytes <-> MAVLink messages for one link, tolerant of garbage in both directions.

One codec per link keeps the parser state and the outgoing sequence number of that channel
apart, as each of an autopilot's serial ports has its own. Malformed input is counted and
skipped; it never raises. A message that cannot be packed (a field out of its wire type's
range) is counted and dropped by :meth:`MavCodec.try_encode`, so one bad value costs one
message, never the process; it does not consume a sequence number, so a receiver sees no
gap for it.
"""

from __future__ import annotations

import struct
from collections import Counter
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

VEHICLE_SYSID = 1
VEHICLE_COMPID = 1

ENCODE_ERRORS = (struct.error, ValueError, TypeError, OverflowError, AttributeError,
                 IndexError, UnicodeError)
"""What pymavlink's pack raises for a field it cannot put on the wire."""


class MavCodec:
    """A MAVLink 2 parser and encoder for one link (sysid 1, compid 1)."""

    def __init__(self, sysid: int = VEHICLE_SYSID, compid: int = VEHICLE_COMPID) -> None:
        self._mav = mavlink.MAVLink(None, srcSystem=sysid, srcComponent=compid)
        self._mav.robust_parsing = True
        self._mav.send_callback = None
        self.bad_frames = 0
        self.parse_errors = 0
        self.encode_failed: Counter[str] = Counter()
        """Messages dropped because they could not be packed, by message name."""

    @property
    def mav(self) -> Any:
        """The pymavlink MAVLink object (its ``signing`` is set up by sitl_boat.signing)."""
        return self._mav

    def decode(self, data: bytes) -> list[Any]:
        """Every complete, valid message in ``data`` (partial frames are kept for later)."""
        out: list[Any] = []
        try:
            msgs = self._mav.parse_buffer(data)
        except Exception:
            # pymavlink can still raise on some corrupt frames; drop its buffered state
            self.parse_errors += 1
            self._reset_parser()
            return out
        for msg in msgs or ():
            if msg.get_type() == "BAD_DATA":
                self.bad_frames += 1
            else:
                out.append(msg)
        return out

    def _reset_parser(self) -> None:
        mav = self._mav
        mav.buf = bytearray()
        mav.buf_index = 0
        mav.expected_length = mavlink.HEADER_LEN_V1 + 2
        mav.have_prefix_error = False

    def encode(self, msg: Any) -> bytes:
        """Pack ``msg`` as this link's next frame (raises what pymavlink raises).

        pymavlink's ``pack`` stamps the current sequence number but only ``MAVLink.send``
        advances it; the codec advances it itself, after a successful pack, so each link
        numbers its frames 0, 1, 2, ... as an autopilot channel does.
        """
        mav = self._mav
        data = bytes(msg.pack(mav))
        mav.seq = (mav.seq + 1) % 256
        return data

    def try_encode(self, msg: Any) -> bytes | None:
        """Pack ``msg``, or count it under its name in ``encode_failed`` and return None."""
        try:
            return self.encode(msg)
        except ENCODE_ERRORS:
            self.encode_failed[_name(msg)] += 1
            return None


def _name(msg: Any) -> str:
    try:
        return str(msg.get_type())
    except Exception:
        return type(msg).__name__

"""Bytes <-> MAVLink messages for one link, tolerant of garbage.

One codec per link keeps the parser state and the outgoing sequence number of that channel
apart, as each of an autopilot's serial ports has its own. Malformed input is counted and
skipped; it never raises.
"""

from __future__ import annotations

from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

VEHICLE_SYSID = 1
VEHICLE_COMPID = 1


class MavCodec:
    """A MAVLink 2 parser and encoder for one link (sysid 1, compid 1)."""

    def __init__(self, sysid: int = VEHICLE_SYSID, compid: int = VEHICLE_COMPID) -> None:
        self._mav = mavlink.MAVLink(None, srcSystem=sysid, srcComponent=compid)
        self._mav.robust_parsing = True
        self._mav.send_callback = None
        self.bad_frames = 0
        self.parse_errors = 0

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
        """Pack ``msg`` as this link's next frame."""
        return bytes(msg.pack(self._mav))

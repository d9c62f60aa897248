"""Bytes <-> MAVLink messages for the companion's one link to the autopilot.

Radio links corrupt and drop bytes, and routers interleave streams, so :meth:`MavCodec.feed`
never raises: every valid frame comes out, everything else is counted by reason in
``counters``. pymavlink's robust parser already skips junk before a start byte; on top of it a
frame that fails its checks (CRC, flags, signature) is re-scanned from its second byte, because
a corrupted length byte makes the parser swallow the start of the next, good frame. Frames with
an id the dialect does not know cannot be checked (their CRC seed is unknown); they are
counted as ``unknown_id`` and skipped whole, as pymavlink frames them.

The result does not depend on how the stream is chunked: feeding it byte by byte gives the
same messages as feeding it at once (only the number of ``bad_prefix`` runs may differ, so
junk is also counted in bytes, ``junk_bytes``).
"""

from __future__ import annotations

from collections import Counter
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from papf_companion.mavlink.signing import SigningSetup, apply_signing

COMPANION_SYSTEM_ID = 1
COMPANION_COMPONENT_ID = mavlink.MAV_COMP_ID_ONBOARD_COMPUTER

_MARKER_V1 = mavlink.PROTOCOL_MARKER_V1
_MARKER_V2 = mavlink.PROTOCOL_MARKER_V2
_IFLAG_SIGNED = mavlink.MAVLINK_IFLAG_SIGNED
_FRAME_V1 = mavlink.HEADER_LEN_V1 + 2
"""Bytes of a MAVLink 1 frame besides its payload (header and checksum)."""
_FRAME_V2 = mavlink.HEADER_LEN_V2 + 2
_SIGNATURE = mavlink.MAVLINK_SIGNATURE_BLOCK_LEN

_BAD_REASONS = (
    ("crc", "bad_crc"),
    ("length", "bad_length"),
    ("incompat_flags", "bad_flags"),
    ("signature", "bad_signature"),
)


def _reason_key(reason: str) -> str:
    text = reason.lower()
    for needle, key in _BAD_REASONS:
        if needle in text:
            return key
    return "bad_other"


class MavCodec:
    """A MAVLink 2 parser plus an encoder stamping the companion's ids and sequence."""

    def __init__(self, system_id: int = COMPANION_SYSTEM_ID,
                 component_id: int = COMPANION_COMPONENT_ID, *,
                 signing: SigningSetup | None = None) -> None:
        for name, value in (("system_id", system_id), ("component_id", component_id)):
            if not isinstance(value, int) or not 1 <= value <= 255:
                raise ValueError(f"{name} must be a whole number in 1..255, got {value!r}")
        self._mav = mavlink.MAVLink(None, srcSystem=system_id, srcComponent=component_id)
        self._mav.robust_parsing = True
        self.signing = signing
        """MAVLink 2 signing: every frame sent is signed; see mavlink.signing."""
        if signing is not None:
            apply_signing(self._mav, signing)
        self.counters: Counter[str] = Counter()
        """``received`` (good messages), ``bad_prefix`` runs and ``junk_bytes``, ``bad_crc``,
        ``bad_length``, ``bad_flags``, ``bad_signature``, ``bad_other``, ``unknown_id``,
        ``parser_reset``, ``sent``."""

    @property
    def system_id(self) -> int:
        return int(self._mav.srcSystem)

    @property
    def component_id(self) -> int:
        return int(self._mav.srcComponent)

    def feed(self, data: bytes) -> list[Any]:
        """Every complete valid message in ``data``; partial frames wait for more bytes."""
        out: list[Any] = []
        mav = self._mav
        chunk: bytes = bytes(data)
        if mav.buf_index == len(mav.buf):
            chunk = self._whole_frames(chunk, out)
            if not chunk:
                return out
        while True:
            start = mav.buf_index
            try:
                msg = mav.parse_char(chunk)
            except Exception:
                # pymavlink raised despite robust parsing: resume one byte further on
                self.counters["parser_reset"] += 1
                pending = bytes(mav.buf[start:])
                self._reset()
                chunk = pending[1:]
                if not chunk:
                    return out
                continue
            chunk = b""
            if msg is None:
                return out
            kind = msg.get_type()
            if kind == "BAD_DATA":
                if msg.reason == "Bad prefix":
                    self.counters["bad_prefix"] += 1
                    self.counters["junk_bytes"] += len(msg.data)
                    continue
                self.counters[_reason_key(msg.reason)] += 1
                self.counters["junk_bytes"] += 1
                # re-scan what followed the false start byte
                chunk = bytes(msg.data[1:]) + bytes(mav.buf[mav.buf_index:])
                self._reset()
                continue
            if kind.startswith("UNKNOWN_"):
                self.counters["unknown_id"] += 1
                continue
            self.counters["received"] += 1
            out.append(msg)

    def _whole_frames(self, chunk: bytes, out: list[Any]) -> bytes:
        """Decode the well-formed frames at the head of ``chunk``; the bytes left over.

        The common case, a read that brings whole frames and nothing else, goes straight to
        pymavlink's ``decode``, which is what its byte parser ends in: the same messages
        without the parser's buffer copies and per-call bookkeeping (about 4 us of the 13 a
        frame costs). Anything else (junk, a partial or bad frame, an error) stops the scan
        there and the rest goes through the byte parser as before, so the result is the same
        either way.
        """
        mav = self._mav
        buf = bytearray(chunk)
        n = len(buf)
        i = 0
        received = 0
        while i + 3 <= n:
            magic = buf[i]
            if magic == _MARKER_V2:
                flags = buf[i + 2]
                if flags & ~_IFLAG_SIGNED:
                    break
                size = buf[i + 1] + _FRAME_V2 + (_SIGNATURE if flags else 0)
            elif magic == _MARKER_V1:
                size = buf[i + 1] + _FRAME_V1
            else:
                break
            if i + size > n:
                break
            try:
                msg = mav.decode(buf[i:i + size])
            except Exception:
                break  # the byte parser will say what is wrong with it
            i += size
            if msg.get_type().startswith("UNKNOWN_"):
                self.counters["unknown_id"] += 1
                continue
            received += 1
            out.append(msg)
        if i:
            mav.total_bytes_received += i
            mav.total_packets_received += received
            self.counters["received"] += received
        return chunk[i:] if i < n else b""

    def _reset(self) -> None:
        mav = self._mav
        mav.buf = bytearray()
        mav.buf_index = 0
        mav.expected_length = mavlink.HEADER_LEN_V1 + 2
        mav.have_prefix_error = False

    def encode(self, msg: Any) -> bytes:
        """Pack ``msg`` as the next MAVLink 2 frame from the companion.

        pymavlink's ``pack`` stamps the current sequence number but only ``MAVLink.send``
        advances it, so the codec advances it after a successful pack: frames are numbered
        0, 1, 2, ... and a receiver's loss statistics stay right. A message that cannot be
        packed (a field outside its wire type) raises what pymavlink raises and takes no
        sequence number.
        """
        mav = self._mav
        data = bytes(msg.pack(mav))
        mav.seq = (mav.seq + 1) % 256
        self.counters["sent"] += 1
        return data

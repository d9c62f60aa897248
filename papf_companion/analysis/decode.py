"""Frames to pymavlink message objects, as the dialect's `MAVLink.decode` builds them.

The reader has framed each record and checked its CRC already; `MAVLink.decode` would unpack
the header again, copy the frame to check the CRC a second time in Python, and reorder the
fields in a Python loop. This builds the same object (the dialect's class with the same field
values, `_header`, `_msgbuf`, `_payload`, `_crc`, `_signed`) from a per-type layout worked out
once, which is most of the cost of decoding a wanted message. Any frame it cannot build
(none in practice) goes to `MAVLink.decode`, so its error is pymavlink's.
"""

from __future__ import annotations

from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

CRC_BYTES = 2
_MAP: dict[int, Any] = mavlink.mavlink_map
_Header = mavlink.MAVLink_header


class _Layout:
    """How a type's unpacked payload becomes its constructor's arguments."""

    __slots__ = ("arrays", "cls", "order", "size", "strings", "unpack")

    def __init__(self, cls: Any) -> None:
        self.cls = cls
        self.unpack = cls.unpacker.unpack
        self.size = cls.unpacker.size
        lengths = cls.lengths
        self.strings = "s" in cls.unpacker.format
        if sum(lengths) == len(lengths):  # no arrays: fields in wire order, reordered
            self.order: list[int] | None = list(cls.orders)
            self.arrays: list[tuple[int, int]] = []
        else:  # (first item, length) of each field in the constructor's order
            self.order = None
            self.arrays = [(sum(lengths[:o]), lengths[o]) for o in cls.orders]

    def args(self, t: tuple[Any, ...]) -> list[Any]:
        if self.order is not None:
            out = [t[i] for i in self.order]
        else:
            out = []
            for tip, n in self.arrays:
                item = t[tip]
                out.append(item if n == 1 or isinstance(item, bytes) else list(t[tip : tip + n]))
        if self.strings:
            for i, item in enumerate(out):
                if isinstance(item, bytes):
                    out[i] = item.rstrip(b"\x00")
        return out


_LAYOUTS: dict[int, _Layout] = {}


def decode_frame(frame: bytes, msg_id: int, decoder: Any) -> Any:
    """The message of one CRC-checked frame (MAVLink 1 or 2, known id), as `decoder.decode`
    returns it; MAVError as it raises it."""
    layout = _LAYOUTS.get(msg_id)
    if layout is None:
        layout = _LAYOUTS[msg_id] = _Layout(_MAP[msg_id])
    msgbuf = bytearray(frame)
    try:
        if frame[0] == mavlink.PROTOCOL_MARKER_V1:
            header_len, incompat, compat = 6, 0, 0
            seq, src_system, src_component = frame[2], frame[3], frame[4]
        else:
            header_len, incompat, compat = 10, frame[2], frame[3]
            seq, src_system, src_component = frame[4], frame[5], frame[6]
        sig = mavlink.MAVLINK_SIGNATURE_BLOCK_LEN if incompat & mavlink.MAVLINK_IFLAG_SIGNED else 0
        end = len(frame) - CRC_BYTES - sig
        payload = frame[header_len:end]
        size = layout.size
        payload = payload + bytes(size - len(payload)) if len(payload) < size else payload[:size]
        m = layout.cls(*layout.args(layout.unpack(payload)))
    except Exception:  # pymavlink's own error (or its message) for whatever went wrong
        return decoder.decode(msgbuf)
    m._signed = False  # no signing key is set, so pymavlink accepts no signature either
    m._msgbuf = msgbuf
    m._payload = msgbuf[6:end]  # pymavlink's slice, from 6 for MAVLink 2 too
    m._crc = frame[end] | (frame[end + 1] << 8)
    m._header = _Header(msg_id, incompat, compat, frame[1], seq, src_system, src_component)
    return m

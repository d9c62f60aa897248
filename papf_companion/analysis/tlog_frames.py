"""The tlog record and MAVLink frame layout, and the dialect tables the reader checks with.

A tlog is [8-byte big-endian Unix microseconds][one MAVLink 1 (0xFE) or 2 (0xFD) frame],
repeated. The CRC is the C one pymavlink itself uses (fastcrc's `mcrf4xx`) when it is
installed, pymavlink's `x25crc` otherwise.
"""

from __future__ import annotations

import struct
from collections.abc import Callable
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

MAGIC_V1 = 0xFE
MAGIC_V2 = 0xFD
HEADER_V1_BYTES = 6
HEADER_V2_BYTES = 10
CRC_BYTES = 2
SIGNATURE_BYTES = 13
IFLAG_SIGNED = 0x01
TIMESTAMP_BYTES = 8

STAMP = struct.Struct(">Q")
MESSAGE_CLASSES: dict[int, Any] = mavlink.mavlink_map
NAME_TO_ID: dict[str, int] = {cls.msgname: mid for mid, cls in MESSAGE_CLASSES.items()}
CRC_EXTRA: dict[int, bytes] = {
    mid: bytes((cls.crc_extra,)) for mid, cls in MESSAGE_CLASSES.items()}
INSTANCE_IDS = frozenset(
    mid for mid, cls in MESSAGE_CLASSES.items() if cls.instance_field is not None)
_mcrf4xx = getattr(mavlink, "mcrf4xx", None)


def _crc_fallback(buf: bytes, crc: int) -> int:
    acc = mavlink.x25crc()
    acc.crc = crc
    acc.accumulate(bytes(buf))
    return int(acc.crc)


mavlink_crc: Callable[[bytes, int], int] = _mcrf4xx if _mcrf4xx is not None else _crc_fallback


def message_id(type_name: str) -> int | None:
    """The dialect's id for a message type name (None if the dialect has no such type)."""
    return NAME_TO_ID.get(type_name)


def type_name(msg_id: int) -> str:
    """The type name pymavlink gives a message id ("UNKNOWN_<id>" outside the dialect)."""
    cls = MESSAGE_CLASSES.get(msg_id)
    return str(cls.msgname) if cls is not None else f"UNKNOWN_{msg_id}"

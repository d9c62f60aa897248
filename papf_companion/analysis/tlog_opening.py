"""The parser state pymavlink is in when it starts reading a tlog it has just opened."""

from __future__ import annotations

from typing import Any

from papf_companion.analysis.tlog_frames import (
    CRC_BYTES,
    HEADER_V1_BYTES,
    HEADER_V2_BYTES,
    IFLAG_SIGNED,
    INSTANCE_IDS,
    MAGIC_V1,
    MAGIC_V2,
    MESSAGE_CLASSES,
    SIGNATURE_BYTES,
    TIMESTAMP_BYTES,
)
from papf_companion.analysis.tlog_reader import RecordReader


def opening_parser_state(data: Any) -> RecordReader:
    """The parser state pymavlink is left in when it opens a tlog, before the first read.

    `mavlink_connection(path)` opens a tlog as `mavmmaplog`, which indexes the file first: it
    walks the records assuming no damage and parses the first record of each known type it
    meets through the same parser, then rewinds the file but not the parser. What that leaves
    (a partial buffer, the last good timestamp) decides how the first damaged stretch is read,
    e.g. whether junk before the first frame is skipped by the timestamp scan. Reproduced here
    so that junk is read the same way.
    """
    walker = RecordReader(data, (), None)
    n = len(data)
    ofs = 0
    seen: set[int] = set()
    instanced: set[int] = set()
    ahead = {MAGIC_V1: -1, MAGIC_V2: -1}  # the next position of each magic byte, once found

    def next_magic(at: int) -> int:
        for magic, found in ahead.items():
            if found < at:
                pos = data.find(bytes((magic,)), at)
                ahead[magic] = pos if pos >= 0 else n
        return min(ahead.values())

    while ofs + TIMESTAMP_BYTES + HEADER_V1_BYTES < n:
        marker = data[ofs + 8]
        payload = data[ofs + 9]
        if marker == MAGIC_V1:
            msg_id = data[ofs + 13]
            length = payload + TIMESTAMP_BYTES + HEADER_V1_BYTES + CRC_BYTES
            payload_at = TIMESTAMP_BYTES + HEADER_V1_BYTES
        elif marker == MAGIC_V2:
            if ofs + TIMESTAMP_BYTES + HEADER_V2_BYTES > n:
                break
            msg_id = data[ofs + 15] | (data[ofs + 16] << 8) | (data[ofs + 17] << 16)
            length = payload + TIMESTAMP_BYTES + HEADER_V2_BYTES + CRC_BYTES
            if data[ofs + 10] & IFLAG_SIGNED:
                length += SIGNATURE_BYTES
            payload_at = TIMESTAMP_BYTES + HEADER_V2_BYTES
        else:
            # pymavlink steps one byte; jump straight to the next byte that could be a marker.
            ofs = next_magic(ofs + TIMESTAMP_BYTES + 1) - TIMESTAMP_BYTES
            continue
        if msg_id not in seen:
            if msg_id not in MESSAGE_CLASSES:
                ofs += length
                continue
            seen.add(msg_id)
            walker.pos = ofs
            walker.last_id = None
            walker.step()
            if walker.last_id in INSTANCE_IDS:
                instanced.add(msg_id)
        if msg_id in instanced and ofs + payload_at + payload > n:
            break
        ofs += length
    return walker

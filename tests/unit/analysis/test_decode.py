"""The lean decoder builds the very objects pymavlink's `MAVLink.decode` builds."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from papf_companion.analysis import tlog, tlog_reader
from papf_companion.analysis.decode import decode_frame

PER_TYPE = 300
"""Messages compared per type and log: every type the logs hold, in a few seconds."""
TLOGS = sorted((Path(__file__).resolve().parents[2] / "data" / "tlogs").glob("*.tlog"))


def _frames(path: Path, monkeypatch: pytest.MonkeyPatch) -> list[bytes]:
    """Every CRC-good frame of a known type in a log, as the reader hands them to decoding."""
    frames: list[bytes] = []

    def keep(frame: bytes, msg_id: int, decoder: object) -> object:
        frames.append(bytes(frame))
        return decode_frame(frame, msg_id, decoder)

    monkeypatch.setattr(tlog_reader, "decode_frame", keep)
    tlog.scan_tlog_bytes(path.read_bytes(), [c.msgname for c in mavlink.mavlink_map.values()])
    monkeypatch.undo()
    return frames


def _same(a: object, b: object) -> bool:
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    return type(a) is type(b) and a == b


@pytest.mark.parametrize("path", TLOGS, ids=[p.name for p in TLOGS])
def test_every_message_of_the_test_logs_decodes_as_pymavlink_decodes_it(
        path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    decoder = mavlink.MAVLink(None)
    decoder.robust_parsing = True
    checked = 0
    per_type: dict[int, int] = {}
    for frame in _frames(path, monkeypatch):
        msg_id = frame[5] if frame[0] == 0xFE else frame[7] | frame[8] << 8 | frame[9] << 16
        if msg_id not in mavlink.mavlink_map or per_type.get(msg_id, 0) >= PER_TYPE:
            continue
        per_type[msg_id] = per_type.get(msg_id, 0) + 1
        try:
            want = decoder.decode(bytearray(frame))
        except mavlink.MAVError:  # not reached: the reader decodes CRC-good frames only
            pytest.fail(f"pymavlink refuses a frame the reader decodes: {frame.hex()}")
        got = decode_frame(frame, msg_id, decoder)
        assert type(got) is type(want)
        for name in want.get_fieldnames():
            assert _same(getattr(got, name), getattr(want, name)), (want.get_type(), name)
        assert vars(got._header) == vars(want._header)
        assert (got._msgbuf, got._payload, got._crc, got._signed) == (
            want._msgbuf, want._payload, want._crc, want._signed)
        assert got.to_dict() == want.to_dict() or "nan" in str(want.to_dict()).lower()
        checked += 1
    assert checked > 500 and len(per_type) > 10

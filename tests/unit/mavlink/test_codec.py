"""The codec: companion ids and sequence out; valid frames in whatever the chunking; garbage
counted, never raised, and recovered from."""

from __future__ import annotations

import struct
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from papf_companion.mavlink.codec import MavCodec

TLOGS = Path(__file__).resolve().parents[2] / "data" / "tlogs"


def _frames(msgs: list[Any], first_seq: int = 0) -> bytes:
    """The vehicle's frames of ``msgs``, numbered from ``first_seq``.

    A fresh packer each call: the sequence number is part of the CRC, and whether a CRC byte
    happens to be a start byte decides how a damaged frame before it is re-scanned, so a test
    must not depend on how many frames earlier tests packed.
    """
    vehicle = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    vehicle.seq = first_seq
    out = b""
    for msg in msgs:
        out += msg.pack(vehicle)
        vehicle.seq = (vehicle.seq + 1) % 256
    return out


def _heartbeat(mode: int = 4) -> Any:
    return mavlink.MAVLink_heartbeat_message(11, 3, 129, mode, 4, 3)


def _bufs(msgs: list[Any]) -> list[bytes]:
    return [bytes(m.get_msgbuf()) for m in msgs]


def test_encode_stamps_companion_ids_mavlink2_and_counts_sequence() -> None:
    codec = MavCodec()
    first = codec.encode(_heartbeat())
    second = codec.encode(_heartbeat())
    assert first[0] == 0xFD and second[0] == 0xFD  # MAVLink 2
    parsed = mavlink.MAVLink(None).parse_buffer(first + second)
    assert [m.get_srcSystem() for m in parsed] == [1, 1]
    assert [m.get_srcComponent() for m in parsed] == [191, 191]
    assert [m.get_seq() for m in parsed] == [0, 1]
    assert codec.counters["sent"] == 2


def test_sequence_wraps_after_255_and_unpackable_message_takes_no_number() -> None:
    codec = MavCodec(system_id=7)
    for _ in range(256):
        codec.encode(_heartbeat())
    bad = mavlink.MAVLink_heartbeat_message(11, 3, 129, -1, 4, 3)  # uint32 custom_mode < 0
    with pytest.raises(struct.error):
        codec.encode(bad)
    msg = mavlink.MAVLink(None).parse_buffer(codec.encode(_heartbeat()))[0]
    assert (msg.get_seq(), msg.get_srcSystem()) == (0, 7)


def test_invalid_ids_are_refused_with_the_field_named() -> None:
    with pytest.raises(ValueError, match="component_id must be"):
        MavCodec(component_id=0)


def test_feed_returns_messages_with_raw_frames() -> None:
    data = _frames([_heartbeat(), mavlink.MAVLink_statustext_message(6, b"hello")])
    codec = MavCodec()
    msgs = codec.feed(data)
    assert [m.get_type() for m in msgs] == ["HEARTBEAT", "STATUSTEXT"]
    assert b"".join(_bufs(msgs)) == data
    assert codec.counters["received"] == 2


_messages = st.one_of(
    st.builds(_heartbeat, st.integers(0, 16)),
    st.builds(lambda t: mavlink.MAVLink_statustext_message(4, t.encode()),
              st.text("abc XYZ09", max_size=50)),
    st.builds(lambda c, p: mavlink.MAVLink_command_ack_message(c, p, 0, 0, 1, 191),
              st.integers(0, 65535), st.integers(0, 5)),
    st.builds(lambda v: mavlink.MAVLink_param_value_message(b"WP_SPEED", v, 9, 900, 65535),
              st.floats(-1e6, 1e6)),
)


@settings(max_examples=60, deadline=None)
@given(st.lists(_messages, min_size=1, max_size=12), st.data())
def test_any_chunking_gives_the_same_messages(msgs: list[Any], data: st.DataObject) -> None:
    stream = _frames(msgs)
    whole = MavCodec().feed(stream)
    one_by_one = MavCodec()
    bytewise: list[Any] = []
    for i in range(len(stream)):
        bytewise += one_by_one.feed(stream[i:i + 1])
    cuts = sorted(data.draw(st.lists(st.integers(0, len(stream)), max_size=6)))
    chunked_codec = MavCodec()
    chunked: list[Any] = []
    for start, end in zip([0, *cuts], [*cuts, len(stream)], strict=True):
        chunked += chunked_codec.feed(stream[start:end])
    assert _bufs(whole) == _bufs(bytewise) == _bufs(chunked) == _bufs(
        mavlink.MAVLink(None).parse_buffer(stream) or [])
    assert len(whole) == len(msgs)


@settings(max_examples=60, deadline=None)
@given(st.binary(max_size=400), st.integers(1, 64))
def test_garbage_never_raises_and_later_frames_get_through(junk: bytes, chunk: int) -> None:
    codec = MavCodec()
    # a false header in the junk may claim up to 280 bytes; 20 frames are 420 bytes
    stream = junk + _frames([_heartbeat(10)] * 20)
    got: list[Any] = []
    for i in range(0, len(stream), chunk):
        got += codec.feed(stream[i:i + chunk])
    assert len(got) >= 6
    assert all(m.get_type() == "HEARTBEAT" and m.custom_mode == 10 for m in got[-6:])


def test_junk_without_start_bytes_is_counted_in_bytes() -> None:
    junk = bytes(range(0, 250)) * 2  # no 0xFD/0xFE in it
    codec = MavCodec()
    msgs = codec.feed(junk[:137] + _frames([_heartbeat()]) + junk[137:] + _frames([_heartbeat()]))
    assert len(msgs) == 2
    assert codec.counters["junk_bytes"] == len(junk)
    assert codec.counters["bad_prefix"] == 2


def test_bad_crc_is_counted_and_the_next_frame_decodes() -> None:
    bad = bytearray(_frames([_heartbeat()]))
    bad[12] ^= 0x55  # a payload byte
    codec = MavCodec()
    msgs = codec.feed(bytes(bad) + _frames([_heartbeat(15)]))
    assert [m.custom_mode for m in msgs] == [15]
    assert codec.counters["bad_crc"] == 1


def test_truncated_frame_does_not_swallow_the_next_one() -> None:
    """pymavlink alone would read the truncated frame's length across the next frame's
    start and lose both; the codec re-scans after the failed check."""
    cut = _frames([mavlink.MAVLink_statustext_message(6, b"x" * 50)])[:20]
    good = _frames([_heartbeat(mode) for mode in range(10, 14)])
    plain = mavlink.MAVLink(None)
    plain.robust_parsing = True
    assert [m.get_type() for m in plain.parse_buffer(cut + good) or []].count("HEARTBEAT") < 4
    codec = MavCodec()
    msgs = codec.feed(cut + good)
    assert [m.custom_mode for m in msgs] == [10, 11, 12, 13]
    assert codec.counters["bad_crc"] + codec.counters["bad_other"] >= 1


def test_unknown_message_id_is_counted_and_skipped_whole() -> None:
    payload = b"\x01\x02\x03\x04"
    header = bytes([0xFD, len(payload), 0, 0, 0, 1, 1]) + (0xFFFF00).to_bytes(3, "little")
    unknown = header + payload + b"\x00\x00"
    codec = MavCodec()
    msgs = codec.feed(unknown + _frames([_heartbeat(3)]))
    assert [m.custom_mode for m in msgs] == [3]
    assert codec.counters["unknown_id"] == 1


def test_bad_incompat_flags_are_counted_and_recovered_from() -> None:
    frame = bytearray(_frames([_heartbeat()]))
    frame[2] = 0x80  # an incompatibility flag nobody defines
    codec = MavCodec()
    msgs = codec.feed(bytes(frame) + _frames([_heartbeat(5)], first_seq=1))
    assert [m.custom_mode for m in msgs] == [5]
    assert codec.counters["bad_flags"] == 1


def test_bad_incompat_flags_are_recovered_from_whatever_the_sequence() -> None:
    """For a few sequence numbers the bad frame's CRC holds a start byte; the false frame it
    begins must wait for its length in bytes, then fail its own check and give every good
    frame back (a stream that stopped right after it could not be read yet)."""
    good = [_heartbeat(mode) for mode in range(5, 25)]  # 420 bytes: more than any frame
    for seq in range(256):
        frame = bytearray(_frames([_heartbeat()], first_seq=seq))
        frame[2] = 0x80
        codec = MavCodec()
        msgs = codec.feed(bytes(frame) + _frames(good, first_seq=(seq + 1) % 256))
        assert [m.custom_mode for m in msgs] == list(range(5, 25)), seq
        assert codec.counters["bad_flags"] >= 1, seq


def _is_subsequence(part: list[bytes], whole: list[bytes]) -> bool:
    it = iter(whole)
    return all(any(x == y for y in it) for x in part)


def test_real_tlog_bytes_as_one_noisy_stream(tmp_path: Path) -> None:
    """A real ArduSub log with many bad checksums, read as a raw stream: its 8-byte stamps
    are junk between frames. Nearly every frame pymavlink's tlog reader finds comes out, and
    nothing else does."""
    raw = (TLOGS / "ardusub_bad_checksums.tlog").read_bytes()[:300_000]
    excerpt = tmp_path / "excerpt.tlog"
    excerpt.write_bytes(raw)
    log = mavutil.mavlink_connection(str(excerpt), robust_parsing=True)
    reference: list[bytes] = []
    bad = 0
    while (msg := log.recv_msg()) is not None:
        if msg.get_type() == "BAD_DATA":
            bad += 1
        elif not msg.get_type().startswith("UNKNOWN"):
            reference.append(bytes(msg.get_msgbuf()))
    log.close()
    assert bad > 50
    codec = MavCodec()
    got: list[bytes] = []
    for i in range(0, len(raw), 1500):
        got += _bufs(codec.feed(raw[i:i + 1500]))
    assert len(got) >= 0.995 * len(reference)
    assert _is_subsequence(got, reference)
    assert codec.counters["bad_crc"] >= bad

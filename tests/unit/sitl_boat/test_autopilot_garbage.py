"""Malformed and unknown input is counted and ignored; nothing crashes the autopilot."""

from __future__ import annotations

import random

from hypothesis import given, settings
from hypothesis import strategies as st
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from sitl_boat.autopilot import MavCodec


def test_random_bytes_are_counted_not_fatal(harness) -> None:
    h = harness.boot()
    rng = random.Random(4)
    for _ in range(200):
        h.send_bytes(bytes(rng.getrandbits(8) for _ in range(rng.randint(1, 300))))
    # frames that happen to start with a magic byte fail their CRC: counted as malformed
    garbage = b"\xfd\x09\x00\x00\x00\xff\xbe\x00\x00\x00" + b"\x00" * 20
    h.send_bytes(garbage * 5)
    h.run(2.0)
    assert h.ap.counters.malformed > 0
    h.send_bytes(b"\x00" * 300)  # line noise completes any half-received frame
    assert h.set_mode(15) == 0  # still answers afterwards


def test_unknown_message_id_is_counted(harness) -> None:
    h = harness
    msg = h.gcs.heartbeat_encode(6, 8, 0, 0, 0)
    frame = bytearray(msg.pack(h.gcs))
    # re-pack as an id the dialect does not know (CRC will not match -> bad data or unknown)
    frame[7:10] = (60000).to_bytes(3, "little")
    h.send_bytes(bytes(frame))
    assert h.ap.counters.unknown + h.ap.counters.malformed >= 1


def test_nonsense_field_values_do_not_crash(harness) -> None:
    h = harness.ready_guided()
    h.clear()
    nan = float("nan")
    h.send(h.gcs.set_attitude_target_encode(0, 1, 1, 39, [nan, nan, nan, nan], 0, 0, 0, nan))
    h.send(h.gcs.command_long_encode(1, 1, 176, 0, nan, nan, 0, 0, 0, 0, 0))
    h.send(h.gcs.command_long_encode(1, 1, 511, 0, nan, 1e30, 0, 0, 0, 0, 0))
    h.send(h.gcs.command_long_encode(1, 1, 400, 0, 1, nan, 0, 0, 0, 0, 0))
    h.send(h.gcs.set_position_target_local_ned_encode(0, 1, 1, 1, 3576, nan, nan, 0, 0, 0, 0,
                                                      0, 0, 0, 0, 0))
    h.send(h.gcs.mission_count_encode(1, 1, 65535, 0))
    h.send(h.gcs.param_request_read_encode(1, 1, b"\xff\xfe", 30000))
    h.send(h.gcs.request_data_stream_encode(1, 1, 200, 65535, 7))
    h.run(5.0)
    assert len(h.msgs("COMMAND_ACK")) == 3
    assert h.ap.mode.name == "GUIDED"


@settings(max_examples=200, deadline=None)
@given(st.binary(max_size=400))
def test_codec_never_raises(data: bytes) -> None:
    codec = MavCodec()
    codec.decode(data)
    for i in range(0, len(data), 7):
        codec.decode(data[i:i + 7])


def test_codec_parses_byte_by_byte_and_whole() -> None:
    sender = mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
    frames = b"".join(sender.heartbeat_encode(6, 8, 0, 0, 4).pack(sender) for _ in range(3))
    whole = MavCodec().decode(frames)
    codec = MavCodec()
    single = [m for b in frames for m in codec.decode(bytes([b]))]
    assert [m.get_type() for m in whole] == ["HEARTBEAT"] * 3
    assert [m.get_type() for m in single] == ["HEARTBEAT"] * 3

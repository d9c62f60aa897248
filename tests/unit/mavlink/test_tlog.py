"""The .tlog writer, read back by pymavlink's own tlog reader."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from papf_companion.mavlink import messages
from papf_companion.mavlink.codec import MavCodec
from papf_companion.mavlink.tlog import TlogWriter

T0_S = 1_700_000_000.123456


def _read_back(path: Path) -> list[tuple[str, float, int]]:
    log = mavutil.mavlink_connection(str(path))
    out = []
    while (msg := log.recv_msg()) is not None:
        out.append((msg.get_type(), msg._timestamp, msg.get_srcComponent()))
    log.close()
    return out


def test_pymavlink_reads_back_messages_and_stamps(tmp_path: Path) -> None:
    codec = MavCodec()
    vehicle = mavlink.MAVLink(None, 1, 1)
    frames = [
        (codec.encode(messages.companion_heartbeat()), T0_S),
        (mavlink.MAVLink_statustext_message(6, b"ArduPilot Ready").pack(vehicle), T0_S + 0.5),
        (codec.encode(messages.set_mode(1, 1, 15)), T0_S + 1.25),
    ]
    path = tmp_path / "logs" / "run.tlog"
    with TlogWriter(path) as tlog:
        for raw, stamp in frames:
            tlog.write(raw, stamp)
        assert tlog.records == 3
    assert tlog.closed
    got = _read_back(path)
    assert [(kind, comp) for kind, _, comp in got] == [("HEARTBEAT", 191), ("STATUSTEXT", 1),
                                                       ("COMMAND_LONG", 191)]
    for (_, stamp, _), (_, expected) in zip(got, frames, strict=True):
        assert stamp == pytest.approx(expected, abs=1e-6)


def test_decoded_messages_log_their_raw_frames(tmp_path: Path) -> None:
    data = mavlink.MAVLink_heartbeat_message(11, 3, 129, 15, 4, 3).pack(mavlink.MAVLink(None))
    (msg,) = MavCodec().feed(data)
    path = tmp_path / "rx.tlog"
    with TlogWriter(path) as tlog:
        tlog.write(msg.get_msgbuf(), T0_S)
    assert path.read_bytes() == round(T0_S * 1e6).to_bytes(8, "big") + data


def test_append_keeps_earlier_records(tmp_path: Path) -> None:
    raw = MavCodec().encode(messages.companion_heartbeat())
    path = tmp_path / "a.tlog"
    with TlogWriter(path) as tlog:
        tlog.write(raw, T0_S)
    with TlogWriter(path, append=True) as tlog:
        tlog.write(raw, T0_S + 1.0)
        tlog.flush()
        assert len(_read_back(path)) == 2
    with TlogWriter(path) as tlog:
        tlog.write(raw, T0_S + 2.0)
    assert len(_read_back(path)) == 1


def test_bad_stamps_are_refused(tmp_path: Path) -> None:
    with TlogWriter(tmp_path / "x.tlog") as tlog:
        for bad in (math.nan, -1.0, math.inf):
            with pytest.raises(ValueError, match="wall_time_s"):
                tlog.write(b"\xfd", bad)
        assert tlog.records == 0

"""Damaged and odd tlogs written in the test, each read by the reader and by pymavlink."""

from __future__ import annotations

import itertools
import random
import struct
import time
from collections import Counter
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from pymavlink.dialects.v20 import ardupilotmega as mavlink
from unit.analysis.logbuild import (
    T0_US,
    attitude,
    heartbeat,
    packer,
    pymavlink_read,
    record,
    records,
    simple_log,
    v2_frame,
)

from papf_companion.analysis.errors import LogError
from papf_companion.analysis.summary import WANTED_TYPES, analyze
from papf_companion.analysis.tlog import read_tlog, scan_tlog_bytes
from papf_companion.analysis.tlog_scan import BAD_PREFIX


def _write(tmp_path: Path, data: bytes, name: str = "x.tlog") -> Path:
    path = tmp_path / name
    path.write_bytes(data)
    return path


def _same_as_pymavlink(path: Path) -> None:
    ref = pymavlink_read(path)
    scan = read_tlog(path, ("HEARTBEAT", "ATTITUDE", "GLOBAL_POSITION_INT"))
    assert scan.counts == dict(ref.counts)
    mine = Counter(scan.bad_reasons)
    if scan.bad_data.get(BAD_PREFIX):
        mine["Bad prefix"] = scan.bad_data[BAD_PREFIX]
    assert mine == ref.bad_reasons
    for kind in ("HEARTBEAT", "ATTITUDE", "GLOBAL_POSITION_INT"):
        assert [(m._timestamp, m.to_dict()) for m in scan.of(kind)] == \
            [(m._timestamp, m.to_dict()) for m in ref.of(kind)]


def test_clean_log_counts(tmp_path: Path) -> None:
    path = _write(tmp_path, simple_log(seconds=4, rate_hz=5))
    scan = read_tlog(path)
    assert scan.counts == {"HEARTBEAT": 4, "ATTITUDE": 20, "GLOBAL_POSITION_INT": 20}
    assert scan.bad_data == {} and scan.truncated_tail_bytes == 0
    _same_as_pymavlink(path)


def test_empty_file_is_a_clear_error(tmp_path: Path) -> None:
    path = _write(tmp_path, b"")
    with pytest.raises(LogError, match="empty"):
        read_tlog(path)


def test_missing_file_is_a_clear_error(tmp_path: Path) -> None:
    with pytest.raises(LogError, match="no such file"):
        read_tlog(tmp_path / "nope.tlog")


@pytest.mark.parametrize("size", [5, 64, 20_000])
def test_random_bytes_are_not_a_tlog(tmp_path: Path, size: int) -> None:
    data = random.Random(size).randbytes(size)
    with pytest.raises(LogError, match="not a MAVLink telemetry log"):
        read_tlog(_write(tmp_path, data))


def test_dataflash_log_is_named(tmp_path: Path) -> None:
    data = b"\xa3\x95\x80\x80" + random.Random(1).randbytes(4000)
    with pytest.raises(LogError, match="DataFlash"):
        read_tlog(_write(tmp_path, data, "00000001.BIN"))


def test_text_file_is_not_a_tlog(tmp_path: Path) -> None:
    data = ("lat,lon\n" + "50.1,-1.2\n" * 500).encode()
    with pytest.raises(LogError, match="not a MAVLink"):
        read_tlog(_write(tmp_path, data, "track.csv"))


@pytest.mark.parametrize("cut", [1, 7, 8, 9, 20])
def test_truncated_last_record(tmp_path: Path, cut: int) -> None:
    whole = simple_log(seconds=3, rate_hz=5)
    path = _write(tmp_path, whole[:-cut])
    scan = read_tlog(path)
    assert scan.counts["GLOBAL_POSITION_INT"] == 14  # the last one is lost
    assert scan.truncated_tail_bytes > 0
    _same_as_pymavlink(path)


@pytest.mark.parametrize("junk", [b"\x00" * 3, b"hello world", b"\x01\xfd\x02", b"\xfe\x05\x00"])
def test_junk_betweenrecords(tmp_path: Path, junk: bytes) -> None:
    recs = records(simple_log(seconds=3, rate_hz=5))
    data = b"".join(recs[:10]) + junk + b"".join(recs[10:])
    path = _write(tmp_path, data)
    scan = read_tlog(path, ("GLOBAL_POSITION_INT",))
    assert scan.bad_data  # the junk is reported
    # Reading picks up again after the damage (pymavlink, and so this reader, can lose a few
    # records while its buffer holds a stray magic byte): the last position is there.
    assert scan.of("GLOBAL_POSITION_INT")[-1].time_boot_ms == 3800
    assert scan.message_total >= len(recs) // 2
    _same_as_pymavlink(path)


def test_junk_before_the_first_record(tmp_path: Path) -> None:
    recs = records(simple_log(seconds=3, rate_hz=5))
    # Console text logged one byte per record, as ArduPilot's autotest tlog starts.
    text = b"".join(struct.pack(">Q", T0_US) + bytes([c]) for c in b"Init ArduRover\n")
    path = _write(tmp_path, text + b"".join(recs))
    scan = read_tlog(path)
    assert scan.junk_bytes > 0
    assert scan.message_total >= len(recs) - 1
    _same_as_pymavlink(path)


@pytest.mark.parametrize("junk", [bytes(100), bytes(5000), random.Random(5).randbytes(3000)])
def test_long_junk_is_slid_over_as_pymavlink_does(tmp_path: Path, junk: bytes) -> None:
    # Longer than the windows tried one by one: the block search must find the same stamp.
    recs = records(simple_log(seconds=3, rate_hz=5))
    path = _write(tmp_path, b"".join(recs[:10]) + junk + b"".join(recs[10:]))
    scan = read_tlog(path, ("GLOBAL_POSITION_INT",))
    assert scan.of("GLOBAL_POSITION_INT")[-1].time_boot_ms == 3800
    _same_as_pymavlink(path)


@pytest.mark.parametrize("pad", [3000, 4_000_000])
def test_every_byte_of_padding_is_counted(pad: int) -> None:
    # A log with zeros appended (a recorder that preallocated its file): after the last
    # record, 8 bytes are read as a stamp, junk follows, then the stamp search runs to the end.
    data = simple_log(seconds=3, rate_hz=5) + bytes(pad)
    start = time.process_time()  # this process's CPU: other work on the cores does not count
    scan = scan_tlog_bytes(data)
    elapsed = time.process_time() - start
    assert scan.message_total == 15 + 15 + 3
    assert scan.junk_bytes > 0 and scan.timestamp_rescans == 1
    assert 8 + scan.junk_bytes + scan.timestamp_scan_bytes == pad
    assert elapsed < 0.5  # CPU s: megabytes of junk are not a Python loop per byte


def test_padding_reaches_the_summary() -> None:
    data = simple_log(seconds=3, rate_hz=5) + bytes(3000)
    s = analyze(scan_tlog_bytes(data, WANTED_TYPES), file_name="padded.tlog").summary
    assert s["bad_data"]["skipped_bytes"] == 3000 - 8
    [rescan] = [p for p in s["problems"] if p["kind"] == "timestamp_rescans"]
    assert f"{s['bad_data']['timestamp_scan_bytes']} bytes" in rescan["detail"]


def test_bad_crc_is_skipped_and_named(tmp_path: Path) -> None:
    recs = records(simple_log(seconds=3, rate_hz=5))
    broken = bytearray(recs[5])
    broken[8 + 12] ^= 0xFF  # a payload byte of a MAVLink 2 frame
    path = _write(tmp_path, b"".join(recs[:5]) + bytes(broken) + b"".join(recs[6:]))
    scan = read_tlog(path)
    assert scan.bad_data == {"bad_crc": 1}
    assert scan.message_total == len(recs) - 1
    kind = mavlink.mavlink_map[broken[8 + 7]].msgname
    assert kind in ("HEARTBEAT", "ATTITUDE", "GLOBAL_POSITION_INT")
    assert sum(scan.bad_crc_by_id.values()) == 1
    _same_as_pymavlink(path)


def test_unknown_message_id_is_counted(tmp_path: Path) -> None:
    recs = records(simple_log(seconds=2, rate_hz=5))
    odd = record(v2_frame(0xABCDE, b"\x01\x02\x03\x04"), T0_US + 5000)
    path = _write(tmp_path, b"".join(recs[:3]) + odd + b"".join(recs[3:]))
    scan = read_tlog(path)
    assert scan.counts["UNKNOWN_703710"] == 1
    assert scan.message_total == len(recs) + 1
    _same_as_pymavlink(path)


def test_unknown_incompat_flags(tmp_path: Path) -> None:
    recs = records(simple_log(seconds=2, rate_hz=5))
    odd = record(v2_frame(0, b"\x00" * 9, flags=0x02), T0_US + 5000)
    path = _write(tmp_path, b"".join(recs[:3]) + odd + b"".join(recs[3:]))
    scan = read_tlog(path)
    assert scan.bad_data == {"bad_incompat_flags": 1}
    _same_as_pymavlink(path)


def test_mavlink1_frames_and_a_short_one_after_mavlink2(tmp_path: Path) -> None:
    mav = packer()
    short = mavlink.MAVLink_param_request_list_message(1, 1).pack(mav, force_mavlink1=True)
    assert len(short) < 12  # shorter than the read pymavlink makes after a MAVLink 2 frame
    data = b"".join([
        record(heartbeat(mav), T0_US),
        record(bytes(short), T0_US + 1000),
        record(heartbeat(mav, v1=True), T0_US + 2000),
        record(attitude(mav, 3000, 0.1), T0_US + 3000),
        record(heartbeat(mav), T0_US + 4000),
    ])
    path = _write(tmp_path, data)
    scan = read_tlog(path, ("HEARTBEAT",))
    # pymavlink reads 12 bytes for the 10-byte frame and is out of step for a record; so is
    # this reader, and both read the last heartbeat again.
    assert scan.of("HEARTBEAT")[-1]._timestamp == pytest.approx((T0_US + 4000) * 1e-6)
    _same_as_pymavlink(path)


def test_signed_frames_are_read(tmp_path: Path) -> None:
    mav = packer()
    mav.signing.secret_key = bytes(range(32))
    mav.signing.link_id = 1
    mav.signing.sign_outgoing = True
    mav.signing.timestamp = 1
    data = b"".join(record(heartbeat(mav), T0_US + i * 1000) for i in range(5))
    path = _write(tmp_path, data)
    scan = read_tlog(path, ("HEARTBEAT",))
    assert scan.signed_frames == 5 and scan.counts == {"HEARTBEAT": 5}
    _same_as_pymavlink(path)


def test_a_log_without_position_is_analysed(tmp_path: Path) -> None:
    path = _write(tmp_path, simple_log(seconds=5, rate_hz=5, with_position=False))
    result = analyze(read_tlog(path, WANTED_TYPES), file_name=path.name)
    kinds = {p["kind"] for p in result.summary["problems"]}
    assert {"no_position", "no_gps"} <= kinds
    assert result.summary["travel"]["distance_m"] is None
    assert [m["mode"] for m in result.summary["modes"]] == ["GUIDED"]
    assert result.summary["vehicle"]["type"] == "SURFACE_BOAT"


def test_progress_is_reported_to_the_end() -> None:
    calls: list[tuple[int, int]] = []
    data = simple_log(seconds=100, rate_hz=100)
    scan_tlog_bytes(data, (), lambda done, total: calls.append((done, total)))
    assert calls[-1] == (len(data), len(data))
    assert len(calls) >= 2 and all(a <= b for (a, _), (b, _) in itertools.pairwise(calls))


@st.composite
def damaged_logs(draw: st.DrawFn) -> bytes:
    """A clean log with junk, flipped bytes and a cut end where hypothesis chooses."""
    recs = records(simple_log(seconds=2, rate_hz=5))
    out = bytearray()
    for rec in recs:
        if draw(st.integers(0, 9)) == 0:
            out += draw(st.binary(min_size=1, max_size=12))
        rec = bytearray(rec)
        if draw(st.integers(0, 14)) == 0:
            i = draw(st.integers(0, len(rec) - 1))
            rec[i] ^= draw(st.integers(1, 255))
        out += rec
    cut = draw(st.integers(0, 30))
    return bytes(out[: len(out) - cut] if cut else out)


@settings(max_examples=40, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=damaged_logs())
def test_damage_is_read_as_pymavlink_reads_it(tmp_path: Path, data: bytes) -> None:
    path = _write(tmp_path, data)
    try:
        ref = pymavlink_read(path)
    except AttributeError:
        # pymavlink's indexer itself fails on a few of these (a record of a new type cut
        # short); there is no reference to compare with, and the reader must still not fail.
        scan_tlog_bytes(data)
        return
    scan = scan_tlog_bytes(data, ("HEARTBEAT", "ATTITUDE", "GLOBAL_POSITION_INT"))
    assert scan.counts == dict(ref.counts)
    mine = Counter(scan.bad_reasons)
    if scan.bad_data.get(BAD_PREFIX):
        mine["Bad prefix"] = scan.bad_data[BAD_PREFIX]
    assert mine == ref.bad_reasons
    for kind in ("HEARTBEAT", "GLOBAL_POSITION_INT"):
        assert [m.to_dict() for m in scan.of(kind)] == [m.to_dict() for m in ref.of(kind)]


@settings(max_examples=60, deadline=None, derandomize=True)
@given(data=damaged_logs())
def test_damaged_logs_are_analysed_without_failing(data: bytes) -> None:
    scan = scan_tlog_bytes(data, WANTED_TYPES)
    result = analyze(scan, file_name="damaged.tlog")
    assert result.summary["log"]["messages"] == scan.message_total
    assert result.summary["travel"]["positions"] <= len(scan.of("GLOBAL_POSITION_INT"))

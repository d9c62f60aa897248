"""A lean .tlog reader: frames are counted and CRC-checked, only wanted types are decoded.

A tlog is [8-byte big-endian Unix microseconds][one MAVLink 1 (0xFE) or 2 (0xFD) frame],
repeated. pymavlink's `mavutil.mavlink_connection(path)` decodes every frame into an object;
most analyses need a handful of types, so decoding the rest is the cost. This reader walks the
bytes itself, checks each frame's CRC with the dialect's crc_extra (the C CRC pymavlink uses),
counts it by type, and hands only the wanted ids to the dialect's own `MAVLink.decode`, so the
decoded values are pymavlink's.

Damaged logs are read the way pymavlink reads them, byte for byte, so the counts agree with it
exactly: junk bytes become one "Bad prefix" record per run, a frame with a bad CRC is skipped
whole, the eight bytes after damage are still taken as a timestamp (with pymavlink's forward
scan for a plausible one), and a record cut off at the end of the file is dropped. The reader is
pure: bytes in, counts and messages out; progress is reported through a callback.
"""

from __future__ import annotations

import mmap
import os
import stat
import struct
from collections.abc import Callable, Collection
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from papf_companion.analysis.decode import decode_frame
from papf_companion.analysis.errors import LogError

MAGIC_V1 = 0xFE
MAGIC_V2 = 0xFD
HEADER_V1_BYTES = 6
HEADER_V2_BYTES = 10
CRC_BYTES = 2
SIGNATURE_BYTES = 13
IFLAG_SIGNED = 0x01
TIMESTAMP_BYTES = 8
PLAUSIBLE_STEP_S = 3 * 24 * 60 * 60
"""After damage a timestamp further than this from the last good one is not trusted (as
pymavlink's `scan_timestamp`: slide forward a byte at a time until one is)."""
SCALAR_WINDOWS = 64
"""Stamps tried one by one after damage before switching to blocks (most junk is short)."""
BLOCK_MIN_BYTES = 4096
BLOCK_MAX_BYTES = 1 << 20
MIN_DECODED_SHARE = 0.01
"""A file where under 1 % of the bytes decode as good MAVLink frames is not a tlog, unless a
vehicle's heartbeat is among them."""
PROGRESS_EVERY_FRAMES = 8192

BAD_PREFIX = "bad_prefix"
BAD_CRC = "bad_crc"
BAD_INCOMPAT_FLAGS = "bad_incompat_flags"
UNDECODABLE = "undecodable"

ProgressCallback = Callable[[int, int], None]
"""Called as (bytes_done, bytes_total) every few thousand frames."""

_TS = struct.Struct(">Q")
_MAP: dict[int, Any] = mavlink.mavlink_map
_NAME_TO_ID: dict[str, int] = {cls.msgname: mid for mid, cls in _MAP.items()}
_CRC_EXTRA: dict[int, bytes] = {mid: bytes((cls.crc_extra,)) for mid, cls in _MAP.items()}
_INSTANCE_IDS = frozenset(mid for mid, cls in _MAP.items() if cls.instance_field is not None)
_mcrf4xx = getattr(mavlink, "mcrf4xx", None)


def _crc_fallback(buf: bytes, crc: int) -> int:
    acc = mavlink.x25crc()
    acc.crc = crc
    acc.accumulate(bytes(buf))
    return int(acc.crc)


_crc: Callable[[bytes, int], int] = _mcrf4xx if _mcrf4xx is not None else _crc_fallback


def message_id(type_name: str) -> int | None:
    """The dialect's id for a message type name (None if the dialect has no such type)."""
    return _NAME_TO_ID.get(type_name)


def type_name(msg_id: int) -> str:
    """The type name pymavlink gives a message id ("UNKNOWN_<id>" outside the dialect)."""
    cls = _MAP.get(msg_id)
    return str(cls.msgname) if cls is not None else f"UNKNOWN_{msg_id}"


@dataclass
class TlogScan:
    """What a pass over a tlog found: counts of everything, decoded messages of wanted types."""

    size_bytes: int
    counts_by_id: dict[int, int] = field(default_factory=dict)
    """Good frames by message id; unknown ids are counted without a CRC check (as pymavlink)."""
    bad_data: dict[str, int] = field(default_factory=dict)
    """Unusable records by reason: bad_prefix, bad_crc, bad_incompat_flags, undecodable."""
    bad_crc_by_id: dict[int, int] = field(default_factory=dict)
    bad_reasons: dict[str, int] = field(default_factory=dict)
    """pymavlink's own reason text for every unusable record but junk (bad_prefix)."""
    junk_bytes: int = 0
    truncated_tail_bytes: int = 0
    timestamp_rescans: int = 0
    """Times the timestamp after damage was implausible and the reader slid forward."""
    timestamp_scan_bytes: int = 0
    """Bytes slid over by those scans: read as nothing, not even as junk (as pymavlink)."""
    frames_v1: int = 0
    frames_v2: int = 0
    signed_frames: int = 0
    good_bytes: int = 0
    first_tlog_s: float | None = None
    last_tlog_s: float | None = None
    messages: dict[str, list[Any]] = field(default_factory=dict)
    """Wanted types in log order: pymavlink message objects, `_timestamp` = tlog seconds and
    `_index` = position among all good messages."""

    @property
    def counts(self) -> dict[str, int]:
        """Good frames by type name, as pymavlink names them (BAD_DATA not included)."""
        return {type_name(mid): n for mid, n in self.counts_by_id.items()}

    @property
    def message_total(self) -> int:
        return sum(self.counts_by_id.values())

    def of(self, type_name_: str) -> list[Any]:
        """Decoded messages of one wanted type (empty when none or not wanted)."""
        return self.messages.get(type_name_, [])


class _Reader:
    """The scan state: file position, pymavlink's parse buffer and its expected length."""

    def __init__(
        self, data: Any, wanted: Collection[str], on_progress: ProgressCallback | None
    ) -> None:
        self.data = data
        self.n = len(data)
        self.scan = TlogScan(size_bytes=self.n)
        self.wanted = {mid: name for name in wanted if (mid := _NAME_TO_ID.get(name)) is not None}
        for name in wanted:
            self.scan.messages[name] = []
        self.on_progress = on_progress
        self.decoder = mavlink.MAVLink(None)
        self.decoder.robust_parsing = True
        self.pos = 0
        self.buf = bytearray()
        self.expected = HEADER_V1_BYTES + CRC_BYTES
        self.ts: float | None = None
        self.last_good_ts: float | None = None
        self.last_bad = False
        self.last_id: int | None = None
        self.index = 0

    # --- records ----------------------------------------------------------------------------
    def _bad(self, reason: str, text: str = "") -> None:
        bad = self.scan.bad_data
        bad[reason] = bad.get(reason, 0) + 1
        if text:
            self.scan.bad_reasons[text] = self.scan.bad_reasons.get(text, 0) + 1
        self.last_bad = True
        self.last_id = None

    def _good(self, msg_id: int, length: int) -> None:
        counts = self.scan.counts_by_id
        counts[msg_id] = counts.get(msg_id, 0) + 1
        self.scan.good_bytes += length + TIMESTAMP_BYTES
        self.last_bad = False
        self.last_good_ts = self.ts
        self.last_id = msg_id
        if self.scan.first_tlog_s is None:
            self.scan.first_tlog_s = self.ts
        self.scan.last_tlog_s = self.ts
        self.index += 1

    def frame(self, frame: bytes) -> None:
        """One complete frame (as pymavlink's `decode` sees it)."""
        length = len(frame)
        if frame[0] == MAGIC_V1:
            msg_id = frame[5]
            sig = 0
            self.scan.frames_v1 += 1
        else:
            msg_id = frame[7] | (frame[8] << 8) | (frame[9] << 16)
            sig = SIGNATURE_BYTES if frame[2] & IFLAG_SIGNED else 0
            self.scan.frames_v2 += 1
            if sig:
                self.scan.signed_frames += 1
        extra = _CRC_EXTRA.get(msg_id)
        if extra is None:  # outside the dialect: pymavlink keeps it as UNKNOWN_<id>, no CRC
            self._good(msg_id, length)
            return
        end = length - CRC_BYTES - sig
        crc = _crc(extra, _crc(frame[1:end], 0xFFFF))
        got = frame[end] | (frame[end + 1] << 8)
        if got != crc:
            by_id = self.scan.bad_crc_by_id
            by_id[msg_id] = by_id.get(msg_id, 0) + 1
            self._bad(BAD_CRC, f"invalid MAVLink CRC in msgID {msg_id} 0x{got:04x} "
                               f"should be 0x{crc:04x}")
            return
        name = self.wanted.get(msg_id)
        if name is not None:
            try:
                msg = decode_frame(frame, msg_id, self.decoder)
            except mavlink.MAVError as exc:
                self._bad(UNDECODABLE, str(exc.message))
                return
            msg._timestamp = self.ts
            msg._index = self.index
            self.scan.messages[name].append(msg)
        self._good(msg_id, length)

    # --- pymavlink's parse of its buffer, for the cases after damage ------------------------
    def parse_buffer(self) -> bool:
        """One step of pymavlink's `__parse_char_legacy`; True when it produced a record."""
        buf = self.buf
        if buf and buf[0] != MAGIC_V1 and buf[0] != MAGIC_V2:
            i = 1
            while i < len(buf) and buf[i] != MAGIC_V1 and buf[i] != MAGIC_V2:
                i += 1
            del buf[:i]
            self.scan.junk_bytes += i
            self.expected = HEADER_V1_BYTES + CRC_BYTES
            self._bad(BAD_PREFIX)
            return True
        header = HEADER_V2_BYTES if buf and buf[0] == MAGIC_V2 else HEADER_V1_BYTES
        if len(buf) >= 3:
            magic, payload, flags = buf[0], buf[1], buf[2]
            self.expected = payload + header + CRC_BYTES
            if magic == MAGIC_V2 and flags & IFLAG_SIGNED:
                self.expected += SIGNATURE_BYTES
        if self.expected >= header + CRC_BYTES and len(buf) >= self.expected:
            frame = bytes(buf[: self.expected])
            del buf[: self.expected]
            self.expected = header + CRC_BYTES
            if frame[0] == MAGIC_V2 and frame[2] & ~IFLAG_SIGNED:
                self._bad(BAD_INCOMPAT_FLAGS, f"invalid incompat_flags 0x{frame[2]:x} "
                                              f"0x{frame[0]:x} {self.expected}")
            else:
                self.frame(frame)
            return True
        return False

    def timestamp(self) -> None:
        """pymavlink's `pre_message`: the next eight bytes are the record's timestamp."""
        data, pos = self.data, self.pos
        if pos + TIMESTAMP_BYTES > self.n:
            self.pos = self.n  # a short read consumes what is left
            return
        t = _TS.unpack_from(data, pos)[0] * 1e-6
        last = self.last_good_ts
        if self.last_bad and last is not None and abs(t - last) > PLAUSIBLE_STEP_S:
            # pymavlink slides its 8-byte window forward a byte at a time until the stamp is
            # plausible (or the file ends); the bytes slid over are read as nothing at all.
            self.scan.timestamp_rescans += 1
            found = next_plausible_stamp(data, pos + 1, last)
            if found is None:
                self.scan.timestamp_scan_bytes += self.n - pos
                self.pos = self.n
                self.ts = _TS.unpack_from(data, self.n - TIMESTAMP_BYTES)[0] * 1e-6
                return
            self.scan.timestamp_scan_bytes += found - pos
            pos = found
            t = _TS.unpack_from(data, pos)[0] * 1e-6
        self.pos = pos + TIMESTAMP_BYTES
        self.ts = t

    def step(self) -> bool:
        """One record, as one pymavlink `recv_msg`; False at the end of the file."""
        self.timestamp()
        data, n, pos = self.data, self.n, self.pos
        # Fast path: an empty parse buffer and a whole frame at least as long as the read
        # pymavlink makes first; then its reads take exactly this frame.
        if not self.buf and pos + 3 <= n:
            magic = data[pos]
            if magic == MAGIC_V2:
                flags = data[pos + 2]
                length = data[pos + 1] + HEADER_V2_BYTES + CRC_BYTES
                if flags & IFLAG_SIGNED:
                    length += SIGNATURE_BYTES
                if length >= self.expected and pos + length <= n:
                    self.pos = pos + length
                    self.expected = HEADER_V2_BYTES + CRC_BYTES
                    if flags & ~IFLAG_SIGNED:
                        self._bad(BAD_INCOMPAT_FLAGS, f"invalid incompat_flags 0x{flags:x} "
                                                      f"0x{magic:x} {self.expected}")
                    else:
                        self.frame(data[pos : pos + length])
                    return True
            elif magic == MAGIC_V1:
                length = data[pos + 1] + HEADER_V1_BYTES + CRC_BYTES
                if length >= self.expected and pos + length <= n:
                    self.pos = pos + length
                    self.expected = HEADER_V1_BYTES + CRC_BYTES
                    self.frame(data[pos : pos + length])
                    return True
        return self._slow_record()

    def run(self) -> TlogScan:
        step, on_progress, n = self.step, self.on_progress, self.n
        records, report_at = 0, PROGRESS_EVERY_FRAMES
        while True:
            if not self.buf and not self.last_bad and self.scan.first_tlog_s is not None:
                records += self.good_run(PROGRESS_EVERY_FRAMES)
            if not step():
                break
            records += 1
            if on_progress is not None and records >= report_at:
                on_progress(self.pos, n)
                report_at = records + PROGRESS_EVERY_FRAMES
        if on_progress is not None:
            on_progress(n, n)
        self.scan.truncated_tail_bytes = len(self.buf)
        return self.scan

    def good_run(self, most: int) -> int:
        """Up to `most` whole, good records in a row, read as `step` reads them, in one tight
        loop; it stops before the first record that is anything else (damage, a bad CRC, a
        cut-off frame, a frame shorter than pymavlink's first read), which `step` then reads.
        Returns the number of records read. Needs an empty parse buffer after a good record.
        """
        data, n, scan = self.data, self.n, self.scan
        counts, messages, wanted = scan.counts_by_id, scan.messages, self.wanted
        crc_extra, crc, stamp = _CRC_EXTRA, _crc, _TS.unpack_from
        decoder = self.decoder
        pos, expected, index, last_id = self.pos, self.expected, self.index, self.last_id
        start_index, last_pos, good_bytes, v1, v2, signed = index, -1, 0, 0, 0, 0
        stop = index + most
        while index < stop:
            p = pos + TIMESTAMP_BYTES
            if p + 3 > n:
                break
            magic = data[p]
            if magic == MAGIC_V2:
                flags = data[p + 2]
                if flags & ~IFLAG_SIGNED:
                    break
                sig = SIGNATURE_BYTES if flags else 0
                length = data[p + 1] + HEADER_V2_BYTES + CRC_BYTES + sig
                if length < expected or p + length > n:
                    break
                msg_id = data[p + 7] | (data[p + 8] << 8) | (data[p + 9] << 16)
            elif magic == MAGIC_V1:
                sig = 0
                length = data[p + 1] + HEADER_V1_BYTES + CRC_BYTES
                if length < expected or p + length > n:
                    break
                msg_id = data[p + 5]
            else:
                break
            extra = crc_extra.get(msg_id)
            if extra is not None:
                end = p + length - CRC_BYTES - sig
                if crc(extra, crc(data[p + 1 : end], 0xFFFF)) != data[end] | (data[end + 1] << 8):
                    break
                name = wanted.get(msg_id)
                if name is not None:
                    try:
                        msg = decode_frame(data[p : p + length], msg_id, decoder)
                    except mavlink.MAVError:
                        break
                    msg._timestamp = stamp(data, pos)[0] * 1e-6
                    msg._index = index
                    messages[name].append(msg)
            if magic == MAGIC_V2:
                v2 += 1
                signed += sig != 0
                expected = HEADER_V2_BYTES + CRC_BYTES
            else:
                v1 += 1
                expected = HEADER_V1_BYTES + CRC_BYTES
            counts[msg_id] = counts.get(msg_id, 0) + 1
            good_bytes += length + TIMESTAMP_BYTES
            last_pos, last_id = pos, msg_id
            index += 1
            pos = p + length
        if last_pos >= 0:
            self.ts = self.last_good_ts = scan.last_tlog_s = stamp(data, last_pos)[0] * 1e-6
            self.pos, self.expected, self.index, self.last_id = pos, expected, index, last_id
            scan.good_bytes += good_bytes
            scan.frames_v1 += v1
            scan.frames_v2 += v2
            scan.signed_frames += signed
        return index - start_index

    def take_parser_state(self, other: _Reader) -> None:
        """Start where another reader's parser left off (buffer, lengths, last timestamps)."""
        self.buf = bytearray(other.buf)
        self.expected = other.expected
        self.ts, self.last_good_ts, self.last_bad = other.ts, other.last_good_ts, other.last_bad

    def _slow_record(self) -> bool:
        """pymavlink's `recv_msg` read loop; False at the end of the file."""
        while True:
            need = self.expected - len(self.buf)
            if need <= 0:
                need = 1
            chunk = self.data[self.pos : self.pos + need]
            self.pos += len(chunk)
            self.buf += chunk
            if self.parse_buffer():
                return True
            if not chunk:
                return False


def next_plausible_stamp(data: Any, first: int, last_s: float) -> int | None:
    """The first offset >= `first` whose 8 bytes are a stamp within 3 days of `last_s`.

    Exactly pymavlink's test (`abs(t - last) > 3 days` on the stamp in seconds); a few windows
    are tried one by one, then whole blocks at once with numpy, so that megabytes of junk
    (a log padded with zeros) take milliseconds rather than a Python loop per byte.
    """
    n = len(data)
    end = n - TIMESTAMP_BYTES + 1  # one past the last window start
    s = first
    for s in range(first, min(first + SCALAR_WINDOWS, end)):
        if abs(_TS.unpack_from(data, s)[0] * 1e-6 - last_s) <= PLAUSIBLE_STEP_S:
            return s
    if s + 1 >= end:
        return None
    import numpy as np  # only a badly damaged log gets here

    start, block = s + 1, BLOCK_MIN_BYTES
    while start < end:
        stop = min(start + block, end)
        buf = data[start : stop + TIMESTAMP_BYTES - 1]
        best: int | None = None
        for align in range(TIMESTAMP_BYTES):  # the stamps at start + align + 8 j, j = 0, 1, ...
            count = (len(buf) - align) // TIMESTAMP_BYTES
            if count <= 0:
                continue
            stamp = np.frombuffer(buf, dtype=">u8", count=count, offset=align)
            hits = np.flatnonzero(np.abs(stamp.astype(np.float64) * 1e-6 - last_s)
                                  <= PLAUSIBLE_STEP_S)
            if hits.size:
                at = align + TIMESTAMP_BYTES * int(hits[0])
                best = at if best is None else min(best, at)
        if best is not None:
            return start + best
        start, block = stop, min(block * 4, BLOCK_MAX_BYTES)
    return None


def _opening_index_state(data: Any) -> _Reader:
    """The parser state pymavlink is left in when it opens a tlog, before the first read.

    `mavlink_connection(path)` opens a tlog as `mavmmaplog`, which indexes the file first: it
    walks the records assuming no damage and parses the first record of each known type it
    meets through the same parser, then rewinds the file but not the parser. What that leaves
    (a partial buffer, the last good timestamp) decides how the first damaged stretch is read,
    e.g. whether junk before the first frame is skipped by the timestamp scan. Reproduced here
    so that junk is read the same way.
    """
    walker = _Reader(data, (), None)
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
            if msg_id not in _MAP:
                ofs += length
                continue
            seen.add(msg_id)
            walker.pos = ofs
            walker.last_id = None
            walker.step()
            if walker.last_id in _INSTANCE_IDS:
                instanced.add(msg_id)
        if msg_id in instanced and ofs + payload_at + payload > n:
            break
        ofs += length
    return walker


def scan_tlog_bytes(
    data: Any, wanted: Collection[str] = (), on_progress: ProgressCallback | None = None
) -> TlogScan:
    """Scan tlog bytes (bytes or an mmap): counts of every type, decoded `wanted` types."""
    reader = _Reader(data, wanted, on_progress)
    if len(data):
        reader.take_parser_state(_opening_index_state(data))
    return reader.run()


def has_vehicle(scan: TlogScan) -> bool:
    """A heartbeat from a vehicle decodes (of any heartbeat, when heartbeats were not decoded)."""
    heartbeats = scan.of("HEARTBEAT")
    if heartbeats:
        from papf_companion.analysis.vehicle import identify_vehicle

        return identify_vehicle(heartbeats) is not None
    return scan.counts_by_id.get(mavlink.MAVLINK_MSG_ID_HEARTBEAT, 0) > 0


def decoded_share(scan: TlogScan) -> float:
    """The share of the file's bytes in good frames (and their stamps)."""
    return scan.good_bytes / scan.size_bytes if scan.size_bytes else 0.0


def is_tlog(scan: TlogScan) -> bool:
    """Frames with known ids decode, and either a vehicle speaks in them or they are >= 1 %.

    A badly damaged log (5 % of its bytes flipped) can keep well under 1 % of them in good
    frames and still hold hundreds of the vehicle's messages: those are analysed. Random bytes,
    a DataFlash log or a CSV decode no vehicle heartbeat, and next to nothing else.
    """
    known = sum(n for mid, n in scan.counts_by_id.items() if mid in _MAP)
    if known == 0:
        return False
    return decoded_share(scan) >= MIN_DECODED_SHARE or has_vehicle(scan)


def _not_tlog_message(path: str, head: bytes, scan: TlogScan) -> str:
    if head[:2] == b"\xa3\x95":
        return (f"{path}: looks like an ArduPilot DataFlash .bin log, not a tlog (give the "
                f"telemetry log a ground station recorded, e.g. MAVProxy's or QGC's .tlog)")
    if scan.message_total:
        return (f"{path}: not a MAVLink telemetry log, or damaged beyond use: nothing from a "
                f"vehicle decodes ({scan.message_total} frame(s) in "
                f"{decoded_share(scan):.2%} of the bytes, no vehicle heartbeat among them)")
    return (f"{path}: not a MAVLink telemetry log: no part of it decodes as timestamped "
            f"MAVLink frames (give a .tlog written by a ground station, MAVProxy or this service)")


def read_tlog(
    path: str | Path, wanted: Collection[str] = (), on_progress: ProgressCallback | None = None
) -> TlogScan:
    """Scan a tlog file; LogError if it is missing, empty or not a tlog at all."""
    p = Path(path)
    try:
        mode = p.stat().st_mode  # before opening: opening a FIFO would wait for a writer
        if stat.S_ISDIR(mode):
            raise IsADirectoryError
        if not stat.S_ISREG(mode):
            raise LogError(f"{p}: not a regular file (a pipe, socket or device); save the "
                           "telemetry to a .tlog file and give that")
        with p.open("rb") as fh:
            size = os.fstat(fh.fileno()).st_size
            if size == 0:
                raise LogError(f"{p}: the file is empty (no telemetry was recorded)")
            with mmap.mmap(fh.fileno(), 0, access=mmap.ACCESS_READ) as data:
                scan = scan_tlog_bytes(data, wanted, on_progress)
                head = data[:2]
    except FileNotFoundError:
        raise LogError(f"{p}: no such file (check the path)") from None
    except IsADirectoryError:
        raise LogError(f"{p}: is a directory, not a tlog file") from None
    except PermissionError:
        raise LogError(f"{p}: permission denied (make the file readable)") from None
    except OSError as exc:
        raise LogError(f"{p}: cannot read the file ({exc.strerror or exc})") from None
    if not is_tlog(scan):
        raise LogError(_not_tlog_message(str(p), head, scan))
    return scan

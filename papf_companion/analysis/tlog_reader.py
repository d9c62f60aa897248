"""The byte scanner: each record read exactly as pymavlink's `recv_msg` reads it.

Damaged logs are read the way pymavlink reads them, byte for byte, so the counts agree with it
exactly: junk bytes become one "Bad prefix" record per run, a frame with a bad CRC is skipped
whole, the eight bytes after damage are still taken as a timestamp (with pymavlink's forward
scan for a plausible one), and a record cut off at the end of the file is dropped. Runs of good
records take a tight loop (`good_run`); anything else goes through pymavlink's own buffer logic.
"""

from __future__ import annotations

from collections.abc import Callable, Collection
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from papf_companion.analysis.decode import decode_frame
from papf_companion.analysis.tlog_frames import (
    CRC_BYTES,
    CRC_EXTRA,
    HEADER_V1_BYTES,
    HEADER_V2_BYTES,
    IFLAG_SIGNED,
    MAGIC_V1,
    MAGIC_V2,
    NAME_TO_ID,
    SIGNATURE_BYTES,
    STAMP,
    TIMESTAMP_BYTES,
    mavlink_crc,
)
from papf_companion.analysis.tlog_scan import (
    BAD_CRC,
    BAD_INCOMPAT_FLAGS,
    BAD_PREFIX,
    UNDECODABLE,
    TlogScan,
)

PLAUSIBLE_STEP_S = 3 * 24 * 60 * 60
"""After damage a timestamp further than this from the last good one is not trusted (as
pymavlink's `scan_timestamp`: slide forward a byte at a time until one is)."""
SCALAR_WINDOWS = 64
"""Stamps tried one by one after damage before switching to blocks (most junk is short)."""
BLOCK_MIN_BYTES = 4096
BLOCK_MAX_BYTES = 1 << 20
PROGRESS_EVERY_FRAMES = 8192

ProgressCallback = Callable[[int, int], None]
"""Called as (bytes_done, bytes_total) every few thousand frames."""


class RecordReader:
    """The scan state: file position, pymavlink's parse buffer and its expected length."""

    def __init__(
        self, data: Any, wanted: Collection[str], on_progress: ProgressCallback | None
    ) -> None:
        self.data = data
        self.n = len(data)
        self.scan = TlogScan(size_bytes=self.n)
        self.wanted = {mid: name for name in wanted if (mid := NAME_TO_ID.get(name)) is not None}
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
        extra = CRC_EXTRA.get(msg_id)
        if extra is None:  # outside the dialect: pymavlink keeps it as UNKNOWN_<id>, no CRC
            self._good(msg_id, length)
            return
        end = length - CRC_BYTES - sig
        crc = mavlink_crc(extra, mavlink_crc(frame[1:end], 0xFFFF))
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
        t = STAMP.unpack_from(data, pos)[0] * 1e-6
        last = self.last_good_ts
        if self.last_bad and last is not None and abs(t - last) > PLAUSIBLE_STEP_S:
            # pymavlink slides its 8-byte window forward a byte at a time until the stamp is
            # plausible (or the file ends); the bytes slid over are read as nothing at all.
            self.scan.timestamp_rescans += 1
            found = next_plausible_stamp(data, pos + 1, last)
            if found is None:
                self.scan.timestamp_scan_bytes += self.n - pos
                self.pos = self.n
                self.ts = STAMP.unpack_from(data, self.n - TIMESTAMP_BYTES)[0] * 1e-6
                return
            self.scan.timestamp_scan_bytes += found - pos
            pos = found
            t = STAMP.unpack_from(data, pos)[0] * 1e-6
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
        crc_extra, crc, stamp = CRC_EXTRA, mavlink_crc, STAMP.unpack_from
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

    def take_parser_state(self, other: RecordReader) -> None:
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
        if abs(STAMP.unpack_from(data, s)[0] * 1e-6 - last_s) <= PLAUSIBLE_STEP_S:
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

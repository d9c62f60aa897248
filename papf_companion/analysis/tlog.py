"""A lean .tlog reader: frames are counted and CRC-checked, only wanted types are decoded.

pymavlink's `mavutil.mavlink_connection(path)` decodes every frame into an object; most
analyses need a handful of types, so decoding the rest is the cost. The reader
(`tlog_reader`) walks the bytes itself, checks each frame's CRC with the dialect's crc_extra,
counts it by type, and hands only the wanted ids to the dialect's own `MAVLink.decode`, so the
decoded values are pymavlink's; damage is read exactly as pymavlink reads it. Scanning is pure
(bytes in, a `TlogScan` out); this module opens the file and says, naming the fix, when it is
missing, unreadable or not a tlog at all.
"""

from __future__ import annotations

import mmap
import os
import stat
from collections.abc import Collection
from pathlib import Path
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from papf_companion.analysis.errors import LogError
from papf_companion.analysis.tlog_frames import MESSAGE_CLASSES
from papf_companion.analysis.tlog_opening import opening_parser_state
from papf_companion.analysis.tlog_reader import ProgressCallback, RecordReader
from papf_companion.analysis.tlog_scan import TlogScan, decoded_share

MIN_DECODED_SHARE = 0.01
"""A file where under 1 % of the bytes decode as good MAVLink frames is not a tlog, unless a
vehicle's heartbeat is among them."""


def scan_tlog_bytes(
    data: Any, wanted: Collection[str] = (), on_progress: ProgressCallback | None = None
) -> TlogScan:
    """Scan tlog bytes (bytes or an mmap): counts of every type, decoded `wanted` types."""
    reader = RecordReader(data, wanted, on_progress)
    if len(data):
        reader.take_parser_state(opening_parser_state(data))
    return reader.run()


def has_vehicle(scan: TlogScan) -> bool:
    """A heartbeat from a vehicle decodes (of any heartbeat, when heartbeats were not decoded)."""
    heartbeats = scan.of("HEARTBEAT")
    if heartbeats:
        from papf_companion.analysis.vehicle import identify_vehicle

        return identify_vehicle(heartbeats) is not None
    return scan.counts_by_id.get(mavlink.MAVLINK_MSG_ID_HEARTBEAT, 0) > 0


def is_tlog(scan: TlogScan) -> bool:
    """Frames with known ids decode, and either a vehicle speaks in them or they are >= 1 %.

    A badly damaged log (5 % of its bytes flipped) can keep well under 1 % of them in good
    frames and still hold hundreds of the vehicle's messages: those are analysed. Random bytes,
    a DataFlash log or a CSV decode no vehicle heartbeat, and next to nothing else.
    """
    known = sum(n for mid, n in scan.counts_by_id.items() if mid in MESSAGE_CLASSES)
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

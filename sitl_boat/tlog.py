"""A .tlog writer: [8-byte big-endian microseconds since the Unix epoch][raw MAVLink frame].

This is the format pymavlink reads (``mavutil.mavlink_connection('x.tlog')``, mavlogdump.py)
and MAVProxy writes. The timestamps are the simulated epoch plus simulated time, so rates and
delays measured from the log are in simulated time.
"""

from __future__ import annotations

import struct
from pathlib import Path
from typing import BinaryIO

_STAMP = struct.Struct(">Q")


class TlogWriter:
    """Append frames with their (simulated) timestamp; buffered, closed explicitly."""

    def __init__(self, path: str | Path) -> None:
        self._fh: BinaryIO | None = open(path, "wb")  # noqa: SIM115 - closed in close()
        self.frames = 0

    def write(self, unix_time_s: float, frame: bytes) -> None:
        fh = self._fh
        if fh is None:
            return
        fh.write(_STAMP.pack(int(unix_time_s * 1e6)))
        fh.write(frame)
        self.frames += 1

    def close(self) -> None:
        if self._fh is not None:
            self._fh.close()
            self._fh = None

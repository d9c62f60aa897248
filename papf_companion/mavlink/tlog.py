"""Telemetry logs (.tlog) as MAVProxy and QGroundControl write them.

Each record is an 8-byte big-endian count of microseconds since the Unix epoch followed by
one raw MAVLink frame, so pymavlink, MAVExplorer and UAV Log Viewer read the file as it is.
The stamp is the wall clock even when the vehicle runs in simulated time: that is what the
viewers expect (vehicle time is inside the messages, as time_boot_ms).
"""

from __future__ import annotations

import math
import struct
from pathlib import Path
from types import TracebackType

_STAMP = struct.Struct(">Q")


class TlogWriter:
    """Append frames with their wall-clock stamps to a .tlog file."""

    def __init__(self, path: str | Path, *, append: bool = False) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file = self.path.open("ab" if append else "wb")
        self.records = 0

    def write(self, raw: bytes, wall_time_s: float) -> None:
        """One record; ``raw`` is a whole frame (a decoded message's ``get_msgbuf()``)."""
        if not math.isfinite(wall_time_s) or wall_time_s < 0.0:
            raise ValueError(f"wall_time_s must be finite seconds since the epoch, got "
                             f"{wall_time_s!r}")
        if not raw:
            return
        write = self._file.write  # buffered: two writes cost less than joining the record
        write(_STAMP.pack(round(wall_time_s * 1e6)))
        write(raw)
        self.records += 1

    def flush(self) -> None:
        self._file.flush()

    def close(self) -> None:
        if not self._file.closed:
            self._file.close()

    @property
    def closed(self) -> bool:
        return self._file.closed

    def __enter__(self) -> TlogWriter:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()

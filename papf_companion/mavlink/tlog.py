"""Telemetry logs (.tlog) as MAVProxy and QGroundControl write them.

Each record is an 8-byte big-endian count of microseconds since the Unix epoch followed by
one raw MAVLink frame, so pymavlink, MAVExplorer and UAV Log Viewer read the file as it is.
The stamp is the wall clock even when the vehicle runs in simulated time: that is what the
viewers expect (vehicle time is inside the messages, as time_boot_ms).

Logs must survive a restart (a crash's evidence is what `Restart=on-failure` would otherwise
overwrite) and a kill -9: a file left by an earlier run is moved aside to ``NAME.1`` (older
ones to ``.2``, ... up to ``keep``), the file is flushed at least once a second of the stamps
it is given, and it rotates the same way when it passes ``max_bytes``, so the logs of a boat
that runs for weeks stay within ``(keep + 1) * max_bytes``.
"""

from __future__ import annotations

import math
import struct
from pathlib import Path
from types import TracebackType

_STAMP = struct.Struct(">Q")
DEFAULT_MAX_BYTES = 256 * 1024 * 1024
DEFAULT_KEEP = 5
FLUSH_EVERY_S = 1.0


def rotated_name(path: Path, n: int) -> Path:
    return path.with_name(f"{path.name}.{n}")


def rotate_aside(path: Path, keep: int) -> None:
    """Move ``path`` to ``path.1`` (``.1`` to ``.2``, ...); the oldest beyond ``keep`` goes."""
    if keep < 0:
        raise ValueError(f"keep must be >= 0, got {keep!r}")
    if not path.exists():
        return
    if keep == 0:
        path.unlink()
        return
    oldest = rotated_name(path, keep)
    if oldest.exists():
        oldest.unlink()
    for n in range(keep - 1, 0, -1):
        src = rotated_name(path, n)
        if src.exists():
            src.rename(rotated_name(path, n + 1))
    path.rename(rotated_name(path, 1))


class TlogWriter:
    """Append frames with their wall-clock stamps to a .tlog file (see the module docstring
    for what happens to an earlier run's file and when it is flushed and rotated)."""

    def __init__(self, path: str | Path, *, append: bool = False,
                 max_bytes: int = DEFAULT_MAX_BYTES, keep: int = DEFAULT_KEEP) -> None:
        if max_bytes < 1024:
            raise ValueError(f"max_bytes must be >= 1024, got {max_bytes!r}")
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.max_bytes = max_bytes
        self.keep = keep
        if not append:
            rotate_aside(self.path, keep)
        self._file = self.path.open("ab")
        self._size = self._file.tell()
        self._last_flush_s: float | None = None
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
        self._size += 8 + len(raw)
        last = self._last_flush_s
        if last is None or not 0.0 <= wall_time_s - last < FLUSH_EVERY_S:
            self._file.flush()
            self._last_flush_s = wall_time_s
        if self._size >= self.max_bytes:
            self._file.close()
            rotate_aside(self.path, self.keep)
            self._file = self.path.open("ab")
            self._size = 0

    def flush(self) -> None:
        self._file.flush()

    def close(self) -> None:
        if not self._file.closed:
            self._file.flush()
            self._file.close()

    @property
    def closed(self) -> bool:
        return self._file.closed

    def __enter__(self) -> TlogWriter:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()

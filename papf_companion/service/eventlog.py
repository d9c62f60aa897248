"""The event log: JSON lines of estimates, planner outputs, modes and failsafes.

One object per line with `t_s` (vehicle time, s), `wall_time_s` (Unix time) and `event` (the
kind). docs/analysis.md lists the kinds; `papf-companion analyze --events` reads them. Lines are
flushed at least once a second and on close, so a crash loses at most a second.

Each start writes a fresh file: the previous run's is moved aside to `events.jsonl.1` (and
older ones along, up to `keep`), so a restart after a crash never overwrites the crash's
evidence; past `max_bytes` the file rotates the same way. `min_interval_s` thins out kinds
that come every guidance cycle (`plan` is 93 % of the volume at 4 Hz): at most one such event
per that many seconds of vehicle time is written, the rest are counted in `thinned`.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path
from typing import IO, Any

from papf_companion.mavlink.tlog import DEFAULT_KEEP, DEFAULT_MAX_BYTES, rotate_aside

_ENCODER = json.JSONEncoder(separators=(",", ":"), allow_nan=False)
"""`json.dumps(record, separators=(",", ":"), allow_nan=False)`, built once: dumps builds an
encoder for every call that passes options."""


def _clean(value: Any) -> Any:
    """JSON has no NaN or infinity: write them as null."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_clean(v) for v in value]
    return value


class EventLog:
    """Appends events to a JSONL file; a no-op when no path is given."""

    def __init__(self, path: str | Path | None, flush_every_s: float = 1.0, *,
                 max_bytes: int = DEFAULT_MAX_BYTES, keep: int = DEFAULT_KEEP,
                 min_interval_s: dict[str, float] | None = None) -> None:
        if max_bytes < 1024:
            raise ValueError(f"max_bytes must be >= 1024, got {max_bytes!r}")
        self.path = Path(path) if path is not None else None
        self.max_bytes = max_bytes
        self.keep = keep
        self.min_interval_s = dict(min_interval_s or {})
        self._fh: IO[str] | None = None
        self._size = 0
        if self.path is not None:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            rotate_aside(self.path, keep)
            self._fh = self.path.open("a", encoding="utf-8")
        self._flush_every_s = flush_every_s
        self._last_flush = time.monotonic()
        self._last_of: dict[str, float] = {}
        self.counts: dict[str, int] = {}
        self.thinned: dict[str, int] = {}
        """Events of a thinned kind not written (see min_interval_s)."""

    def write(self, t_s: float, event: str, **fields: Any) -> None:
        self.counts[event] = self.counts.get(event, 0) + 1
        interval = self.min_interval_s.get(event)
        if interval:
            last = self._last_of.get(event)
            if last is not None and 0.0 <= t_s - last < interval:
                self.thinned[event] = self.thinned.get(event, 0) + 1
                return
            self._last_of[event] = t_s
        if self._fh is None:
            return
        record = {"t_s": round(t_s, 3), "wall_time_s": round(time.time(), 3), "event": event}
        record.update(fields)
        try:  # the common case has no NaN or infinity: no need to walk the record
            line = _ENCODER.encode(record)
        except ValueError:
            line = json.dumps(_clean(record), separators=(",", ":"))
        self._fh.write(line + "\n")
        self._size += len(line) + 1
        if self._size >= self.max_bytes and self.path is not None:
            self._fh.close()
            rotate_aside(self.path, self.keep)
            self._fh = self.path.open("a", encoding="utf-8")
            self._size = 0
        now = time.monotonic()
        if now - self._last_flush >= self._flush_every_s:
            self._fh.flush()
            self._last_flush = now

    def close(self) -> None:
        if self._fh is not None:
            self._fh.flush()
            self._fh.close()
            self._fh = None

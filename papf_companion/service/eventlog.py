"""The event log: JSON lines of estimates, planner outputs, modes and failsafes.

One object per line with `t_s` (vehicle time, s), `wall_time_s` (Unix time) and `event` (the
kind). docs/analysis.md lists the kinds; `papf-companion analyze --events` reads them. Lines are
flushed at least once a second and on close, so a crash loses at most a second.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path
from typing import IO, Any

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

    def __init__(self, path: str | Path | None, flush_every_s: float = 1.0) -> None:
        self.path = Path(path) if path is not None else None
        self._fh: IO[str] | None = None
        if self.path is not None:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._fh = self.path.open("w", encoding="utf-8")
        self._flush_every_s = flush_every_s
        self._last_flush = time.monotonic()
        self.counts: dict[str, int] = {}

    def write(self, t_s: float, event: str, **fields: Any) -> None:
        self.counts[event] = self.counts.get(event, 0) + 1
        if self._fh is None:
            return
        record = {"t_s": round(t_s, 3), "wall_time_s": round(time.time(), 3), "event": event}
        record.update(fields)
        try:  # the common case has no NaN or infinity: no need to walk the record
            line = _ENCODER.encode(record)
        except ValueError:
            line = json.dumps(_clean(record), separators=(",", ":"))
        self._fh.write(line + "\n")
        now = time.monotonic()
        if now - self._last_flush >= self._flush_every_s:
            self._fh.flush()
            self._last_flush = now

    def close(self) -> None:
        if self._fh is not None:
            self._fh.flush()
            self._fh.close()
            self._fh = None

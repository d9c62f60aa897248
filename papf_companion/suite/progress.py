"""Progress of a suite: a bar on a terminal, one plain line per finished run otherwise.

Shows runs done and failed, runs per wall minute and the time left at that rate.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from typing import IO, Any

BAR_WIDTH = 24


def format_duration(seconds: float) -> str:
    s = max(0, round(seconds))
    if s >= 3600:
        return f"{s // 3600}h{s % 3600 // 60:02d}m"
    return f"{s // 60}m{s % 60:02d}s" if s >= 60 else f"{s}s"


class Progress:
    """Call it with each finished run's result."""

    def __init__(self, total: int, stream: IO[str] | None = None, *, tty: bool | None = None,
                 clock: Callable[[], float] = time.monotonic) -> None:
        self.total = total
        self.stream = stream if stream is not None else sys.stderr
        self.tty = self.stream.isatty() if tty is None else tty
        self.clock = clock
        self.t0 = clock()
        self.done = 0
        self.failed = 0

    def status(self) -> str:
        elapsed = max(self.clock() - self.t0, 1e-9)
        rate = self.done / elapsed * 60.0
        left = (self.total - self.done) / rate * 60.0 if self.done else None
        eta = "?" if left is None else format_duration(left)
        return (f"{self.done}/{self.total} done, {self.failed} failed, {rate:.1f} runs/min, "
                f"{eta} left")

    def __call__(self, result: dict[str, Any]) -> None:
        row = result["row"]
        self.done += 1
        self.failed += 0 if row["ok"] else 1
        if self.tty:
            filled = round(BAR_WIDTH * self.done / max(self.total, 1))
            bar = "#" * filled + "." * (BAR_WIDTH - filled)
            end = "\n" if self.done == self.total else ""
            self.stream.write(f"\r[{bar}] {self.status()}   {end}")
        else:
            verdict = row["status"] if row["ok"] or not row.get("failure") else (
                f"{row['status']}: {row['failure']}")
            self.stream.write(f"suite: {row['run']} {verdict} | {self.status()}\n")
        self.stream.flush()

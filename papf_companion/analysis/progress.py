"""A progress bar on stderr that only appears once reading has taken a couple of seconds."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import TextIO

SHOW_AFTER_S = 2.0
WIDTH = 30


class ProgressBar:
    """Callable as (bytes_done, bytes_total); draws nothing for a quick read."""

    def __init__(self, stream: TextIO, label: str, clock: Callable[[], float] = time.monotonic,
                 show_after_s: float = SHOW_AFTER_S) -> None:
        self.stream, self.label, self.clock = stream, label, clock
        self.show_after_s = show_after_s
        self.start_s = clock()
        self.drawn = False

    def __call__(self, done: int, total: int) -> None:
        if not self.drawn and self.clock() - self.start_s < self.show_after_s:
            return
        share = min(max(done / total, 0.0), 1.0) if total > 0 else 1.0
        filled = round(share * WIDTH)
        bar = "#" * filled + "." * (WIDTH - filled)
        self.stream.write(f"\r{self.label} [{bar}] {share:4.0%} of {total / 1e6:.1f} MB")
        self.stream.flush()
        self.drawn = True

    def close(self) -> None:
        """End the bar's line (if one was drawn)."""
        if self.drawn:
            self.stream.write("\n")
            self.stream.flush()

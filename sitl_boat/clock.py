"""Simulated time and how it is paced against the wall clock.

Three modes: *real time* (1 simulated second per wall second), *speed-up* (N per wall second)
and *lockstep* (no pacing at all: frames run back to back, as fast as the machine allows, and
the main loop handles all input that has arrived before each frame, so results depend only on
the scenario, the seed and what clients sent). The simulation itself only ever sees
``sim_time_s``; the wall clock lives here and in the main loop.
"""

from __future__ import annotations

import time
from collections.abc import Callable

MAX_LAG_S = 0.5
"""If the loop falls this far behind the wall-clock schedule it re-anchors instead of racing."""


class FrameClock:
    """Fixed-step simulated time with optional wall-clock pacing."""

    def __init__(self, frame_dt_s: float, speedup: float | None,
                 wall: Callable[[], float] = time.monotonic) -> None:
        if frame_dt_s <= 0.0:
            raise ValueError("frame_dt_s must be > 0")
        if speedup is not None and speedup <= 0.0:
            raise ValueError("speedup must be > 0 (or None for lockstep)")
        self.frame_dt_s = frame_dt_s
        self.speedup = speedup
        self._wall = wall
        self.frames = 0
        self._anchor_wall_s = wall()
        self._anchor_frame = 0

    @property
    def lockstep(self) -> bool:
        return self.speedup is None

    @property
    def sim_time_s(self) -> float:
        return round(self.frames * self.frame_dt_s, 9)

    def set_speedup(self, speedup: float | None) -> None:
        """Change the pacing from the current instant on."""
        if speedup is not None and speedup <= 0.0:
            raise ValueError("speedup must be > 0")
        self.speedup = speedup
        self.reanchor()

    def reanchor(self) -> None:
        self._anchor_wall_s = self._wall()
        self._anchor_frame = self.frames

    def wall_wait_s(self) -> float:
        """Wall seconds until the next frame is due (0 in lockstep or when late)."""
        if self.speedup is None:
            return 0.0
        due = self._anchor_wall_s + (self.frames - self._anchor_frame) * self.frame_dt_s \
            / self.speedup
        wait = due - self._wall()
        if wait < -MAX_LAG_S:
            self.reanchor()
            return 0.0
        return max(wait, 0.0)

    def advance(self) -> float:
        """Count one frame; return the new simulated time."""
        self.frames += 1
        return self.sim_time_s

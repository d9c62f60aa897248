"""Vehicle time, read from the vehicle's own messages and carried between them.

The service times everything (the guidance rate, estimate ages, the link timeout, the goal and
failsafe logic) on the vehicle's clock, not the companion's: then the same service runs a
simulator at 20x speed-up exactly as it runs a boat in real time, the way ArduPilot's autotest
waits on simulated time. Between messages the clock runs on at `time_scale` vehicle seconds per
wall second, so silence still ages the data and the safety layer sees it. Pure: the wall time
is passed in.
"""

from __future__ import annotations

REBOOT_JUMP_S = 5.0
"""time_boot_ms going back by more than this means the vehicle rebooted."""


class VehicleClock:
    """Seconds since the vehicle booted, monotonic, extrapolated between messages."""

    def __init__(self, time_scale: float = 1.0) -> None:
        if not time_scale > 0:
            raise ValueError(f"time_scale must be > 0, got {time_scale!r}")
        self.time_scale = time_scale
        self._anchor_vehicle_s: float | None = None
        self._anchor_wall_s = 0.0
        self._last_now_s = 0.0
        self._first_wall_s: float | None = None
        self._newest_s: float | None = None
        self.reboots = 0

    @property
    def last_observed_s(self) -> float | None:
        """The newest vehicle timestamp seen (None before the first)."""
        return self._newest_s

    @property
    def synced(self) -> bool:
        """True once a message with the vehicle's boot time has been seen."""
        return self._anchor_vehicle_s is not None

    def observe(self, time_boot_ms: int, wall_s: float) -> bool:
        """Take a vehicle timestamp; returns True when it reveals a reboot (clock reset)."""
        vehicle_s = time_boot_ms / 1000.0
        if self._newest_s is None or vehicle_s > self._newest_s or vehicle_s < (
                self._newest_s - REBOOT_JUMP_S):
            self._newest_s = vehicle_s
        if self._anchor_vehicle_s is None:
            self._anchor_vehicle_s, self._anchor_wall_s = vehicle_s, wall_s
            self._last_now_s = max(self._last_now_s, vehicle_s)
            return False
        if vehicle_s < self._last_now_s - REBOOT_JUMP_S:
            self.reboots += 1
            self._anchor_vehicle_s, self._anchor_wall_s = vehicle_s, wall_s
            self._last_now_s = vehicle_s
            return True
        # Messages arrive a little late; anchoring on the newest keeps the error at one
        # link latency, and `now_s` never runs backwards.
        if vehicle_s >= self._extrapolate(wall_s) - 0.5:
            self._anchor_vehicle_s, self._anchor_wall_s = vehicle_s, wall_s
        return False

    def _extrapolate(self, wall_s: float) -> float:
        if self._anchor_vehicle_s is None:
            if self._first_wall_s is None:
                self._first_wall_s = wall_s
            return (wall_s - self._first_wall_s) * self.time_scale
        return self._anchor_vehicle_s + (wall_s - self._anchor_wall_s) * self.time_scale

    def now_s(self, wall_s: float) -> float:
        """Vehicle time now (before the first message: scaled wall time since the first call)."""
        now = max(self._extrapolate(wall_s), self._last_now_s)
        self._last_now_s = now
        return now

    def wall_interval_s(self, vehicle_interval_s: float) -> float:
        """The wall time a vehicle-time interval takes (for sleeping)."""
        return vehicle_interval_s / self.time_scale

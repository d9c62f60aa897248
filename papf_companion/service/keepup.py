"""Is the service keeping up? Two figures, both on the vehicle's clock.

* *Telemetry age*: how old the position a cycle acted on was when the cycle ran. It grows when
  the service falls behind its input (a backlog in the socket, a machine too busy to run it).
* *Target interval*: the time between two targets actually sent while steering without a
  break. The autopilot stops the boat when it sees none for GUID_TIMEOUT; a gap near that is a
  failsafe cause, so the service holds instead of racing the vehicle's own timeout.

Pure (no clock, no I/O): the caller passes vehicle times in and logs what comes out. The
distribution is kept in fixed bins, so a week at sea costs the same memory as a minute.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

BIN_S = 0.005
"""Histogram resolution: percentiles are good to 5 ms."""
BINS = 2000
"""Up to 10 s; longer values land in the last bin (the maximum is kept exactly)."""


@dataclass
class Distribution:
    """Count, maximum and percentiles of non-negative durations, in fixed memory."""

    counts: list[int] = field(default_factory=lambda: [0] * BINS)
    n: int = 0
    max_s: float = 0.0

    def add(self, value_s: float) -> None:
        value_s = min(max(0.0, value_s), 1e9)  # inf (never seen) would not fit a bin
        self.counts[min(int(value_s / BIN_S), BINS - 1)] += 1
        self.n += 1
        self.max_s = max(self.max_s, value_s)

    def percentile_s(self, q: float) -> float | None:
        """The upper edge of the bin holding the q-quantile (None when empty)."""
        if self.n == 0:
            return None
        rank = max(1, math.ceil(q * self.n))
        seen = 0
        for i, c in enumerate(self.counts):
            seen += c
            if seen >= rank:
                # the last bin holds everything longer: its only honest figure is the maximum
                return self.max_s if i == BINS - 1 else min((i + 1) * BIN_S, self.max_s)
        return self.max_s

    def summary(self) -> dict[str, float | int | None]:
        p50, p99 = self.percentile_s(0.5), self.percentile_s(0.99)
        return {"n": self.n, "max": round(self.max_s, 3) if self.n else None,
                "p50": None if p50 is None else round(p50, 3),
                "p99": None if p99 is None else round(p99, 3)}


@dataclass(frozen=True)
class Behind:
    """One figure past its limit."""

    what: str  # "telemetry_age" | "target_interval"
    value_s: float
    limit_s: float


@dataclass
class KeepUp:
    max_telemetry_age_s: float
    max_target_interval_s: float
    failsafe_gap_fraction: float
    telemetry_age: Distribution = field(default_factory=Distribution)
    target_interval: Distribution = field(default_factory=Distribution)
    late_cycles: int = 0
    target_gaps: int = 0
    failsafe_gaps: int = 0
    targets_sent: int = 0
    _last_target_s: float | None = None

    def cycle(self, telemetry_age_s: float) -> Behind | None:
        """A cycle that acted on a position this old."""
        self.telemetry_age.add(telemetry_age_s)
        if telemetry_age_s > self.max_telemetry_age_s:
            self.late_cycles += 1
            return Behind("telemetry_age", telemetry_age_s, self.max_telemetry_age_s)
        return None

    def gap_s(self, now_s: float) -> float | None:
        """Time since the last target of this steering stretch (None at its start)."""
        return None if self._last_target_s is None else now_s - self._last_target_s

    def gap_cause(self, now_s: float, guid_timeout_s: float) -> str:
        """A failsafe cause when the next target would come too close to GUID_TIMEOUT."""
        gap = self.gap_s(now_s)
        limit = self.failsafe_gap_fraction * guid_timeout_s
        if gap is None or gap < limit:
            return ""
        self.failsafe_gaps += 1
        return (f"target gap {gap:.2f} s is near GUID_TIMEOUT {guid_timeout_s:g} s "
                f"(limit {limit:g} s): the service fell behind")

    def target_sent(self, now_s: float) -> Behind | None:
        """A target went out while steering."""
        self.targets_sent += 1
        gap = self.gap_s(now_s)
        self._last_target_s = now_s
        if gap is None:
            return None
        self.target_interval.add(gap)
        if gap > self.max_target_interval_s:
            self.target_gaps += 1
            return Behind("target_interval", gap, self.max_target_interval_s)
        return None

    def steering_stopped(self) -> None:
        """A cycle sent no target: the next one starts a new stretch (no gap across it)."""
        self._last_target_s = None

    def summary(self) -> dict[str, Any]:
        return {"targets_sent": self.targets_sent,
                "telemetry_age_s": self.telemetry_age.summary(),
                "target_interval_s": self.target_interval.summary(),
                "late_cycles": self.late_cycles, "target_gaps": self.target_gaps,
                "failsafe_gaps": self.failsafe_gaps,
                "limit_telemetry_age_s": self.max_telemetry_age_s,
                "limit_target_interval_s": self.max_target_interval_s,
                "failsafe_gap_fraction": self.failsafe_gap_fraction}

"""Totals of the bad data the service has met, reported now and then and at exit.

The codec counts CRC failures, junk bytes and bad signatures, the vehicle link counts frames
from other sources and spoofed heartbeats, the decoders and filters count rejected fields and
off-stream timestamps; none of that reached the log or the console. `BadDataReport` takes the
counters as they stand (plain name -> count mappings, read by the caller from wherever they
live) and says when a report is due: every `period_s` of vehicle time if anything grew, and
always at exit. A report carries the totals and what grew since the last one, so a steady
trickle of junk is one line a minute, not a line per frame. Pure: the time is passed in.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class BadDataSummary:
    t_s: float
    totals: dict[str, int]
    since_last: dict[str, int]
    final: bool

    def line(self) -> str:
        """One console line: the counts that grew (all totals at exit)."""
        shown = self.totals if self.final else self.since_last
        parts = ", ".join(f"{k} {v}" for k, v in sorted(shown.items()) if v)
        head = "bad data, totals" if self.final else "bad data since the last report"
        return f"{head}: {parts or 'none'}"


def flatten(**groups: Mapping[str, int]) -> dict[str, int]:
    """`flatten(codec=codec.counters, link=link.counters)` -> {"codec.bad_crc": 3, ...}."""
    return {f"{group}.{name}": int(count) for group, counts in groups.items()
            for name, count in counts.items() if count}


class BadDataReport:
    def __init__(self, period_s: float = 60.0,
                 ignore: frozenset[str] = frozenset({"codec.received", "codec.sent"})) -> None:
        if not period_s > 0:
            raise ValueError(f"period_s must be > 0, got {period_s!r}")
        self.period_s = period_s
        self.ignore = ignore
        self._last: dict[str, int] = {}
        self._last_s: float | None = None

    def _summary(self, now_s: float, counts: Mapping[str, int], final: bool) -> BadDataSummary:
        totals = {k: int(v) for k, v in counts.items() if k not in self.ignore and v}
        grown = {k: v - self._last.get(k, 0) for k, v in totals.items()
                 if v > self._last.get(k, 0)}
        self._last = totals
        self._last_s = now_s
        return BadDataSummary(now_s, totals, grown, final)

    def due(self, now_s: float, counts: Mapping[str, int]) -> BadDataSummary | None:
        """A summary when `period_s` has passed since the last and something grew."""
        if self._last_s is None:
            self._last_s = now_s
            return None
        if now_s - self._last_s < self.period_s:
            return None
        grew = any(v > self._last.get(k, 0) for k, v in counts.items() if k not in self.ignore)
        if not grew:
            self._last_s = now_s
            return None
        return self._summary(now_s, counts, final=False)

    def final(self, now_s: float, counts: Mapping[str, int]) -> BadDataSummary:
        """The summary to log and print on the way out, whatever the period."""
        return self._summary(now_s, counts, final=True)

"""Is the AIS stream starved? Reports of a vessel arriving far rarer than it transmits.

ArduPilot's AP_AIS keeps one send cursor and one last-send time per vessel for all its links,
so each AIS_VESSEL update goes out on one link only: with a ground station also asking for
AIS, the companion gets part of the stream, and a vessel may reach it once a minute or once
(docs/deploy.md, "Seeing the companion at all"). Nothing in the messages says so; only the
rate does. This watch compares, per contact, the time between fresh reports (re-sends of an
old report do not count) with what the vessel should manage, and says so once, naming the
rate seen, the rate expected and what to set.

Expected: the AIS reporting interval for the vessel's reported speed and status (ITU-R
M.1371 Class A, as ArduPilot's SIM_AIS uses: 2 s above 23 kn, 6 s above 14 kn, 10 s under
way, 3 min slow or at anchor), or the link's own limit (one vessel per AIS_VESSEL slot, so
`contacts / ais_rate_hz`) when that is longer. Two rules, either one:

- interval: the median of the last gaps of a contact (at least `min_gaps` of them) is more
  than `factor` x expected. The default 3.5 leaves a Class B vessel alone (30 s under way,
  3 x the Class A interval it cannot be told apart from);
- gap: a contact under way within `near_m` of the own ship has had no fresh report for
  `gap_s`, though it was heard before (the share test's case: one report of a vessel, then
  nothing while it came on). Near, because a far vessel fading out of VHF range is silent
  for a good reason.

Pure: fed report times on the vehicle's clock.
"""

from __future__ import annotations

import math
import statistics
from collections import deque
from dataclasses import dataclass, field

KNOT_MPS = 0.514444
STATIONARY_NAV_STATUSES = frozenset({1, 5, 6})
"""AIS navigational status: anchored, moored, aground."""
SLOW_MPS = 1.0
"""About 2 kn: below it a vessel may report every 3 min."""
KEEP_GAPS = 8


def nominal_interval_s(speed_mps: float | None, nav_status: int) -> float:
    """How often a vessel at this speed and status transmits its position (Class A)."""
    if nav_status in STATIONARY_NAV_STATUSES or (speed_mps is not None and speed_mps < SLOW_MPS):
        return 180.0
    if speed_mps is not None and speed_mps > 23.0 * KNOT_MPS:
        return 2.0
    if speed_mps is not None and speed_mps > 14.0 * KNOT_MPS:
        return 6.0
    return 10.0


@dataclass(frozen=True)
class AisRateParams:
    factor: float = 3.5
    """Interval rule: a median gap beyond this multiple of the expected interval."""
    min_gaps: int = 3
    """Interval rule: gaps of one contact before its rate is judged."""
    gap_s: float = 45.0
    """Gap rule: this long without a fresh report of a near contact under way (it expires
    at 60 s: the notice comes before the track is lost)."""
    near_m: float = 3000.0
    """Gap rule: only contacts last reported within this range of the own ship."""

    def __post_init__(self) -> None:
        for name in ("factor", "gap_s", "near_m"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a positive number, got {value!r}")
        if self.factor <= 1.0:
            raise ValueError(f"factor must be above 1, got {self.factor!r}")
        if not isinstance(self.min_gaps, int) or self.min_gaps < 1:
            raise ValueError(f"min_gaps must be a whole number >= 1, got {self.min_gaps!r}")


@dataclass(frozen=True)
class StarvedNotice:
    """The first contact whose reports arrive far rarer than expected."""

    mmsi: int
    rule: str
    """"interval" (median gap) or "gap" (silent for too long)."""
    observed_interval_s: float
    expected_interval_s: float
    reports: int
    ais_rate_hz: float | None

    def text(self) -> str:
        seen = (f"every {self.observed_interval_s:.0f} s" if self.rule == "interval"
                else f"none for {self.observed_interval_s:.0f} s after {self.reports}")
        asked = (f"it asks for {self.ais_rate_hz:g} Hz" if self.ais_rate_hz
                 else "it asks for none")
        return (f"AIS starved: reports of {self.mmsi} {seen}, expected about every "
                f"{self.expected_interval_s:.0f} s. The autopilot sends each AIS_VESSEL on "
                f"one link only: if a ground station also takes AIS, set SRn_ADSB 0 on its "
                f"port or give the companion a faster telemetry.ais_rate_hz than the ground "
                f"station's ({asked}), or feed it its own receiver (contacts.nmea)")


@dataclass
class _Seen:
    last_t_s: float
    speed_mps: float | None
    nav_status: int
    range_m: float | None
    reports: int = 1
    gaps: deque[float] = field(default_factory=lambda: deque(maxlen=KEEP_GAPS))


class AisRateWatch:
    """Per-contact report gaps; `check` gives a StarvedNotice once, then never again."""

    def __init__(self, params: AisRateParams | None = None,
                 ais_rate_hz: float | None = None) -> None:
        self.params = params if params is not None else AisRateParams()
        self.ais_rate_hz = ais_rate_hz
        self._seen: dict[int, _Seen] = {}
        self.notice: StarvedNotice | None = None
        """The notice given (None until then)."""

    def report(self, mmsi: int, report_t_s: float, speed_mps: float | None, nav_status: int,
               range_m: float | None = None) -> None:
        """A fresh report of a contact (not a re-send), heard at `report_t_s`; `range_m` from
        the own ship when known."""
        seen = self._seen.get(mmsi)
        if seen is None:
            self._seen[mmsi] = _Seen(report_t_s, speed_mps, nav_status, range_m)
            return
        if report_t_s > seen.last_t_s:
            seen.gaps.append(report_t_s - seen.last_t_s)
            seen.last_t_s = report_t_s
        seen.speed_mps, seen.nav_status, seen.range_m = speed_mps, nav_status, range_m
        seen.reports += 1

    def forget(self, mmsi: int) -> None:
        """The contact expired: a later report starts it afresh."""
        self._seen.pop(mmsi, None)

    def expected_interval_s(self, seen: _Seen) -> float:
        nominal = nominal_interval_s(seen.speed_mps, seen.nav_status)
        if self.ais_rate_hz:
            return max(nominal, len(self._seen) / self.ais_rate_hz)
        return nominal

    def check(self, now_s: float) -> StarvedNotice | None:
        """The notice, the first time a contact is starved; None before and after."""
        if self.notice is not None:
            return None
        p = self.params
        for mmsi in sorted(self._seen):
            seen = self._seen[mmsi]
            expected = self.expected_interval_s(seen)
            if len(seen.gaps) >= p.min_gaps:
                median = statistics.median(seen.gaps)
                if median > p.factor * expected:
                    return self._give(mmsi, "interval", median, expected, seen)
            silent = now_s - seen.last_t_s
            under_way = nominal_interval_s(seen.speed_mps, seen.nav_status) <= 10.0
            if (under_way and seen.range_m is not None and seen.range_m <= p.near_m
                    and silent > max(p.gap_s, p.factor * expected)):
                return self._give(mmsi, "gap", silent, expected, seen)
        return None

    def _give(self, mmsi: int, rule: str, observed_s: float, expected_s: float,
              seen: _Seen) -> StarvedNotice:
        self.notice = StarvedNotice(mmsi, rule, round(observed_s, 1), round(expected_s, 1),
                                    seen.reports, self.ais_rate_hz)
        return self.notice

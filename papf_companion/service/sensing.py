"""What the service knows of the world: the own-ship filter and the contact tracker, fed
decoded samples, with what they refuse counted and logged. Pure.

Contacts from any source go through `contact()`: AIS_VESSEL from the autopilot today, and a
second receiver (AIS from NMEA over UDP, say) the same way, as `AisSample`s stamped on the
vehicle's clock, into the same tracker (tracks are keyed by MMSI, so a vessel heard on both
is one track). Fresh AIS_VESSEL reports also feed the starved-stream watch
(estimation.ais_rate), which says once, as an `ais_starved` event and a console warning, when
a vessel's reports reach us far rarer than it sends them.
"""

from __future__ import annotations

import math
from typing import Any

from papf_companion.estimation.ais_rate import AisRateParams, AisRateWatch
from papf_companion.estimation.contacts import ContactParams, ContactTracker
from papf_companion.estimation.cpa import cpa_tcpa
from papf_companion.estimation.ownship import (
    OwnShipEstimate,
    OwnShipFilter,
    OwnShipFilterParams,
)
from papf_companion.estimation.samples import (
    AisSample,
    GpsQuality,
    HeadingSample,
    PositionSample,
    Rejected,
    UpdateResult,
)
from papf_companion.geodesy import LocalFrame
from papf_companion.guidance.outputs import Outbox
from papf_companion.hull import HORIZON_S, Hull, contact_outline, hull_cpa, own_outline
from papf_companion.planning.moving_inputs import MovingContact


class Sensing:
    def __init__(self, filter_params: dict[str, float], tracking_params: dict[str, float],
                 out: Outbox, ais_watch: dict[str, float] | None = None,
                 ais_rate_hz: float | None = None) -> None:
        self._filter_params = filter_params
        self._tracking_params = tracking_params
        self._ais_watch_params = AisRateParams(**(ais_watch or {}))
        self.ais_rate_hz = ais_rate_hz
        """The AIS_VESSEL rate we ask for (None: not asked); the watch's link limit."""
        self.out = out
        self.ais_watch: AisRateWatch | None = None
        self.frame: LocalFrame | None = None
        self.filter: OwnShipFilter | None = None
        self.tracker: ContactTracker | None = None
        self.rejected_counts: dict[str, int] = {}
        """Refused samples by `message.field` (what the `rejected` events count)."""
        self.hull: Hull | None = None
        """The own hull: `contact` events then also give the CPA hull to hull."""
        self.cpa_horizon_s = HORIZON_S

    def start(self, frame: LocalFrame) -> None:
        """Filters for this frame, from nothing (first origin, or a vehicle reboot)."""
        self.frame = frame
        self.filter = OwnShipFilter(frame, OwnShipFilterParams(**self._filter_params))
        self.tracker = ContactTracker(ContactParams(**self._tracking_params), frame)
        given = self.ais_watch.notice if self.ais_watch is not None else None
        self.ais_watch = AisRateWatch(self._ais_watch_params, self.ais_rate_hz)
        self.ais_watch.notice = given  # said once per run, not again after a reboot

    # --- own ship -------------------------------------------------------------------------
    def position(self, sample: PositionSample, t_s: float, source: str, now_s: float) -> None:
        assert self.filter is not None
        self._result(source, self.filter.update_position(sample, t_s), now_s)

    def quality(self, quality: GpsQuality, t_s: float) -> None:
        if self.filter is not None:
            self.filter.update_quality(quality, t_s)

    def heading(self, sample: HeadingSample, t_s: float, source: str, now_s: float) -> None:
        if self.filter is not None:
            self._result(source, self.filter.update_heading(sample, t_s), now_s)

    def estimate(self, now_s: float) -> OwnShipEstimate | None:
        return self.filter.estimate(now_s) if self.filter is not None else None

    # --- contacts -------------------------------------------------------------------------
    def contact(self, sample: AisSample, t_s: float, source: str, now_s: float) -> None:
        """One contact report measured at `t_s` (vehicle time) from `source` (the name the
        logs give it, e.g. "AIS_VESSEL")."""
        if self.tracker is None:
            return
        result = self.tracker.update(sample, t_s)
        self._result(source, result, now_s, mmsi=sample.mmsi)
        if result.accepted:
            self._log_contact(sample, t_s, now_s)
            if source == "AIS_VESSEL":
                self._watch_rate(sample, t_s, now_s)

    def contacts(self, now_s: float) -> list[MovingContact]:
        """The tracked contacts predicted to `now_s`, as the planner takes them."""
        if self.tracker is None:
            return []
        return [MovingContact(str(t.mmsi), t.x_m, t.y_m, t.vx_mps, t.vy_mps, t.length_m,
                              t.beam_m, t.heading_enu_rad) for t in self.tracker.tracks(now_s)]

    def expire(self, now_s: float) -> None:
        if self.tracker is not None:
            for mmsi in self.tracker.expire(now_s):
                self.out.log(now_s, "contact_lost", mmsi=mmsi)
                if self.ais_watch is not None:
                    self.ais_watch.forget(mmsi)
        self._check_rate(now_s)

    def _watch_rate(self, sample: AisSample, t_s: float, now_s: float) -> None:
        """A fresh AIS_VESSEL report into the starved-stream watch (with its range from us)."""
        assert self.tracker is not None
        if self.ais_watch is None:
            return
        range_m = None
        est, track = self.estimate(t_s), self.tracker.track(sample.mmsi, t_s)
        if est is not None and track is not None:
            range_m = math.hypot(track.x_m - est.x_m, track.y_m - est.y_m)
        self.ais_watch.report(sample.mmsi, t_s - sample.tslc_s, sample.speed_mps,
                              sample.nav_status, range_m)
        self._check_rate(now_s)

    def _check_rate(self, now_s: float) -> None:
        notice = self.ais_watch.check(now_s) if self.ais_watch is not None else None
        if notice is None:
            return
        self.out.log(now_s, "ais_starved", mmsi=notice.mmsi, rule=notice.rule,
                     observed_interval_s=notice.observed_interval_s,
                     expected_interval_s=notice.expected_interval_s, reports=notice.reports,
                     ais_rate_hz=notice.ais_rate_hz, text=notice.text())
        self.out.notice(f"warning: {notice.text()}")

    def _log_contact(self, sample: AisSample, t_s: float, now_s: float) -> None:
        """One `contact` event per accepted report: the report's own lat/lon, the track's
        velocity, and CPA/TCPA against the own-ship estimate."""
        assert self.tracker is not None
        track = self.tracker.track(sample.mmsi, t_s)
        if track is None:
            return
        est = self.estimate(t_s)
        cpa = tcpa = hull_cpa_m = hull_tcpa_s = None
        if est is not None:
            cpa, tcpa = cpa_tcpa((est.x_m, est.y_m), (est.vx_mps, est.vy_mps),
                                 (track.x_m, track.y_m), (track.vx_mps, track.vy_mps))
            if self.hull is not None:
                hull_cpa_m, hull_tcpa_s = hull_cpa(
                    own_outline(est.x_m, est.y_m, est.heading_enu_rad, self.hull),
                    (est.vx_mps, est.vy_mps),
                    contact_outline(track.x_m, track.y_m, track.heading_enu_rad,
                                    max(track.length_m, 0.1), max(track.beam_m, 0.1)),
                    (track.vx_mps, track.vy_mps), horizon_s=self.cpa_horizon_s)
        self.out.log(now_s, "contact", mmsi=sample.mmsi, name=track.name,
                     lat_deg=round(sample.lat_deg, 8), lon_deg=round(sample.lon_deg, 8),
                     x_m=round(track.x_m, 2), y_m=round(track.y_m, 2),
                     speed_mps=round(track.speed_mps, 3),
                     course_deg=round(math.degrees(track.course_enu_rad), 2),
                     length_m=track.length_m, beam_m=track.beam_m,
                     cpa_m=None if cpa is None else round(cpa, 2),
                     tcpa_s=None if tcpa is None else round(tcpa, 2),
                     hull_cpa_m=None if hull_cpa_m is None else round(hull_cpa_m, 2),
                     hull_tcpa_s=None if hull_tcpa_s is None else round(hull_tcpa_s, 2))

    # --- what was refused -----------------------------------------------------------------
    def _result(self, source: str, result: UpdateResult, now_s: float, **extra: Any) -> None:
        """Log what a filter refused (gated jumps, resets); stand-by sources are not news."""
        if result.reset:
            self.out.log(now_s, "filter_reset", message=source, reason=result.reason, **extra)
        elif not result.accepted and not result.ignored:
            self.reject(source, Rejected("innovation", None, result.reason), now_s)

    def reject(self, source: str, rej: Rejected, now_s: float) -> None:
        counts = self.rejected_counts
        key = f"{source}.{rej.field}"
        counts[key] = counts.get(key, 0) + 1
        if counts[key] in (1, 10, 100, 1000) or counts[key] % 10000 == 0:
            self.out.log(now_s, "rejected", message=source, field=rej.field,
                         value=repr(rej.value), reason=rej.reason, count=counts[key])

"""Each decoded message from the vehicle, to the pieces it feeds. Pure.

The vehicle link sees every message first (its events go to `LinkEvents`); then, for the
vehicle's own messages, the goal set-up (mission download), and the decoders of
estimation.decode: positions, headings and contacts into `Sensing` (dated on the vehicle's
clock, a refused one logged), MISSION_CURRENT to `MissionFollow`, HOME_POSITION as an origin,
and the vehicle's own reports of what it steers by to the override detector.
"""

from __future__ import annotations

from typing import Any

from papf_companion.estimation.decode import (
    decode_ais_vessel,
    decode_attitude,
    decode_global_position,
    decode_gps_quality,
    decode_gps_raw,
    decode_home_position,
    decode_vfr_hud,
)
from papf_companion.estimation.samples import PositionSample, Rejected
from papf_companion.guidance.outputs import Outbox
from papf_companion.mavlink.override import Override, OverrideDetector
from papf_companion.mavlink.vehicle import VehicleLink
from papf_companion.operator import intent as said
from papf_companion.service.goal_setup import GoalSetup
from papf_companion.service.link_events import LinkEvents
from papf_companion.service.mission_follow import MissionFollow
from papf_companion.service.reporting import Reporter
from papf_companion.service.sensing import Sensing
from papf_companion.service.vehicle_time import VehicleTime


def sample_time(msg: Any, t: VehicleTime) -> float:
    """When a sample was measured, on the vehicle's clock: its own time_boot_ms, else the
    newest vehicle time seen (never the extrapolated clock: a backlog must age)."""
    if t.sample_s is not None:
        return t.sample_s  # as the clock judged it: unwrapped past 49.7 days
    boot_ms = getattr(msg, "time_boot_ms", None)
    if boot_ms is not None:
        return int(boot_ms) / 1000.0
    return t.newest_s if t.newest_s is not None else t.now_s


class MessageDispatch:
    """Decoded messages in; the pieces they concern fed."""

    def __init__(self, link: VehicleLink, link_events: LinkEvents, setup: GoalSetup,
                 sensing: Sensing, mission: MissionFollow, out: Outbox, report: Reporter,
                 *, mission_goals: bool) -> None:
        self.link = link
        self.link_events = link_events
        self.setup = setup
        self.sensing = sensing
        self.mission = mission
        self.out = out
        self.report = report
        self.mission_goals = mission_goals
        """goals.source is mission: MISSION_CURRENT is watched for changes."""
        self.override = OverrideDetector()
        """Is the vehicle following our targets or someone else's (its own reports)?"""
        self.position_lag_s = 0.0
        """How far the newest position report's stamp lay behind the clock (keep-up)."""

    def on_message(self, msg: Any, t: VehicleTime) -> bool:
        """One decoded message (TIMESYNC is the shell's). Returns whether it was a position
        report of the vehicle's that was used (what makes a guidance cycle due)."""
        kind = msg.get_type()
        now = t.now_s
        link = self.link
        from_vehicle = (link.target_system in (None, msg.get_srcSystem())
                        and link.target_component in (None, msg.get_srcComponent()))
        for event in link.on_message(msg, now):
            self.link_events.on_event(event, now)
        if not from_vehicle or link.target_system is None:
            return False
        self.setup.on_message(msg, now)
        if t.sample_rejected:
            return False  # stamped far off the vehicle's clock (counted by the clock's judge)
        s = self.sensing
        if kind == "GLOBAL_POSITION_INT":
            self.position_lag_s = t.lag_s
            self._position(decode_global_position(msg), sample_time(msg, t),
                           "GLOBAL_POSITION_INT", now)
            return True
        if kind == "GPS_RAW_INT":
            ts = sample_time(msg, t)
            quality = decode_gps_quality(msg)
            if not isinstance(quality, Rejected):
                s.quality(quality, ts)
            self._position(decode_gps_raw(msg), ts, "GPS_RAW_INT", now)
        elif kind in ("ATTITUDE", "VFR_HUD"):
            sample = decode_attitude(msg) if kind == "ATTITUDE" else decode_vfr_hud(msg)
            if isinstance(sample, Rejected):
                s.reject(kind, sample, now)
            else:
                s.heading(sample, sample_time(msg, t), kind, now)
                if kind == "ATTITUDE":
                    self._overridden(self.override.update_heading(sample.heading_enu_rad, now),
                                     now)
        elif kind == "POSITION_TARGET_GLOBAL_INT":
            self._overridden(self.override.update_position_target(now), now)
        elif kind == "NAV_CONTROLLER_OUTPUT":
            self._overridden(self.override.update_nav_bearing(float(msg.nav_bearing), now), now)
        elif kind == "AIS_VESSEL":
            ais = decode_ais_vessel(msg)
            if isinstance(ais, Rejected):
                s.reject(kind, ais, now)
            else:
                s.contact(ais, sample_time(msg, t), kind, now)
        elif kind == "MISSION_CURRENT" and self.mission_goals:
            self.mission.on_mission_current(int(msg.total), now)
        elif kind == "HOME_POSITION":
            home = decode_home_position(msg)
            if isinstance(home, Rejected):
                s.reject(kind, home, now)
            else:
                self.setup.origin_from(*home, "HOME_POSITION", now)
        return False

    def _overridden(self, found: Override | None, now: float) -> None:
        """The vehicle follows someone else's targets (or ours again): log, say, tell."""
        if found is None:
            return
        self.out.log(now, "override", active=found.active, reason=found.reason,
                     since_s=round(found.since_s, 3), count=self.override.count)
        if found.active:
            self.out.notice(f"warning: overridden: {found.reason}")
            self.report.intent(now, "override", f"overridden: {found.reason}", severity=4)
        else:
            self.report.intent(now, "override_clear", found.reason)
        self.report.tell(said.Overridden(found.reason, found.active), now)

    def _position(self, sample: PositionSample | Rejected, t_s: float, source: str,
                  now_s: float) -> None:
        if isinstance(sample, Rejected):
            self.sensing.reject(source, sample, now_s)
            return
        if self.sensing.filter is None:
            self.setup.origin_from(sample.lat_deg, sample.lon_deg, f"first {source} fix",
                                   now_s)
        self.sensing.position(sample, t_s, source, now_s)

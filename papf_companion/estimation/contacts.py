"""AIS contacts: one constant-velocity Kalman track per MMSI, predicted to the guidance clock.

AIS reports arrive irregularly (2 s for fast Class A ships, 10 s under way, 30 s for slow
Class B, 3 min at anchor) and ArduPilot re-sends an unchanged vessel every 30 s with its
age in `tslc`. So each report is dated `t_s - tslc_s` (when the vessel was heard, not when
the message arrived), a re-send of the last report is recognised and ignored, and the filter
steps by the real time between reports.

Velocity is measured only from COG and SOG together. Heading is not a course (ArduPilot's own
AIS simulator reports a heading and SOG that disagree with how its vessels move), so without
COG the velocity comes from the positions alone. A first report's COG/SOG seeds the velocity
loosely (`seed_vel_std_mps`), and a COG/SOG that contradicts an established track is left out
of that update (position only), so odd units or a confused receiver cannot drag a track off
its positions; a run of such reports that the positions agree with is a manoeuvre (a hard
turn: `manoeuvre.py`), and opens the track's velocity to them. A vessel at rest that reports
a SOG of `under_way_speed_mps` is getting under way: its velocity restarts from that report,
because a constant-velocity model dates the move from its last report at rest and the
positions then hold the velocity down (a 2 m/s ship read 1.1 m/s, then 1.6 m/s 10 s later).
A gate rejects position jumps per track, and a run of consistent jumps restarts the track
(an MMSI reused, or a receiver that was wrong before).

Defaults, and why:
- expire under way after 60 s (two Class B intervals, six Class A ones); expire slow or
  anchored/moored/aground vessels after 210 s (the 3 min reporting interval plus 30 s);
  "slow" is a last reported speed under 1 m/s (about 2 kn, below which Class B drops to
  3 min reports);
- a vessel that reports no dimensions is taken as 20 m x 6 m: a small commercial craft, big
  enough that a boat giving it room also clears most pleasure craft.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from papf_companion.estimation.cpa import cpa_tcpa
from papf_companion.estimation.cv import ConstantVelocityFilter, continuous_accel_noise
from papf_companion.estimation.jumps import JumpStreak
from papf_companion.estimation.manoeuvre import ManoeuvreWatch
from papf_companion.estimation.samples import AisSample, UpdateResult, check_positive_params
from papf_companion.geodesy import LocalFrame

CHI2_2DOF_999 = 13.8155
"""99.9 % quantile of the chi-square distribution with 2 degrees of freedom."""
CHI2_2DOF_95 = 5.9915
"""Its 95 % quantile."""
STATIONARY_NAV_STATUSES = frozenset({1, 5, 6})
"""AIS navigational status: anchored, moored, aground (reported every 3 min)."""


@dataclass(frozen=True)
class ContactParams:
    """Noise, gating and expiry settings for AIS tracks (SI units)."""

    pos_std_m: float = 10.0
    """AIS position noise when the position-accuracy flag says worse than 10 m."""
    accurate_pos_std_m: float = 3.0
    """AIS position noise when the flag says better than 10 m (DGNSS)."""
    vel_std_mps: float = 0.5
    """Velocity-from-COG/SOG noise per axis (0.1 kn and 0.1 deg steps, receiver smoothing)."""
    seed_vel_std_mps: float = 1.0
    """Velocity uncertainty of a new track seeded from COG/SOG (at least vel_std_mps)."""
    accel_psd_m2ps3: float = 0.01
    """Process noise, white acceleration per axis: velocity uncertainty grows by 0.3 m/s in
    10 s and 1.3 m/s in 3 min (traffic manoeuvres gently; a vessel turning 90 deg at 2.5 m/s
    in a minute changes velocity by about 3.5 m/s)."""
    init_vel_std_mps: float = 5.0
    """Velocity uncertainty of a first report without usable COG/SOG."""
    gate_chi2: float = CHI2_2DOF_999
    manoeuvre_chi2: float = CHI2_2DOF_95
    """A COG/SOG this far from the track (squared Mahalanobis, 2 dof) counts toward a
    manoeuvre: well past the noise (5 % of consistent reports), below the gate."""
    manoeuvre_reports: int = 2
    """Consecutive gated-out COG/SOG reports, agreeing with each other and with the
    positions, that make a manoeuvre (`manoeuvre.py`)."""
    manoeuvre_consistency_mps: float = 0.5
    """How far two consecutive reported velocities may differ and still be one manoeuvre."""
    reset_after_rejections: int = 3
    jump_consistency_m: float = 50.0
    expire_under_way_s: float = 60.0
    expire_slow_s: float = 210.0
    slow_speed_mps: float = 1.0
    stopped_speed_mps: float = 0.2
    """A reported SOG under this is a vessel at rest (about 0.4 kn, AIS's "stopped")."""
    under_way_speed_mps: float = 0.5
    """A vessel at rest that then reports this SOG or more is getting under way, and its
    velocity restarts from that report. Between the two it is still at rest: a vessel
    drifting or swinging at anchor reports SOG on both sides of `stopped_speed_mps`, and
    restarting on each would throw its velocity away for one noisy report (about 1 kn)."""
    default_length_m: float = 20.0
    default_beam_m: float = 6.0
    duplicate_window_s: float = 1.5
    """A report dated within this of the last, at the same position, is a re-send
    (tslc is whole seconds, so the dates of a re-send wobble by up to a second)."""

    def __post_init__(self) -> None:
        check_positive_params(self, whole_numbers=("reset_after_rejections", "manoeuvre_reports"))
        if self.under_way_speed_mps < self.stopped_speed_mps:
            raise ValueError(f"under_way_speed_mps ({self.under_way_speed_mps}) must be >= "
                             f"stopped_speed_mps ({self.stopped_speed_mps})")


@dataclass(frozen=True)
class ContactTrack:
    """One AIS contact predicted to a time, in local ENU metres."""

    mmsi: int
    name: str
    x_m: float
    y_m: float
    vx_mps: float
    vy_mps: float
    speed_mps: float
    course_enu_rad: float
    heading_enu_rad: float | None
    """The last reported heading (not propagated); None when the vessel does not send it."""
    length_m: float
    beam_m: float
    pos_std_m: float
    age_s: float
    """Seconds since the vessel's last report was heard."""
    n_reports: int
    nav_status: int = 15
    dimensions_reported: bool = False


@dataclass
class _Track:
    filter: ConstantVelocityFilter
    streak: JumpStreak
    manoeuvre: ManoeuvreWatch
    last_report_t_s: float
    last_lat_lon: tuple[float, float]
    last_speed_mps: float | None
    nav_status: int
    at_rest: bool = False
    """Reported below `stopped_speed_mps` and not yet `under_way_speed_mps` since."""
    name: str = ""
    heading_enu_rad: float | None = None
    length_m: float | None = None
    beam_m: float | None = None
    n_reports: int = 1


def encounter(
    track: ContactTrack, own_xy_m: tuple[float, float], own_v_mps: tuple[float, float]
) -> tuple[float, float, float, float]:
    """(cpa_m, tcpa_s, range_m, bearing_enu_rad) of a contact seen from the own ship."""
    cpa_m, tcpa_s = cpa_tcpa(own_xy_m, own_v_mps, (track.x_m, track.y_m),
                             (track.vx_mps, track.vy_mps))
    dx, dy = track.x_m - own_xy_m[0], track.y_m - own_xy_m[1]
    return cpa_m, tcpa_s, math.hypot(dx, dy), math.atan2(dy, dx)


class ContactTracker:
    """All AIS contacts heard, one constant-velocity track per MMSI."""

    def __init__(self, params: ContactParams, frame: LocalFrame):
        self.params = params
        self.frame = frame
        self._tracks: dict[int, _Track] = {}

    def __len__(self) -> int:
        return len(self._tracks)

    def _velocity(self, sample: AisSample) -> tuple[tuple[float, float] | None, float]:
        """Measured (vx, vy) and its per-axis variance; None without both COG and SOG."""
        speed, course = sample.speed_mps, sample.cog_enu_rad
        var = self.params.vel_std_mps**2
        if speed is not None and speed == 0.0:
            return (0.0, 0.0), var
        if speed is None or course is None:
            return None, math.inf
        return (speed * math.cos(course), speed * math.sin(course)), var

    def update(self, sample: AisSample, t_s: float) -> UpdateResult:
        """Fuse one AIS report whose message arrived at t_s."""
        if not math.isfinite(t_s):
            return UpdateResult(False, "t_s is not a finite number")
        if not math.isfinite(sample.tslc_s) or sample.tslc_s < 0.0:
            return UpdateResult(False, f"tslc_s {sample.tslc_s!r} is not a finite age >= 0")
        try:
            x, y = self.frame.to_local(sample.lat_deg, sample.lon_deg)
        except ValueError as exc:
            return UpdateResult(False, str(exc))
        p = self.params
        report_t = t_s - sample.tslc_s
        velocity, vel_var = self._velocity(sample)
        pos_std = p.accurate_pos_std_m if sample.position_accurate else p.pos_std_m
        pos_var = pos_std * pos_std
        track = self._tracks.get(sample.mmsi)
        if track is None:
            fresh = self._new_track(sample, report_t, x, y, velocity, pos_var, vel_var)
            if self._expired(fresh, t_s):
                # a re-send of an old report (ArduPilot repeats every 30 s): a contact that
                # expired must not come back on its own stale data
                return UpdateResult(False, "report older than the contact expiry", ignored=True)
            self._tracks[sample.mmsi] = fresh
            return UpdateResult(True, "new contact")
        if report_t < track.last_report_t_s - p.duplicate_window_s:
            return UpdateResult(False, "older than the track's last report", ignored=True)
        self._static(track, sample)  # a re-send may carry newer static data (name, size)
        same_place = (sample.lat_deg, sample.lon_deg) == track.last_lat_lon
        if same_place and report_t <= track.last_report_t_s + p.duplicate_window_s:
            return UpdateResult(False, "repeat of the last report", ignored=True)
        report_t = max(report_t, track.filter.t_s)
        d2 = track.filter.position_gate(report_t, x, y, pos_var)
        if d2 > p.gate_chi2:
            count = track.streak.add(report_t, x, y, velocity)
            if count < p.reset_after_rejections:
                return UpdateResult(
                    False, f"position jump rejected (gate {d2:.1f} > {p.gate_chi2:.1f}); "
                    f"{count}/{p.reset_after_rejections} toward restarting the track")
            fresh = self._new_track(sample, report_t, x, y, velocity, pos_var, vel_var)
            fresh.name = fresh.name or track.name
            self._tracks[sample.mmsi] = fresh
            return UpdateResult(True, f"track restarted after {count} consistent jumps",
                                reset=True)
        track.streak.clear()
        note = "ok"
        if velocity is not None:
            d2_v = track.filter.velocity_gate(report_t, velocity, vel_var)
            state = track.filter.prediction(report_t)
            if track.at_rest and sample.speed_mps is not None \
                    and sample.speed_mps >= p.under_way_speed_mps:
                # Getting under way: a constant-velocity model would date the move from the
                # last report at rest, and the positions would hold the velocity near zero.
                track.filter.reseed_velocity(report_t, velocity,
                                             max(vel_var, p.seed_vel_std_mps**2))
                track.manoeuvre.clear()
                velocity = None
                note = "ok, under way: velocity restarted from COG/SOG"
            elif track.manoeuvre.add(report_t, x, y, velocity, d2_v > p.manoeuvre_chi2,
                                   (state.vx_mps, state.vy_mps)):
                track.filter.open_velocity(report_t, max(vel_var, p.seed_vel_std_mps**2))
                note = (f"ok, manoeuvre: {p.manoeuvre_reports} COG/SOG reports in a row "
                        "disagreed with the track and its positions agree with them")
            elif d2_v > p.gate_chi2:
                velocity = None
                note = (f"ok, position only: COG/SOG disagree with the track (gate "
                        f"{d2_v:.1f} > {p.gate_chi2:.1f})")
        track.filter.update(report_t, x, y, pos_var, velocity, vel_var)
        track.last_report_t_s = report_t
        track.last_lat_lon = (sample.lat_deg, sample.lon_deg)
        track.last_speed_mps = sample.speed_mps
        track.at_rest = self._at_rest(track.at_rest, sample.speed_mps)
        track.n_reports += 1
        return UpdateResult(True, note)

    def _at_rest(self, was_at_rest: bool, speed_mps: float | None) -> bool:
        """At rest below `stopped_speed_mps`, under way from `under_way_speed_mps`, and
        between the two (or without a SOG) as before."""
        if speed_mps is None:
            return was_at_rest
        if speed_mps < self.params.stopped_speed_mps:
            return True
        return was_at_rest and speed_mps < self.params.under_way_speed_mps

    def _new_track(
        self,
        sample: AisSample,
        report_t: float,
        x: float,
        y: float,
        velocity: tuple[float, float] | None,
        pos_var: float,
        vel_var: float,
    ) -> _Track:
        p = self.params
        vx, vy = velocity if velocity is not None else (0.0, 0.0)
        vel_var0 = (max(vel_var, p.seed_vel_std_mps**2) if velocity is not None
                    else p.init_vel_std_mps**2)
        track = _Track(
            filter=ConstantVelocityFilter(x, y, vx, vy, pos_var, vel_var0,
                                          continuous_accel_noise(p.accel_psd_m2ps3), report_t),
            streak=JumpStreak(p.jump_consistency_m),
            manoeuvre=ManoeuvreWatch(p.manoeuvre_consistency_mps, p.manoeuvre_reports),
            last_report_t_s=report_t,
            last_lat_lon=(sample.lat_deg, sample.lon_deg),
            last_speed_mps=sample.speed_mps,
            nav_status=sample.nav_status,
            at_rest=self._at_rest(False, sample.speed_mps),
        )
        self._static(track, sample)
        return track

    @staticmethod
    def _static(track: _Track, sample: AisSample) -> None:
        """Identity and hull details: keep the last values the vessel actually sent."""
        track.nav_status = sample.nav_status
        track.heading_enu_rad = sample.heading_enu_rad
        if sample.name:
            track.name = sample.name
        if sample.length_m is not None and sample.beam_m is not None:
            track.length_m, track.beam_m = sample.length_m, sample.beam_m

    def _expiry_s(self, track: _Track) -> float:
        p = self.params
        slow = track.last_speed_mps is not None and track.last_speed_mps < p.slow_speed_mps
        if slow or track.nav_status in STATIONARY_NAV_STATUSES:
            return p.expire_slow_s
        return p.expire_under_way_s

    def _expired(self, track: _Track, now_s: float) -> bool:
        return now_s - track.last_report_t_s > self._expiry_s(track)

    def tracks(self, now_s: float) -> list[ContactTrack]:
        """Every live contact predicted to now_s, by MMSI; expired ones are left out."""
        out = []
        for mmsi in sorted(self._tracks):
            one = self.track(mmsi, now_s)
            if one is not None:
                out.append(one)
        return out

    def track(self, mmsi: int, now_s: float) -> ContactTrack | None:
        """One live contact predicted to now_s (None if unknown or expired)."""
        p = self.params
        track = self._tracks.get(mmsi)
        if track is None or self._expired(track, now_s):
            return None
        state = track.filter.prediction(now_s)
        vx, vy = state.vx_mps, state.vy_mps
        reported = track.length_m is not None and track.beam_m is not None
        return ContactTrack(
            mmsi=mmsi,
            name=track.name,
            x_m=state.x_m,
            y_m=state.y_m,
            vx_mps=vx,
            vy_mps=vy,
            speed_mps=math.hypot(vx, vy),
            course_enu_rad=math.atan2(vy, vx),
            heading_enu_rad=track.heading_enu_rad,
            length_m=track.length_m if track.length_m is not None else p.default_length_m,
            beam_m=track.beam_m if track.beam_m is not None else p.default_beam_m,
            pos_std_m=state.pos_std_m,
            age_s=max(0.0, now_s - track.last_report_t_s),
            n_reports=track.n_reports,
            nav_status=track.nav_status,
            dimensions_reported=reported,
        )

    def expire(self, now_s: float) -> list[int]:
        """Drop contacts not heard within their expiry time; returns their MMSIs."""
        gone = sorted(m for m, t in self._tracks.items() if self._expired(t, now_s))
        for mmsi in gone:
            del self._tracks[mmsi]
        return gone

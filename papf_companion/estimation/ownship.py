"""The own-ship estimate guidance steers by: position, velocity, heading, and how stale they are.

Position and ground velocity come from a constant-velocity Kalman filter in local ENU
(`cv.ConstantVelocityFilter`); heading and yaw rate from a separate filter on the circle
(`heading.HeadingFilter`), because the bow's direction and the track over ground differ with
current and leeway. Time is always passed in (`t_s`, `now_s`): the service's clock may be
simulated time running faster than the wall.

Robustness, in the order a sample meets it:
- sources ranked (GLOBAL_POSITION_INT over GPS_RAW_INT; ATTITUDE over GLOBAL_POSITION_INT.hdg
  over VFR_HUD): a lower one is used only while every better one has been quiet for
  `source_quiet_s`, so two views of the same fix never fight;
- a sample whose time is off the vehicle's time stream (one message stamped days ahead or
  seconds behind, see `mavlink.boottime`) is rejected and counted (`rejected_times`), so it
  cannot freeze the filter in the future; a reboot the stream confirms restarts the filter;
- samples not newer than the last one taken are ignored (duplicates, reordering);
- a Mahalanobis gate rejects position jumps, but `reset_after_rejections` consecutive rejected
  fixes that agree with each other mean the boat really is elsewhere (a relocated origin, a
  receiver that was wrong before): the filter re-initialises there and says so;
- `estimate(now_s)` dead reckons up to `max_dead_reckoning_s` past the last fix and then
  reports `valid=False` naming what is stale, which the safety layer acts on.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from papf_companion.estimation.cv import ConstantVelocityFilter, discrete_accel_noise
from papf_companion.estimation.heading import HeadingFilter
from papf_companion.estimation.jumps import JumpStreak
from papf_companion.estimation.samples import (
    GpsQuality,
    HeadingSample,
    PositionSample,
    UpdateResult,
    check_positive_params,
)
from papf_companion.geodesy import LocalFrame
from papf_companion.mavlink.boottime import REBOOTED, REJECTED, BootTimeJudge

POSITION_SOURCES = ("GLOBAL_POSITION_INT", "GPS_RAW_INT")
"""Best first: the autopilot's fused estimate, then the receiver's raw fix."""
HEADING_SOURCES = ("ATTITUDE", "GLOBAL_POSITION_INT", "VFR_HUD")
"""Best first; VFR_HUD's whole degrees are the coarse last resort."""
COARSE_HEADING_SOURCES = frozenset({"VFR_HUD"})
CHI2_2DOF_999 = 13.8155
"""99.9 % quantile of the chi-square distribution with 2 degrees of freedom."""


@dataclass(frozen=True)
class OwnShipFilterParams:
    """Noise, gating and staleness settings (SI units; defaults suit a small USV)."""

    accel_std_mps2: float = 0.5
    """Process noise: unmodelled horizontal acceleration, 1 sigma per axis."""
    pos_std_m: float = 1.5
    """Position measurement noise at HDOP <= 1 (scaled up by HDOP, floor for h_acc)."""
    vel_std_mps: float = 0.3
    """Velocity measurement noise, per axis."""
    init_vel_std_mps: float = 3.0
    """Velocity uncertainty at the first fix when that fix carries no velocity."""
    gate_chi2: float = CHI2_2DOF_999
    """Squared Mahalanobis distance above which a position fix is a jump (2 dof)."""
    reset_after_rejections: int = 5
    """Consecutive, mutually consistent rejected fixes that trigger a re-initialisation."""
    jump_consistency_m: float = 10.0
    """Rejected fixes count toward a reset only if each lies within this of the previous one
    carried forward by its own velocity: scattered glitches never relocate the boat."""
    max_dead_reckoning_s: float = 2.0
    """Longest prediction past the last fix (or heading) before the estimate is invalid."""
    source_quiet_s: float = 1.5
    """A better source silent this long lets the next one in."""
    heading_std_rad: float = math.radians(2.0)
    heading_coarse_std_rad: float = math.radians(5.0)
    """Heading noise of the coarse sources (VFR_HUD: whole degrees, slower)."""
    yaw_rate_std_radps: float = 0.02
    yaw_accel_std_radps2: float = 0.5
    init_yaw_rate_std_radps: float = 0.5

    def __post_init__(self) -> None:
        check_positive_params(self, whole_numbers=("reset_after_rejections",))


@dataclass(frozen=True)
class OwnShipEstimate:
    """The own ship at `t_s` in local ENU; `valid` False means do not steer by it."""

    t_s: float
    x_m: float
    y_m: float
    vx_mps: float
    vy_mps: float
    speed_mps: float
    course_enu_rad: float
    """Direction of travel over ground (atan2(vy, vx)); noise when nearly stopped."""
    heading_enu_rad: float
    """Where the bow points; the course when no heading has been received (then invalid)."""
    yaw_rate_radps: float
    pos_std_m: float
    position_age_s: float
    heading_age_s: float
    """Seconds since the last heading sample; inf when none has arrived."""
    valid: bool
    reason: str


_NUMBER = (int, float)  # isinstance with a tuple: a `|` union is rebuilt at every call


def _rank(source: str, ranking: tuple[str, ...]) -> int:
    return ranking.index(source) if source in ranking else len(ranking)


def _finite(value: float | None) -> bool:
    return value is None or (isinstance(value, _NUMBER) and math.isfinite(value))


class OwnShipFilter:
    """Fuses own-ship position, velocity and heading samples; see the module docstring."""

    def __init__(self, frame: LocalFrame, params: OwnShipFilterParams | None = None):
        self.frame = frame
        self.params = params or OwnShipFilterParams()
        self._pos: ConstantVelocityFilter | None = None
        self._heading: HeadingFilter | None = None
        self._last_position_t_s = -math.inf
        self._last_heading_t_s = -math.inf
        self._heard: dict[tuple[str, str], float] = {}
        self._streak = JumpStreak(self.params.jump_consistency_m)
        self._quality: GpsQuality | None = None
        self._no_fix_since_s: float | None = None
        self.rejected_jumps = 0
        """Position fixes the gate has rejected so far."""
        self.resets = 0
        """Re-initialisations after a run of consistent jumps."""
        self.times = BootTimeJudge()
        """Judges every sample's time against the stream so far."""
        self.rejected_times = 0
        """Samples rejected because their time was off the vehicle's time stream."""

    def _judge_time(self, t_s: float) -> tuple[float, UpdateResult | None]:
        """The sample's time on the stream, or the result that rejects it."""
        verdict = self.times.judge(t_s)
        if verdict.kind == REJECTED:
            self.rejected_times += 1
            return t_s, UpdateResult(False, f"sample time {t_s:.3f} s rejected: "
                                            f"{verdict.reason}")
        if verdict.kind == REBOOTED:
            self._restart()
        return verdict.vehicle_s, None

    def _restart(self) -> None:
        """The vehicle rebooted: everything held is on the old boot's clock."""
        self._pos = None
        self._heading = None
        self._last_position_t_s = self._last_heading_t_s = -math.inf
        self._heard.clear()
        self._streak.clear()
        self._quality = None
        self._no_fix_since_s = None

    # -- inputs ---------------------------------------------------------------------------

    def update_quality(self, quality: GpsQuality, t_s: float) -> None:
        """Record the receiver's fix type and HDOP (they scale the position noise)."""
        if not math.isfinite(t_s):
            return
        self._quality = quality
        if quality.fix_type >= 3:
            self._no_fix_since_s = None
        elif self._no_fix_since_s is None:
            self._no_fix_since_s = t_s

    def _preferred_live(
        self, source: str, ranking: tuple[str, ...], kind: str, t_s: float
    ) -> str | None:
        """The better source still live (heard within source_quiet_s), if any."""
        key = (kind, source)
        self._heard[key] = max(t_s, self._heard.get(key, -math.inf))
        rank = _rank(source, ranking)
        for better in ranking[:rank]:
            heard = self._heard.get((kind, better))
            if heard is not None and t_s - heard < self.params.source_quiet_s:
                return better
        return None

    def _pos_var_m2(self, sample: PositionSample) -> float:
        std = self.params.pos_std_m
        hdop = self._quality.hdop if self._quality is not None else None
        if hdop is not None and math.isfinite(hdop):
            std = max(std, std * hdop)
        if sample.pos_std_m is not None:
            std = max(std, sample.pos_std_m)
        return std * std

    def _vel_var(self, sample: PositionSample) -> float:
        std = max(self.params.vel_std_mps, sample.vel_std_mps or 0.0)
        return std * std

    def update_position(self, sample: PositionSample, t_s: float) -> UpdateResult:
        """Fuse one position fix received at t_s."""
        for name in ("lat_deg", "lon_deg", "vel_north_mps", "vel_east_mps", "pos_std_m",
                     "vel_std_mps"):
            if not _finite(getattr(sample, name)):
                return UpdateResult(False, f"{name} is not a finite number")
        if not math.isfinite(t_s):
            return UpdateResult(False, "t_s is not a finite number")
        t_s, rejected = self._judge_time(t_s)
        if rejected is not None:
            return rejected
        if (sample.vel_north_mps is None) != (sample.vel_east_mps is None):
            return UpdateResult(False, "give both vel_north_mps and vel_east_mps, or neither")
        try:
            x, y = self.frame.to_local(sample.lat_deg, sample.lon_deg)
        except ValueError as exc:
            return UpdateResult(False, str(exc))
        better = self._preferred_live(sample.source, POSITION_SOURCES, "position", t_s)
        if better is not None:
            return UpdateResult(False, f"{better} is live; {sample.source} is the fallback",
                                ignored=True)
        if t_s <= self._last_position_t_s:
            return UpdateResult(False, "not newer than the last position sample",
                                ignored=True)
        self._last_position_t_s = t_s
        velocity = (
            None if sample.vel_east_mps is None or sample.vel_north_mps is None
            else (sample.vel_east_mps, sample.vel_north_mps)
        )
        pos_var, vel_var = self._pos_var_m2(sample), self._vel_var(sample)
        if self._pos is None:
            self._initialise(t_s, x, y, velocity, pos_var, vel_var)
            return UpdateResult(True, "first fix: filter initialised")
        d2 = self._pos.position_gate(t_s, x, y, pos_var)
        if d2 <= self.params.gate_chi2:
            self._pos.update(t_s, x, y, pos_var, velocity, vel_var)
            self._streak.clear()
            return UpdateResult(True, "ok")
        return self._jump(t_s, x, y, velocity, pos_var, vel_var, d2)

    def _initialise(
        self,
        t_s: float,
        x: float,
        y: float,
        velocity: tuple[float, float] | None,
        pos_var: float,
        vel_var: float,
    ) -> None:
        vx, vy = velocity if velocity is not None else (0.0, 0.0)
        vel_var0 = vel_var if velocity is not None else self.params.init_vel_std_mps**2
        self._pos = ConstantVelocityFilter(
            x, y, vx, vy, pos_var, vel_var0, discrete_accel_noise(self.params.accel_std_mps2),
            t_s,
        )
        self._streak.clear()

    def _jump(
        self,
        t_s: float,
        x: float,
        y: float,
        velocity: tuple[float, float] | None,
        pos_var: float,
        vel_var: float,
        d2: float,
    ) -> UpdateResult:
        assert self._pos is not None
        self.rejected_jumps += 1
        count = self._streak.add(t_s, x, y, velocity)
        predicted = self._pos.prediction(t_s)
        distance = math.hypot(x - predicted.x_m, y - predicted.y_m)
        needed = self.params.reset_after_rejections
        if count >= needed:
            self._initialise(t_s, x, y, velocity, pos_var, vel_var)
            self.resets += 1
            return UpdateResult(
                True,
                f"re-initialised: {count} consecutive consistent fixes {distance:.0f} m from "
                "the estimate (a relocation, not a glitch)",
                reset=True,
            )
        return UpdateResult(
            False,
            f"position jump rejected: {distance:.0f} m from the prediction (gate "
            f"{d2:.1f} > {self.params.gate_chi2:.1f}); {count}/{needed} toward re-initialising",
        )

    def update_heading(self, sample: HeadingSample, t_s: float) -> UpdateResult:
        """Fuse one heading (and yaw rate) sample received at t_s."""
        for name in ("heading_enu_rad", "yaw_rate_radps"):
            if not _finite(getattr(sample, name)):
                return UpdateResult(False, f"{name} is not a finite number")
        if not math.isfinite(t_s):
            return UpdateResult(False, "t_s is not a finite number")
        t_s, rejected = self._judge_time(t_s)
        if rejected is not None:
            return rejected
        better = self._preferred_live(sample.source, HEADING_SOURCES, "heading", t_s)
        if better is not None:
            return UpdateResult(False, f"{better} is live; {sample.source} is the fallback",
                                ignored=True)
        if t_s <= self._last_heading_t_s:
            return UpdateResult(False, "not newer than the last heading sample",
                                ignored=True)
        self._last_heading_t_s = t_s
        p = self.params
        std = p.heading_coarse_std_rad if sample.source in COARSE_HEADING_SOURCES else (
            p.heading_std_rad)
        if self._heading is None:
            rate = sample.yaw_rate_radps
            self._heading = HeadingFilter(
                sample.heading_enu_rad,
                0.0 if rate is None else rate,
                std * std,
                (p.init_yaw_rate_std_radps if rate is None else p.yaw_rate_std_radps) ** 2,
                p.yaw_accel_std_radps2,
                t_s,
            )
            return UpdateResult(True, "first heading: filter initialised")
        self._heading.update(
            t_s, sample.heading_enu_rad, std * std, sample.yaw_rate_radps,
            p.yaw_rate_std_radps**2,
        )
        return UpdateResult(True, "ok")

    # -- output ---------------------------------------------------------------------------

    def estimate(self, now_s: float) -> OwnShipEstimate | None:
        """The state predicted to now_s (at most max_dead_reckoning_s ahead); None before a fix."""
        if self._pos is None or not math.isfinite(now_s):
            return None
        limit = self.params.max_dead_reckoning_s
        problems: list[str] = []
        position_age = max(0.0, now_s - self._pos.t_s)
        state = self._pos.prediction(self._pos.t_s + min(position_age, limit))
        if position_age > limit:
            problems.append(f"position stale: last fix {position_age:.1f} s ago "
                            f"(limit {limit:g} s)")
        vx, vy = state.vx_mps, state.vy_mps
        course = math.atan2(vy, vx)
        if self._heading is None:
            heading, yaw_rate, heading_age = course, 0.0, math.inf
            problems.append("no heading received yet")
        else:
            heading_age = max(0.0, now_s - self._heading.t_s)
            heading, yaw_rate, _ = self._heading.predicted(
                self._heading.t_s + min(heading_age, limit)
            )
            if heading_age > limit:
                problems.append(f"heading stale: last sample {heading_age:.1f} s ago "
                                f"(limit {limit:g} s)")
        if self._no_fix_since_s is not None and now_s - self._no_fix_since_s > limit:
            assert self._quality is not None
            problems.append(f"GPS has had no 3D fix (fix_type {self._quality.fix_type}) for "
                            f"{now_s - self._no_fix_since_s:.1f} s")
        return OwnShipEstimate(
            t_s=now_s,
            x_m=state.x_m,
            y_m=state.y_m,
            vx_mps=vx,
            vy_mps=vy,
            speed_mps=math.hypot(vx, vy),
            course_enu_rad=course,
            heading_enu_rad=heading,
            yaw_rate_radps=yaw_rate,
            pos_std_m=state.pos_std_m,
            position_age_s=position_age,
            heading_age_s=heading_age,
            valid=not problems,
            reason="; ".join(problems) if problems else "ok",
        )

"""The simulated physical world: own ship, environment, sensors, traffic and ground truth.

One :meth:`World.step` runs controller -> dynamics -> traffic -> truth checks for one physics
tick. The world knows nothing of MAVLink: the autopilot emulation turns its own modes and guided
targets into a :class:`ControlTarget` and reads back :attr:`World.own`, :meth:`World.gps`,
:meth:`World.compass_heading_rad` and :meth:`World.ais_reports`. For a given scenario and seed
every run is identical.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from sitl_boat.control import Controller, ControlTarget
from sitl_boat.dynamics import Actuators, BoatState, step
from sitl_boat.environment import Environment, SensorErrors, SensorNoise
from sitl_boat.geodesy import LocalFrame
from sitl_boat.scenario import Scenario
from sitl_boat.traffic import AisReport, Traffic, VesselState
from sitl_boat.truth import TruthLogWriter, TruthTracker

TWO_PI = 2.0 * math.pi

GPS_FIX_NO_FIX = 1
GPS_FIX_3D = 3
GPS_SATELLITES_LOCKED = 12
GPS_HDOP_LOCKED = 0.8


@dataclass(frozen=True, slots=True)
class OwnShip:
    """The true own-ship state in every frame the autopilot needs."""

    time_s: float
    x_east_m: float
    y_north_m: float
    lat_deg: float
    lon_deg: float
    alt_m: float
    heading_rad: float
    """NED compass heading, [0, 2*pi)."""
    course_rad: float
    """Course over ground, NED compass, [0, 2*pi) (the heading when stopped)."""
    speed_mps: float
    """Speed over ground."""
    surge_mps: float
    """Forward speed through the water (negative = astern)."""
    vel_north_mps: float
    vel_east_mps: float
    vel_down_mps: float
    yaw_rate_radps: float
    roll_rad: float = 0.0
    pitch_rad: float = 0.0


@dataclass(frozen=True, slots=True)
class GpsReading:
    """One GPS receiver output (what GPS_RAW_INT / GLOBAL_POSITION_INT are built from)."""

    time_s: float
    """Simulated time of the fix."""
    fix_type: int
    """MAVLink GPS_FIX_TYPE: 1 = no fix (before lock), 3 = 3-D fix."""
    satellites_visible: int
    lat_deg: float
    """0.0 until the receiver has a fix."""
    lon_deg: float
    alt_m: float
    eph_m: float
    """Horizontal position accuracy estimate (1-sigma-ish, as receivers report it)."""
    epv_m: float
    hdop: float
    vdop: float
    vel_north_mps: float
    vel_east_mps: float
    vel_down_mps: float
    ground_speed_mps: float
    course_rad: float
    """Course over ground, NED compass, [0, 2*pi)."""

    @property
    def has_fix(self) -> bool:
        return self.fix_type >= GPS_FIX_3D


class World:
    """Own ship + environment + traffic + truth, advanced in fixed physics steps."""

    def __init__(self, scenario: Scenario, seed: int | None = None) -> None:
        self.scenario = scenario
        self.seed = scenario.environment.seed if seed is None else seed
        self.frame: LocalFrame = scenario.frame
        self.boat = scenario.boat
        self.controller = Controller(scenario.boat)
        self.environment = Environment(scenario.environment)
        self._noise = SensorNoise(scenario.environment, np.random.default_rng(self.seed))
        self.traffic = Traffic(scenario.traffic, self.frame)
        self.truth = TruthTracker(scenario.obstacles, scenario.boat.length_m,
                                  scenario.boat.beam_m, self.frame, scenario.truth)
        self.time_s = 0.0
        self.actuators = Actuators(0.0, 0.0)
        start = scenario.start
        env0 = self.environment.sample(0.0)
        h = start.heading_rad % TWO_PI
        self.state = BoatState(
            x_east_m=start.x_m, y_north_m=start.y_m, heading_rad=h, surge_mps=start.speed_mps,
            vel_east_mps=start.speed_mps * math.sin(h) + env0.current_east_mps,
            vel_north_mps=start.speed_mps * math.cos(h) + env0.current_north_mps,
        )
        sensors = scenario.sensors
        self.gps_lock_time_s = sensors.gps_lock_time_s
        self._sensor_period_s = 1.0 / sensors.gps_rate_hz
        self._next_sensor_s = 0.0
        self._own_cache: OwnShip | None = None
        self._gps_cache: GpsReading | None = None
        self._sample_state = self.state
        self._sample_time_s = 0.0
        self._errors = SensorErrors(0.0, 0.0, 0.0, 0.0, 0.0)
        self._sensor_tick()
        self.truth.update(0.0, self.state, self.traffic.vessels)

    # --- stepping -------------------------------------------------------------------------
    def step(self, target: ControlTarget, dt_s: float) -> None:
        """Advance the world by ``dt_s`` simulated seconds under ``target``."""
        state = self.state
        act = self.controller.update(target, state, dt_s)
        self.actuators = act
        t = round(self.time_s + dt_s, 9)  # no drift from summing 0.02 s a million times
        self.state = state = step(state, act, self.environment.sample(t), self.boat, dt_s)
        self.time_s = t
        self._own_cache = None
        self.traffic.advance(t, dt_s)
        self.truth.update(t, state, self.traffic.vessels)
        if t >= self._next_sensor_s - 1e-9:
            self._sensor_tick()

    def _sensor_tick(self) -> None:
        t = self.time_s
        dt = t - self._sample_time_s if t > self._sample_time_s else self._sensor_period_s
        self._errors = self._noise.draw(dt)
        self._sample_state = self.state
        self._sample_time_s = t
        self._gps_cache = None
        nxt = self._next_sensor_s + self._sensor_period_s
        self._next_sensor_s = nxt if nxt > t else t + self._sensor_period_s

    def set_position(self, x_m: float, y_m: float, heading_rad: float | None = None) -> None:
        """Teleport the own ship (tests); velocity is kept, the controller is reset."""
        s = self.state
        h = s.heading_rad if heading_rad is None else heading_rad % TWO_PI
        self.state = BoatState(x_east_m=x_m, y_north_m=y_m, heading_rad=h, surge_mps=s.surge_mps,
                               sway_mps=s.sway_mps, yaw_rate_radps=s.yaw_rate_radps,
                               vel_east_mps=s.vel_east_mps, vel_north_mps=s.vel_north_mps)
        self.controller.reset()
        self._own_cache = None
        self._sample_state = self.state
        self._gps_cache = None

    # --- what the autopilot reads ---------------------------------------------------------
    @property
    def own(self) -> OwnShip:
        """True own-ship state (computed once per step, on first access)."""
        cached = self._own_cache
        if cached is not None:
            return cached
        s = self.state
        lat, lon = self.frame.lat_lon(s.x_east_m, s.y_north_m)
        own = OwnShip(
            time_s=self.time_s, x_east_m=s.x_east_m, y_north_m=s.y_north_m, lat_deg=lat,
            lon_deg=lon, alt_m=self.frame.alt0_m, heading_rad=s.heading_rad,
            course_rad=s.course_rad, speed_mps=s.speed_mps, surge_mps=s.surge_mps,
            vel_north_mps=s.vel_north_mps, vel_east_mps=s.vel_east_mps, vel_down_mps=0.0,
            yaw_rate_radps=s.yaw_rate_radps,
        )
        self._own_cache = own
        return own

    @property
    def gps_locked(self) -> bool:
        return self.time_s >= self.gps_lock_time_s

    def set_gps_lock_time(self, lock_time_s: float) -> None:
        """Move the first fix (SIM_GPS_LOCK_S); once the receiver has locked it stays locked."""
        if not self.gps_locked:
            self.gps_lock_time_s = max(0.0, lock_time_s)
            self._gps_cache = None

    def gps(self) -> GpsReading:
        """The latest GPS output: noisy truth at the last sensor tick (no fix before lock)."""
        cached = self._gps_cache
        if cached is not None:
            return cached
        s, e, t = self._sample_state, self._errors, self._sample_time_s
        if t < self.gps_lock_time_s:
            frac = t / self.gps_lock_time_s if self.gps_lock_time_s > 0.0 else 1.0
            reading = GpsReading(
                time_s=t, fix_type=GPS_FIX_NO_FIX,
                satellites_visible=int(frac * 5), lat_deg=0.0, lon_deg=0.0, alt_m=0.0,
                eph_m=99.99, epv_m=99.99, hdop=99.99, vdop=99.99, vel_north_mps=0.0,
                vel_east_mps=0.0, vel_down_mps=0.0, ground_speed_mps=0.0, course_rad=0.0)
        else:
            env = self.scenario.environment
            lat, lon = self.frame.lat_lon(s.x_east_m + e.pos_east_m, s.y_north_m + e.pos_north_m)
            vn = s.vel_north_mps + e.vel_north_mps
            ve = s.vel_east_mps + e.vel_east_mps
            gs = math.hypot(vn, ve)
            cog = math.atan2(ve, vn) % TWO_PI if gs > 0.05 else s.heading_rad
            eph = max(0.3, 2.0 * math.hypot(env.gps_pos_noise_std_m, env.gps_pos_walk_max_m / 2))
            reading = GpsReading(
                time_s=t, fix_type=GPS_FIX_3D, satellites_visible=GPS_SATELLITES_LOCKED,
                lat_deg=lat, lon_deg=lon, alt_m=self.frame.alt0_m, eph_m=eph, epv_m=1.5 * eph,
                hdop=GPS_HDOP_LOCKED, vdop=1.2 * GPS_HDOP_LOCKED, vel_north_mps=vn,
                vel_east_mps=ve, vel_down_mps=0.0, ground_speed_mps=gs, course_rad=cog)
        self._gps_cache = reading
        return reading

    def compass_heading_rad(self) -> float:
        """True heading plus the latest compass error, NED, [0, 2*pi)."""
        h = (self.state.heading_rad + self._errors.heading_rad) % TWO_PI
        return 0.0 if h >= TWO_PI else h

    def ais_reports(self) -> list[AisReport]:
        """AIS reports that fell due since the last call (the latest per vessel)."""
        return self.traffic.take_new_reports()

    def latest_ais_reports(self) -> dict[int, AisReport]:
        """The most recent report of every vessel heard so far, by MMSI."""
        return dict(self.traffic.latest)

    @property
    def vessels(self) -> list[VesselState]:
        """True traffic states."""
        return self.traffic.states()

    # --- truth output ---------------------------------------------------------------------
    def truth_summary(self) -> dict[str, Any]:
        return self.truth.summary()

    def write_truth_log(self, path: str | Path, extra: dict[str, Any] | None = None) -> None:
        """Write every truth record gathered so far, then a summary line, as JSON lines.

        ``extra`` adds keys to the summary (the main loop's own account, e.g. lockstep).
        """
        summary = {**self.truth.summary(), **(extra or {})}
        with TruthLogWriter(path) as writer:
            writer.write(self.truth.records)
            writer.write([{"t_s": round(self.time_s, 6),
                           "summary": json.loads(json.dumps(summary))}])

"""Water current, wind and sensor noise, all drawn from one seeded numpy Generator.

Randomness is drawn in blocks of standard normals and consumed one by one: a scalar draw from
numpy costs microseconds, which the 50 Hz physics loop cannot afford, and a fixed consumption
order keeps every run reproducible from the scenario seed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sitl_boat.dynamics import CALM, EnvironmentSample

TWO_PI = 2.0 * math.pi


@dataclass(frozen=True, slots=True)
class EnvironmentParams:
    """Environment settings (the scenario's ``environment`` section)."""

    current_east_mps: float = 0.0
    current_north_mps: float = 0.0
    current_variation_mps: float = 0.0
    """Amplitude of a slow sinusoidal variation of the current speed (0 = constant)."""
    current_variation_period_s: float = 600.0
    """Period of that variation."""
    wind_speed_mps: float = 0.0
    wind_from_deg: float = 0.0
    """Meteorological convention: the compass direction the wind blows FROM."""
    gps_pos_noise_std_m: float = 0.3
    """White noise on each GPS position fix, per axis."""
    gps_pos_walk_std_mps: float = 0.05
    """Random-walk drift of the GPS position error, std of its rate per sqrt(s), per axis."""
    gps_pos_walk_max_m: float = 2.0
    """The random-walk error is clamped to this magnitude per axis (receivers stay bounded)."""
    gps_vel_noise_std_mps: float = 0.05
    """White noise on GPS velocity, per axis."""
    compass_noise_std_deg: float = 1.0
    """White noise on the compass heading."""
    seed: int = 0


class Environment:
    """Current and wind as a function of time; the current sample is cached when constant."""

    def __init__(self, params: EnvironmentParams) -> None:
        self.params = params
        wind_to = math.radians(params.wind_from_deg) + math.pi  # the air moves towards here
        self._wind_e = params.wind_speed_mps * math.sin(wind_to)
        self._wind_n = params.wind_speed_mps * math.cos(wind_to)
        self._constant = params.current_variation_mps == 0.0
        if (self._constant and params.current_east_mps == 0.0
                and params.current_north_mps == 0.0 and params.wind_speed_mps == 0.0):
            self._sample = CALM
        else:
            self._sample = EnvironmentSample(params.current_east_mps, params.current_north_mps,
                                             self._wind_e, self._wind_n)

    def sample(self, time_s: float) -> EnvironmentSample:
        """The environment at ``time_s``: the current's speed varies slowly about its mean."""
        if self._constant:
            return self._sample
        p = self.params
        ce, cn = p.current_east_mps, p.current_north_mps
        mean = math.hypot(ce, cn)
        scale_speed = mean + p.current_variation_mps * math.sin(
            TWO_PI * time_s / p.current_variation_period_s)
        if mean > 0.0:
            k = scale_speed / mean
            ce, cn = ce * k, cn * k
        else:  # no mean direction: vary along east
            ce = scale_speed
        return EnvironmentSample(ce, cn, self._wind_e, self._wind_n)


class NormalStream:
    """Standard normal draws from a seeded Generator, fetched in blocks for speed."""

    def __init__(self, rng: np.random.Generator, block: int = 4096) -> None:
        self._rng = rng
        self._block = block
        self._buf: list[float] = []
        self._i = 0

    def next(self) -> float:
        if self._i >= len(self._buf):
            self._buf = self._rng.standard_normal(self._block).tolist()
            self._i = 0
        value = self._buf[self._i]
        self._i += 1
        return value


@dataclass(frozen=True, slots=True)
class SensorErrors:
    """One draw of the sensor errors (added to the truth by the world)."""

    pos_east_m: float
    pos_north_m: float
    vel_east_mps: float
    vel_north_mps: float
    heading_rad: float


class SensorNoise:
    """GPS position (random walk + white), GPS velocity and compass errors."""

    def __init__(self, params: EnvironmentParams, rng: np.random.Generator) -> None:
        self.params = params
        self._normal = NormalStream(rng)
        self._walk_e = 0.0
        self._walk_n = 0.0

    def draw(self, dt_s: float) -> SensorErrors:
        """Advance the random walk by ``dt_s`` and return a fresh error sample."""
        p = self.params
        nxt = self._normal.next
        lim = p.gps_pos_walk_max_m
        step = p.gps_pos_walk_std_mps * math.sqrt(max(dt_s, 0.0))
        self._walk_e = max(-lim, min(lim, self._walk_e + step * nxt()))
        self._walk_n = max(-lim, min(lim, self._walk_n + step * nxt()))
        sp = p.gps_pos_noise_std_m
        sv = p.gps_vel_noise_std_mps
        return SensorErrors(
            pos_east_m=self._walk_e + sp * nxt(),
            pos_north_m=self._walk_n + sp * nxt(),
            vel_east_mps=sv * nxt(),
            vel_north_mps=sv * nxt(),
            heading_rad=math.radians(p.compass_noise_std_deg) * nxt(),
        )

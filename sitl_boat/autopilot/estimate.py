"""What the autopilot believes about its own position: a stand-in for ArduPilot's EKF.

The autopilot never sees the world's true state, only GPS fixes and the compass, so telemetry and
navigation carry the same noise and delays a real vehicle's would. Between GPS fixes the position
is dead-reckoned with the last GPS velocity. The estimate becomes "good" (EKF_POS_HORIZ_ABS)
only after the GPS has held a 3-D fix for ``settle_s`` of simulated time, which is what makes
ArduRover refuse arming in GUIDED (and the other modes that need a position) for the first tens
of seconds after boot; GUIDED itself is accepted while disarmed.

EKF_STATUS_REPORT flags follow the phases an ArduRover 4.7 SITL boat reports (read from a real
tlog): 1024 (EKF not yet initialised) for the first ~4.4 s, 0 (initialised, not aligned), 167
(attitude, horizontal and vertical velocity, vertical position, constant-position mode) once
aligned (~5.9 s) and all the while the GPS fix settles, then 831 (adds relative and absolute
horizontal position and their predictions, drops constant-position mode) when it is good.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

from sitl_boat.geodesy import LocalFrame

# EKF_STATUS_FLAGS (common.xml)
EKF_ATTITUDE = 1
EKF_VELOCITY_HORIZ = 2
EKF_VELOCITY_VERT = 4
EKF_POS_HORIZ_REL = 8
EKF_POS_HORIZ_ABS = 16
EKF_POS_VERT_ABS = 32
EKF_CONST_POS_MODE = 128
EKF_PRED_POS_HORIZ_REL = 256
EKF_PRED_POS_HORIZ_ABS = 512

EKF_UNINITIALIZED = 1024

GPS_GAIN = 0.4
"""Weight of a new GPS fix against the dead-reckoned position."""

DEFAULT_EKF_SETTLE_S = 15.0
"""Seconds of 3-D fix before the estimate is good. With the 10 s GPS lock this makes 25 s from
boot to armable; ArduRover's SITL takes ~42 s (fix at ~10 s, "is using GPS" at ~42 s)."""

EKF_INIT_S = 4.4
"""Boot time at which the real EKF3 reports "initialised" (flags 1024 -> 0)."""
EKF_ALIGN_S = 5.9
"""Boot time of the real EKF3's tilt and yaw alignment (flags 0 -> 167)."""

FLAGS_UNINITIALISED = EKF_UNINITIALIZED
FLAGS_INITIALISED = 0
FLAGS_ALIGNED = (EKF_ATTITUDE | EKF_VELOCITY_HORIZ | EKF_VELOCITY_VERT | EKF_POS_VERT_ABS
                 | EKF_CONST_POS_MODE)
"""167: what ArduRover reports from alignment until it uses the GPS, fix or no fix."""
FLAGS_GOOD = (EKF_ATTITUDE | EKF_VELOCITY_HORIZ | EKF_VELOCITY_VERT | EKF_POS_HORIZ_REL
              | EKF_POS_HORIZ_ABS | EKF_POS_VERT_ABS | EKF_PRED_POS_HORIZ_REL
              | EKF_PRED_POS_HORIZ_ABS)
"""831"""


class GpsSample(Protocol):
    """What the estimator reads from a GPS reading (the world's GpsReading has these)."""

    @property
    def lat_deg(self) -> float: ...
    @property
    def lon_deg(self) -> float: ...
    @property
    def alt_m(self) -> float: ...
    @property
    def vel_north_mps(self) -> float: ...
    @property
    def vel_east_mps(self) -> float: ...
    @property
    def fix_type(self) -> int: ...


@dataclass(frozen=True, slots=True)
class Location:
    """A geodetic point plus its local ENU coordinates about the simulator's frame origin."""

    lat_deg: float
    lon_deg: float
    alt_m: float
    x_east_m: float
    y_north_m: float


class Estimator:
    """Position, velocity and heading estimate built from GPS and compass samples."""

    def __init__(self, frame: LocalFrame, settle_s: float = DEFAULT_EKF_SETTLE_S) -> None:
        self.frame = frame
        self.settle_s = settle_s
        self.now_s = 0.0
        self.gps: GpsSample | None = None
        self._gps_time_s = 0.0
        self._fix_since_s: float | None = None
        self._gps_x = 0.0
        self._gps_y = 0.0
        self.x_east_m = 0.0
        self.y_north_m = 0.0
        self.vel_north_mps = 0.0
        self.vel_east_mps = 0.0
        self.heading_rad = 0.0
        self.yaw_rate_radps = 0.0
        self.position_ok = False
        self.origin: Location | None = None

    def update_attitude(self, heading_rad: float, yaw_rate_radps: float) -> None:
        self.heading_rad = heading_rad % (2.0 * math.pi)
        self.yaw_rate_radps = yaw_rate_radps

    def update_gps(self, sample: GpsSample, now_s: float) -> None:
        """Take a new GPS reading (call at the receiver's rate, e.g. 5 Hz)."""
        self.predict(now_s)
        self.gps = sample
        self._gps_time_s = now_s
        if sample.fix_type >= 3:
            gx, gy = self.frame.to_local_xy(sample.lat_deg, sample.lon_deg)
            if self._fix_since_s is None:
                self._fix_since_s = now_s
                self._gps_x, self._gps_y = gx, gy
            else:
                # blend the dead-reckoned prediction with the fix: a one-gain stand-in for the
                # EKF's smoothing, so position jitter is well below the raw GPS noise
                px, py = self.x_east_m, self.y_north_m
                self._gps_x = px + GPS_GAIN * (gx - px)
                self._gps_y = py + GPS_GAIN * (gy - py)
            self.vel_north_mps = sample.vel_north_mps
            self.vel_east_mps = sample.vel_east_mps
            if not self.position_ok and now_s - self._fix_since_s >= self.settle_s:
                self.position_ok = True
                if self.origin is None:
                    self.origin = self.location()
        else:
            self._fix_since_s = None
        self.predict(now_s)

    def predict(self, now_s: float) -> None:
        """Dead-reckon from the last fix to ``now_s``."""
        self.now_s = now_s
        if self.gps is None or self.gps.fix_type < 3:
            return
        dt = now_s - self._gps_time_s
        self.x_east_m = self._gps_x + self.vel_east_mps * dt
        self.y_north_m = self._gps_y + self.vel_north_mps * dt

    @property
    def have_fix(self) -> bool:
        return self.gps is not None and self.gps.fix_type >= 3

    @property
    def speed_mps(self) -> float:
        return math.hypot(self.vel_north_mps, self.vel_east_mps)

    @property
    def course_rad(self) -> float:
        return math.atan2(self.vel_east_mps, self.vel_north_mps) % (2.0 * math.pi)

    @property
    def ekf_flags(self) -> int:
        """EKF_STATUS_REPORT.flags for the current boot phase (see the module docstring)."""
        if self.position_ok:
            return FLAGS_GOOD
        if self.have_fix or self.now_s >= EKF_ALIGN_S:
            return FLAGS_ALIGNED
        if self.now_s >= EKF_INIT_S:
            return FLAGS_INITIALISED
        return FLAGS_UNINITIALISED

    def location(self) -> Location:
        """The current estimate as a geodetic point (height from the GPS)."""
        gps = self.gps
        if gps is None or gps.fix_type < 3:
            lat, lon, alt = self.frame.lat0_deg, self.frame.lon0_deg, self.frame.alt0_m
            return Location(lat, lon, alt, 0.0, 0.0)
        lat, lon = self.frame.lat_lon(self.x_east_m, self.y_north_m)
        return Location(lat, lon, gps.alt_m, self.x_east_m, self.y_north_m)

    def location_from_local(self, x_east_m: float, y_north_m: float) -> Location:
        lat, lon = self.frame.lat_lon(x_east_m, y_north_m)
        return Location(lat, lon, self.frame.alt0_m, x_east_m, y_north_m)

    def location_from_geodetic(self, lat_deg: float, lon_deg: float, alt_m: float) -> Location:
        x, y = self.frame.to_local_xy(lat_deg, lon_deg)
        return Location(lat_deg, lon_deg, alt_m, x, y)

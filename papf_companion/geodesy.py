"""WGS84 latitude/longitude <-> local ENU metres about one origin: the only such conversion.

Guidance works in a flat local frame (x east, y north, metres) because the potential fields and
the geometry are simple there; MAVLink, AIS and charts speak latitude/longitude. Every
conversion is pymap3d's (`geodetic2enu` / `enu2geodetic`, WGS84) so both directions use the
same ellipsoid. Points are taken at the origin's altitude (the water surface): the up
component is dropped, and local points map to the surface point below them.

Arrays go through pymap3d itself. Single points, which the service converts for every fix,
AIS report and logged estimate, go through the same formulas written out for floats below
(`_ecef`, `_geodetic`): pymap3d runs even one point through numpy arrays and masks, which
costs 5 to 30 times the arithmetic. Each operation is pymap3d's, in its order, with numpy's
`hypot` (the C library's; Python's own rounds differently), so the two agree to the last bit
wherever numpy's trigonometry is the C library's (tests/unit/estimation/test_geodesy.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pymap3d

_WGS84 = pymap3d.Ellipsoid.from_name("wgs84")
_A = _WGS84.semimajor_axis
_B = _WGS84.semiminor_axis
_E = float(np.sqrt(_A**2 - _B**2))  # linear eccentricity, as pymap3d computes it
_HALF_PI_LIMIT = math.pi / 2 - float(np.finfo(float).eps)
_hypot = np.hypot
_NUMBER = (int, float, np.floating, np.integer)  # a tuple: a `|` union is rebuilt every call


def _ecef(lat_deg: float, lon_deg: float, alt_m: float) -> tuple[float, float, float]:
    """pymap3d.geodetic2ecef for one point (WGS84, degrees)."""
    lat, lon = math.radians(lat_deg), math.radians(lon_deg)
    cos_lat, sin_lat = math.cos(lat), math.sin(lat)
    n = _A**2 / float(_hypot(_A * cos_lat, _B * sin_lat))
    return ((n + alt_m) * cos_lat * math.cos(lon), (n + alt_m) * cos_lat * math.sin(lon),
            (n * (_B / _A) ** 2 + alt_m) * sin_lat)


def _geodetic(x: float, y: float, z: float) -> tuple[float, float]:
    """pymap3d.ecef2geodetic for one point (You 2000, no iterations): (lat_deg, lon_deg)."""
    # pymap3d squares its input arrays (x * x) but its scalars with C pow (not always x * x)
    r = math.sqrt(x * x + y * y + z * z)
    r2_e2 = r**2 - _E**2
    u = math.sqrt(0.5 * r2_e2 + 0.5 * float(_hypot(r2_e2, 2 * _E * z)))
    hxy = float(_hypot(x, y))
    hue = float(_hypot(u, _E))
    if abs(u) <= 1e-8 or abs(hxy) <= 1e-8:  # numpy.isclose(.., 0): on the axis
        beta = 0.0 if abs(z) <= 1e-8 else (math.pi / 2 if z > 0 else -math.pi / 2)
    else:
        beta = math.atan(hue / u * z / hxy)
        beta += ((_B * u - _A * hue + _E**2) * math.sin(beta)) / (
            _A * hue * 1 / math.cos(beta) - _E**2 * math.cos(beta))
    lat = math.atan(_A / _B * math.tan(beta))
    if beta >= _HALF_PI_LIMIT:
        lat = math.pi / 2
    elif beta <= -_HALF_PI_LIMIT:
        lat = -math.pi / 2
    return math.degrees(lat), math.degrees(math.atan2(y, x))


def _check_scalar(name: str, value: float, low: float, high: float) -> float:
    if isinstance(value, bool) or not isinstance(value, _NUMBER):
        raise ValueError(f"{name} must be a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value) or not low <= value <= high:
        raise ValueError(f"{name} must be a finite number in [{low:g}, {high:g}], got {value!r}")
    return value


def _check_array(name: str, values: np.ndarray, low: float, high: float) -> None:
    bad = ~np.isfinite(values) | (values < low) | (values > high)
    if np.any(bad):
        index = int(np.flatnonzero(bad)[0])
        raise ValueError(
            f"{name}[{index}] must be a finite number in [{low:g}, {high:g}], "
            f"got {values.ravel()[index]!r}"
        )


def check_lat_lon(lat_deg: float, lon_deg: float) -> tuple[float, float]:
    """Validated (lat_deg, lon_deg) as floats; ValueError naming the field otherwise."""
    return (
        _check_scalar("lat_deg", lat_deg, -90.0, 90.0),
        _check_scalar("lon_deg", lon_deg, -180.0, 180.0),
    )


@dataclass(frozen=True)
class LocalFrame:
    """A local East-North-Up tangent frame anchored at an origin on the WGS84 ellipsoid."""

    lat0_deg: float
    lon0_deg: float
    alt0_m: float = 0.0
    _origin: tuple[float, ...] = field(init=False, repr=False, compare=False)
    """ECEF of the origin and the sines and cosines of its latitude and longitude."""

    def __post_init__(self) -> None:
        lat, lon = check_lat_lon(self.lat0_deg, self.lon0_deg)
        alt = _check_scalar("alt0_m", self.alt0_m, -1e4, 1e5)
        object.__setattr__(self, "lat0_deg", lat)
        object.__setattr__(self, "lon0_deg", lon)
        object.__setattr__(self, "alt0_m", alt)
        la, lo = math.radians(lat), math.radians(lon)
        object.__setattr__(self, "_origin", (*_ecef(lat, lon, alt), math.sin(la), math.cos(la),
                                             math.sin(lo), math.cos(lo)))

    def _enu(self, lat_deg: float, lon_deg: float, alt_m: float) -> tuple[float, float, float]:
        """pymap3d.geodetic2enu about the origin for one point."""
        x0, y0, z0, sin_la, cos_la, sin_lo, cos_lo = self._origin
        x1, y1, z1 = _ecef(lat_deg, lon_deg, alt_m)
        u, v, w = x1 - x0, y1 - y0, z1 - z0
        t = cos_lo * u + sin_lo * v
        return (-sin_lo * u + cos_lo * v, -sin_la * t + cos_la * w, cos_la * t + sin_la * w)

    def _from_enu(self, east: float, north: float, up: float) -> tuple[float, float]:
        """pymap3d.enu2geodetic about the origin for one point: (lat_deg, lon_deg)."""
        x0, y0, z0, sin_la, cos_la, sin_lo, cos_lo = self._origin
        t = cos_la * up - sin_la * north
        w = sin_la * up + cos_la * north
        u = cos_lo * t - sin_lo * east
        v = sin_lo * t + cos_lo * east
        return _geodetic(x0 + u, y0 + v, z0 + w)

    def to_local(self, lat_deg: float, lon_deg: float) -> tuple[float, float]:
        """(lat_deg, lon_deg) -> (x_east_m, y_north_m) about the origin."""
        lat, lon = check_lat_lon(lat_deg, lon_deg)
        e, n, _ = self._enu(lat, lon, self.alt0_m)
        return e, n

    def to_geodetic(self, x_east_m: float, y_north_m: float) -> tuple[float, float]:
        """(x_east_m, y_north_m) about the origin -> (lat_deg, lon_deg), lon in (-180, 180]."""
        x = _check_scalar("x_east_m", x_east_m, -1e7, 1e7)
        y = _check_scalar("y_north_m", y_north_m, -1e7, 1e7)
        # _surface_point for one point (see there)
        lat, lon = self._from_enu(x, y, 0.0 * x)
        up = self._enu(lat, lon, 0.0 * x + self.alt0_m)[2]
        return self._from_enu(x, y, up)

    def _surface_point(self, x: Any, y: Any) -> tuple[Any, Any]:
        """The point at the origin's altitude whose ENU east/north are (x, y).

        (x, y, 0) lies on the tangent plane, above the curved surface (by ~d^2/2R); dropping
        that height would move the point sideways by ~d^3/2R^2 (1 cm at 10 km). One step down
        to the surface's own ENU height makes `to_local(to_geodetic(p)) == p` to micrometres.
        """
        origin = (self.lat0_deg, self.lon0_deg, self.alt0_m)
        lat, lon, _ = pymap3d.enu2geodetic(x, y, 0.0 * x, *origin, deg=True)
        _, _, up = pymap3d.geodetic2enu(lat, lon, 0.0 * x + self.alt0_m, *origin, deg=True)
        lat, lon, _ = pymap3d.enu2geodetic(x, y, up, *origin, deg=True)
        return lat, lon

    def to_local_arrays(
        self, lat_deg: np.ndarray, lon_deg: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Vectorised `to_local`: arrays of lat/lon degrees -> (x_east_m, y_north_m) arrays."""
        lat = np.asarray(lat_deg, dtype=float)
        lon = np.asarray(lon_deg, dtype=float)
        if lat.shape != lon.shape:
            raise ValueError(f"lat_deg and lon_deg differ in shape: {lat.shape} vs {lon.shape}")
        _check_array("lat_deg", lat, -90.0, 90.0)
        _check_array("lon_deg", lon, -180.0, 180.0)
        e, n, _ = pymap3d.geodetic2enu(
            lat, lon, np.full_like(lat, self.alt0_m), self.lat0_deg, self.lon0_deg, self.alt0_m,
            deg=True,
        )
        return np.asarray(e, dtype=float), np.asarray(n, dtype=float)

    def to_geodetic_arrays(
        self, x_east_m: np.ndarray, y_north_m: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Vectorised `to_geodetic`: local metre arrays -> (lat_deg, lon_deg) arrays."""
        x = np.asarray(x_east_m, dtype=float)
        y = np.asarray(y_north_m, dtype=float)
        if x.shape != y.shape:
            raise ValueError(f"x_east_m and y_north_m differ in shape: {x.shape} vs {y.shape}")
        _check_array("x_east_m", x, -1e7, 1e7)
        _check_array("y_north_m", y, -1e7, 1e7)
        lat, lon = self._surface_point(x, y)
        return np.asarray(lat, dtype=float), np.asarray(lon, dtype=float)

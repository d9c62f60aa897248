"""WGS84 latitude/longitude <-> local ENU metres about one origin: the only such conversion.

Guidance works in a flat local frame (x east, y north, metres) because the potential fields and
the geometry are simple there; MAVLink, AIS and charts speak latitude/longitude. Every
conversion goes through pymap3d (`geodetic2enu` / `enu2geodetic`, WGS84) so both directions use
the same ellipsoid. Points are taken at the origin's altitude (the water surface): the up
component is dropped, and local points map to the surface point below them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pymap3d


def _check_scalar(name: str, value: float, low: float, high: float) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | np.floating | np.integer):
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

    def __post_init__(self) -> None:
        lat, lon = check_lat_lon(self.lat0_deg, self.lon0_deg)
        alt = _check_scalar("alt0_m", self.alt0_m, -1e4, 1e5)
        object.__setattr__(self, "lat0_deg", lat)
        object.__setattr__(self, "lon0_deg", lon)
        object.__setattr__(self, "alt0_m", alt)

    def to_local(self, lat_deg: float, lon_deg: float) -> tuple[float, float]:
        """(lat_deg, lon_deg) -> (x_east_m, y_north_m) about the origin."""
        lat, lon = check_lat_lon(lat_deg, lon_deg)
        e, n, _ = pymap3d.geodetic2enu(
            lat, lon, self.alt0_m, self.lat0_deg, self.lon0_deg, self.alt0_m, deg=True
        )
        return float(e), float(n)

    def to_geodetic(self, x_east_m: float, y_north_m: float) -> tuple[float, float]:
        """(x_east_m, y_north_m) about the origin -> (lat_deg, lon_deg), lon in (-180, 180]."""
        x = _check_scalar("x_east_m", x_east_m, -1e7, 1e7)
        y = _check_scalar("y_north_m", y_north_m, -1e7, 1e7)
        lat, lon = self._surface_point(x, y)
        return float(lat), float(lon)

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

"""Local ENU metres <-> WGS84 geodetic coordinates about a fixed home point.

The simulator works in a flat local frame (x east, y north, metres) because the dynamics and the
geometry checks are simpler there; MAVLink and AIS speak latitude/longitude. This module is the
only place that converts between the two, and all of its geodesy comes from pymap3d so both
directions use the same ellipsoid.

pymap3d costs ~100 us per scalar call, too slow for a physics loop that publishes positions
hundreds of times per wall-clock second. :meth:`LocalFrame.lat_lon` and
:meth:`LocalFrame.to_local_xy` therefore evaluate cubic polynomials least-squares fitted, once at
construction, to pymap3d's own ``enu2geodetic`` / ``geodetic2enu`` over a square of
+-``fit_half_width_m`` about home; inside it the fits agree with pymap3d to well under a
millimetre (tested), outside it the calls fall back to pymap3d.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pymap3d

_FIT_GRID_POINTS = 21


def _monomials(a: float, b: float) -> tuple[float, ...]:
    """1, a, b, a^2, ab, b^2, a^3, a^2 b, a b^2, b^3 (cubic in the normalised x, y)."""
    aa, bb, ab = a * a, b * b, a * b
    return (1.0, a, b, aa, ab, bb, aa * a, aa * b, a * bb, bb * b)


@dataclass(frozen=True, slots=True)
class LocalFrame:
    """A local East-North-Up tangent frame anchored at a home point on the WGS84 ellipsoid."""

    lat0_deg: float
    lon0_deg: float
    alt0_m: float = 0.0
    fit_half_width_m: float = 10_000.0
    _lat_coeffs: tuple[float, ...] = field(init=False, repr=False, compare=False)
    _lon_coeffs: tuple[float, ...] = field(init=False, repr=False, compare=False)
    _x_coeffs: tuple[float, ...] = field(init=False, repr=False, compare=False)
    _y_coeffs: tuple[float, ...] = field(init=False, repr=False, compare=False)
    _dlat_scale: float = field(init=False, repr=False, compare=False)
    _dlon_scale: float = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        half = self.fit_half_width_m
        grid = np.linspace(-half, half, _FIT_GRID_POINTS)
        xs, ys = np.meshgrid(grid, grid)
        xs, ys = xs.ravel(), ys.ravel()
        lat, lon, _ = pymap3d.enu2geodetic(xs, ys, np.zeros_like(xs), self.lat0_deg,
                                           self.lon0_deg, self.alt0_m, deg=True)
        design = np.array([_monomials(x / half, y / half) for x, y in zip(xs, ys, strict=True)])
        dlat = np.asarray(lat) - self.lat0_deg
        dlon = (np.asarray(lon) - self.lon0_deg + 180.0) % 360.0 - 180.0  # across 180 E/W too
        lat_c = np.linalg.lstsq(design, dlat, rcond=None)[0]
        lon_c = np.linalg.lstsq(design, dlon, rcond=None)[0]
        object.__setattr__(self, "_lat_coeffs", tuple(float(c) for c in lat_c))
        object.__setattr__(self, "_lon_coeffs", tuple(float(c) for c in lon_c))
        # Inverse: surface points (at the home altitude) back to local metres.
        lat_scale = float(np.max(np.abs(dlat)))
        lon_scale = float(np.max(np.abs(dlon)))
        e, n, _ = pymap3d.geodetic2enu(lat, lon, np.full_like(xs, self.alt0_m), self.lat0_deg,
                                       self.lon0_deg, self.alt0_m, deg=True)
        inv = np.array([_monomials(a / lat_scale, b / lon_scale)
                        for a, b in zip(dlat, dlon, strict=True)])
        x_c = np.linalg.lstsq(inv, np.asarray(e), rcond=None)[0]
        y_c = np.linalg.lstsq(inv, np.asarray(n), rcond=None)[0]
        object.__setattr__(self, "_x_coeffs", tuple(float(c) for c in x_c))
        object.__setattr__(self, "_y_coeffs", tuple(float(c) for c in y_c))
        object.__setattr__(self, "_dlat_scale", lat_scale)
        object.__setattr__(self, "_dlon_scale", lon_scale)

    def lat_lon(self, x_east_m: float, y_north_m: float) -> tuple[float, float]:
        """Surface point in local metres -> (lat_deg, lon_deg); fast path for the hot loop."""
        half = self.fit_half_width_m
        if abs(x_east_m) > half or abs(y_north_m) > half:
            lat, lon, _ = self.to_geodetic(x_east_m, y_north_m)
            return lat, lon
        m = _monomials(x_east_m / half, y_north_m / half)
        lat = self.lat0_deg
        lon = self.lon0_deg
        for mi, cl, co in zip(m, self._lat_coeffs, self._lon_coeffs, strict=True):
            lat += mi * cl
            lon += mi * co
        if not -180.0 <= lon < 180.0:
            lon = (lon + 180.0) % 360.0 - 180.0
        return lat, lon

    def to_geodetic(self, x_east_m: float, y_north_m: float, up_m: float = 0.0
                    ) -> tuple[float, float, float]:
        """ENU metres about home -> (lat_deg, lon_deg, alt_m), exactly via pymap3d."""
        lat, lon, alt = pymap3d.enu2geodetic(
            x_east_m, y_north_m, up_m, self.lat0_deg, self.lon0_deg, self.alt0_m, deg=True
        )
        return float(lat), float(lon), float(alt)

    def to_local(self, lat_deg: float, lon_deg: float, alt_m: float | None = None
                 ) -> tuple[float, float, float]:
        """(lat_deg, lon_deg, alt_m) -> ENU metres (x_east_m, y_north_m, up_m) about home.

        ``alt_m`` defaults to the home altitude (a point on the water surface).
        """
        if alt_m is None:
            alt_m = self.alt0_m
        e, n, u = pymap3d.geodetic2enu(
            lat_deg, lon_deg, alt_m, self.lat0_deg, self.lon0_deg, self.alt0_m, deg=True
        )
        return float(e), float(n), float(u)

    def to_local_xy(self, lat_deg: float, lon_deg: float) -> tuple[float, float]:
        """(lat_deg, lon_deg) at the home altitude -> (x_east_m, y_north_m); fast path."""
        dlon = (lon_deg - self.lon0_deg + 180.0) % 360.0 - 180.0
        m = _monomials((lat_deg - self.lat0_deg) / self._dlat_scale, dlon / self._dlon_scale)
        x = 0.0
        y = 0.0
        for mi, cx, cy in zip(m, self._x_coeffs, self._y_coeffs, strict=True):
            x += mi * cx
            y += mi * cy
        half = self.fit_half_width_m
        if abs(x) > half or abs(y) > half:
            e, n, _ = self.to_local(lat_deg, lon_deg)
            return e, n
        return x, y

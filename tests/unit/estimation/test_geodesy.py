"""LocalFrame: round trips, a known distance, the axis signs, and clear errors for bad input."""

from __future__ import annotations

import math
import re
from collections.abc import Callable

import numpy as np
import pymap3d
import pytest

from papf_companion.geodesy import LocalFrame

WGS84_A_M = 6378137.0
WGS84_E2 = 6.69437999014e-3


def meridian_arc_m(lat_deg: float, dlat_deg: float) -> float:
    """Length of a short meridian arc from the meridional radius of curvature."""
    phi = math.radians(lat_deg)
    m = WGS84_A_M * (1 - WGS84_E2) / (1 - WGS84_E2 * math.sin(phi) ** 2) ** 1.5
    return m * math.radians(dlat_deg)


def parallel_arc_m(lat_deg: float, dlon_deg: float) -> float:
    phi = math.radians(lat_deg)
    n = WGS84_A_M / math.sqrt(1 - WGS84_E2 * math.sin(phi) ** 2)
    return n * math.cos(phi) * math.radians(dlon_deg)


@pytest.mark.parametrize(
    ("lat0", "lon0"), [(50.78, -1.2), (-33.86, 151.2), (0.0, 179.99), (64.1, -21.9)]
)
def test_round_trip(lat0: float, lon0: float) -> None:
    frame = LocalFrame(lat0, lon0)
    for x, y in [(0.0, 0.0), (1234.5, -987.6), (-5000.0, 4000.0), (15.0, 0.25), (2e4, -1.5e4)]:
        lat, lon = frame.to_geodetic(x, y)
        assert frame.to_local(lat, lon) == pytest.approx((x, y), abs=1e-5)
    assert frame.to_local(lat0, lon0) == pytest.approx((0.0, 0.0), abs=1e-9)


def test_one_arc_minute_of_latitude_at_45_deg() -> None:
    frame = LocalFrame(45.0, 7.0)
    x, y = frame.to_local(45.0 + 1.0 / 60.0, 7.0)
    assert y == pytest.approx(meridian_arc_m(45.0, 1.0 / 60.0), abs=0.05)
    assert y == pytest.approx(1852.0, abs=1.0)
    assert x == pytest.approx(0.0, abs=1e-6)
    x, y = frame.to_local(45.0, 7.0 + 1.0 / 60.0)
    assert x == pytest.approx(parallel_arc_m(45.0, 1.0 / 60.0), abs=0.05)


def test_east_and_north_signs() -> None:
    frame = LocalFrame(50.0, -1.0)
    x, y = frame.to_local(50.001, -1.0)
    assert y > 100 and abs(x) < 1e-6
    x, y = frame.to_local(50.0, -0.999)
    assert x > 60 and abs(y) < 0.01
    lat, lon = frame.to_geodetic(-100.0, -100.0)
    assert lat < 50.0 and lon < -1.0


def test_across_the_antimeridian() -> None:
    frame = LocalFrame(0.0, 179.999)
    x, _ = frame.to_local(0.0, -179.999)
    assert x == pytest.approx(parallel_arc_m(0.0, 0.002), abs=0.01)
    _, lon = frame.to_geodetic(500.0, 0.0)
    assert -180.0 < lon < -179.99


def test_arrays_match_scalars() -> None:
    frame = LocalFrame(54.35, 10.17)
    lat = np.array([54.351, 54.349, 54.36])
    lon = np.array([10.171, 10.165, 10.17])
    x, y = frame.to_local_arrays(lat, lon)
    for i in range(3):
        assert (x[i], y[i]) == pytest.approx(frame.to_local(lat[i], lon[i]), abs=1e-9)
    lat2, lon2 = frame.to_geodetic_arrays(x, y)
    np.testing.assert_allclose(lat2, lat, atol=1e-11)
    np.testing.assert_allclose(lon2, lon, atol=1e-11)


@pytest.mark.parametrize(
    ("call", "field"),
    [
        (lambda f: f.to_local(91.0, 0.0), "lat_deg"),
        (lambda f: f.to_local(float("nan"), 0.0), "lat_deg"),
        (lambda f: f.to_local(0.0, -180.5), "lon_deg"),
        (lambda f: f.to_local(0.0, float("inf")), "lon_deg"),
        (lambda f: f.to_geodetic(float("nan"), 0.0), "x_east_m"),
        (lambda f: f.to_local_arrays(np.array([0.0, 95.0]), np.array([0.0, 0.0])),
         "lat_deg[1]"),
        (lambda f: LocalFrame(0.0, 200.0), "lon_deg"),
        (lambda f: LocalFrame(-90.5, 0.0), "lat_deg"),
    ],
)
def test_bad_input_names_the_field(call: Callable[[LocalFrame], object], field: str) -> None:
    frame = LocalFrame(10.0, 10.0)
    with pytest.raises(ValueError, match=re.escape(field)):
        call(frame)



def test_single_points_are_pymap3ds_conversions() -> None:
    """The float code for single points follows pymap3d operation by operation."""
    rng = np.random.default_rng(11)
    for _ in range(300):
        frame = LocalFrame(rng.uniform(-80.0, 80.0), rng.uniform(-180.0, 180.0),
                           float(rng.choice([0.0, rng.uniform(-50.0, 500.0)])))
        origin = (frame.lat0_deg, frame.lon0_deg, frame.alt0_m)
        lat = frame.lat0_deg + rng.uniform(-0.2, 0.2)
        lon = float(np.clip(frame.lon0_deg + rng.uniform(-0.2, 0.2), -180.0, 180.0))
        e, n, _ = pymap3d.geodetic2enu(lat, lon, frame.alt0_m, *origin, deg=True)
        assert frame.to_local(lat, lon) == pytest.approx((float(e), float(n)), abs=1e-9)
        x, y = rng.uniform(-20_000.0, 20_000.0, 2)
        lat_ref, lon_ref = frame._surface_point(x, y)  # pymap3d, as the arrays are converted
        got = frame.to_geodetic(x, y)
        assert got == pytest.approx((float(lat_ref), float(lon_ref)), abs=1e-12)

"""Tangent lines, closest points and inside tests, checked against shapely ray casting."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from papf_companion.planning import ObstacleSet, circle_polygon
from papf_companion.planning.angles import wrap_pi, wrap_pi_array


def ray_hits(poly, x: float, y: float, bearing: float, length: float = 1e4) -> bool:
    end = (x + length * math.cos(bearing), y + length * math.sin(bearing))
    return shapely.LineString([(x, y), end]).intersects(poly)


def crescent():
    return circle_polygon(200, 0, 60).difference(circle_polygon(170, 0, 55))


def test_circle_tangents_match_the_analytic_ones() -> None:
    obs = ObstacleSet([circle_polygon(100.0, 50.0, 30.0, vertices=1024)])
    q = obs.query(0.0, 0.0)
    r = math.hypot(100, 50)
    centre = math.atan2(50, 100)
    half = math.asin(30 / r)
    assert q.tangent_lo_rad[0] == pytest.approx(centre - half, abs=1e-4)
    assert q.tangent_hi_rad[0] == pytest.approx(centre + half, abs=1e-4)


def test_square_tangents_are_its_corners() -> None:
    obs = ObstacleSet([shapely.box(10, -5, 20, 5)])
    q = obs.query(0.0, 0.0)
    assert q.tangent_lo_rad[0] == pytest.approx(math.atan2(-5, 10))
    assert q.tangent_hi_rad[0] == pytest.approx(math.atan2(5, 10))


def test_tangents_across_the_wrap_are_continuous() -> None:
    """An obstacle due west straddles +/- pi: the bisector must still point west."""
    obs = ObstacleSet([circle_polygon(-100.0, 0.0, 20.0)])
    q = obs.query(0.0, 0.0)
    bisector = 0.5 * (q.tangent_lo_rad[0] + q.tangent_hi_rad[0])
    assert abs(wrap_pi(bisector - math.pi)) < 1e-6
    assert 0 < q.tangent_hi_rad[0] - q.tangent_lo_rad[0] < math.pi


def test_inside_a_crescent_bay_the_outline_wraps_more_than_pi() -> None:
    obs = ObstacleSet([crescent()])
    q = obs.query(190.0, 0.0)  # deep in the bay, outside the obstacle
    assert not q.inside[0]
    extent = q.tangent_hi_rad[0] - q.tangent_lo_rad[0]
    assert math.pi < extent < 2 * math.pi
    bisector = 0.5 * (q.tangent_lo_rad[0] + q.tangent_hi_rad[0])
    assert abs(wrap_pi(bisector)) < 1e-6  # toward the back of the crescent, east
    # Every ray inside the extent hits the crescent; just outside it, none does.
    poly = obs.polygons[0]
    for b in np.linspace(q.tangent_lo_rad[0] + 1e-3, q.tangent_hi_rad[0] - 1e-3, 50):
        assert ray_hits(poly, 190.0, 0.0, b)
    assert not ray_hits(poly, 190.0, 0.0, q.tangent_lo_rad[0] - 1e-3)
    assert not ray_hits(poly, 190.0, 0.0, q.tangent_hi_rad[0] + 1e-3)


@st.composite
def star_polygons(draw):
    n = draw(st.integers(3, 24))
    radii = draw(st.lists(st.floats(2.0, 30.0), min_size=n, max_size=n))
    cx = draw(st.floats(-200, 200))
    cy = draw(st.floats(-200, 200))
    angles = np.linspace(0, 2 * math.pi, n, endpoint=False)
    coords = [
        (cx + r * math.cos(a), cy + r * math.sin(a)) for r, a in zip(radii, angles, strict=True)
    ]
    return shapely.Polygon(coords)


@settings(max_examples=150, deadline=None)
@given(star_polygons(), st.floats(-300, 300), st.floats(-300, 300))
def test_tangents_bound_exactly_the_rays_that_hit(poly, x: float, y: float) -> None:
    assume(poly.is_valid)
    assume(poly.exterior.distance(shapely.Point(x, y)) > 0.5)
    assume(not poly.contains(shapely.Point(x, y)))
    obs = ObstacleSet([poly])
    q = obs.query(x, y)
    lo, hi = q.tangent_lo_rad[0], q.tangent_hi_rad[0]
    assert 0.0 < hi - lo < 2 * math.pi
    assert not ray_hits(poly, x, y, lo - 1e-3)
    assert not ray_hits(poly, x, y, hi + 1e-3)
    assert ray_hits(poly, x, y, 0.5 * (lo + hi)) or hi - lo > math.pi  # concave: may miss
    for v in np.asarray(poly.exterior.coords)[:-1]:
        b = math.atan2(v[1] - y, v[0] - x)
        # each vertex bearing lies in [lo, hi] up to whole turns
        k = math.floor((b - lo + 1e-9) / (2 * math.pi))
        assert lo - 1e-9 <= b - 2 * math.pi * k <= hi + 1e-9


@settings(max_examples=150, deadline=None)
@given(star_polygons(), st.floats(-300, 300), st.floats(-300, 300))
def test_closest_point_and_inside_agree_with_shapely(poly, x: float, y: float) -> None:
    assume(poly.is_valid)
    obs = ObstacleSet([poly])
    q = obs.query(x, y)
    p = shapely.Point(x, y)
    assert q.clearance_m[0] == pytest.approx(poly.exterior.distance(p), abs=1e-9)
    assert bool(q.inside[0]) == poly.intersects(p)
    assert poly.exterior.distance(shapely.Point(*q.closest_xy_m[0])) < 1e-7


@given(st.floats(-1e4, 1e4))
def test_wrap_pi_range_and_identity(a: float) -> None:
    w = wrap_pi(a)
    assert -math.pi < w <= math.pi
    assert math.cos(w) == pytest.approx(math.cos(a), abs=1e-9)
    assert math.sin(w) == pytest.approx(math.sin(a), abs=1e-9)
    v = float(wrap_pi_array(np.array([a]))[0])
    assert -math.pi < v <= math.pi
    assert abs(wrap_pi(v - w)) < 1e-9


def test_invalid_polygon_is_rejected_with_its_name() -> None:
    bowtie = shapely.Polygon([(0, 0), (10, 10), (10, 0), (0, 10)])
    with pytest.raises(ValueError, match=r"'reef'.*not a valid polygon"):
        ObstacleSet([bowtie], ["reef"])


def test_a_set_built_from_valid_polygons_answers_as_a_checked_one() -> None:
    """`from_valid` (the moving footprints' constructor: no checks, not prepared, vertices
    from the corners given) queries exactly as the checking constructor's set."""
    from papf_companion.planning.footprints import footprint_corners, keep_out_polygons

    rng = np.random.default_rng(5)
    for _ in range(100):
        n = int(rng.integers(1, 6))
        corners = np.stack([footprint_corners(
            *rng.uniform(-200.0, 200.0, 2), None if rng.random() < 0.2 else rng.uniform(-4, 4),
            *rng.uniform(2.0, 40.0, 2), rng.uniform(0.0, 15.0)) for _ in range(n)])
        names = [f"c{i}" for i in range(n)]
        rects = list(shapely.polygons(corners))
        hulls = keep_out_polygons(corners, rng.uniform(-100.0, 100.0, (n, 2)))
        for checked, fast in ((ObstacleSet(rects, names), ObstacleSet.from_valid(rects, names,
                                                                                 corners)),
                              (ObstacleSet(hulls, names), ObstacleSet.from_valid(hulls, names))):
            assert fast.names == checked.names
            for x, y in rng.uniform(-300.0, 300.0, (20, 2)):
                for got, want in zip(fast.query_arrays(x, y), checked.query_arrays(x, y),
                                     strict=True):
                    assert got.dtype == want.dtype and np.array_equal(got, want)

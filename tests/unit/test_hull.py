"""The own hull: placed from the antenna fix, and hull-to-hull clearance and CPA checked
against brute-force sampling of the same motion."""

from __future__ import annotations

import math

import numpy as np
import pytest
from shapely.geometry import Point

from papf_companion.hull import (
    Hull,
    contact_outline,
    hull_centre,
    hull_clearances_m,
    hull_cpa,
    own_outline,
    rectangle_outline,
)
from papf_companion.planning import circle_polygon


def test_the_antenna_offset_places_the_hull() -> None:
    # antenna 0.8 m aft of centre and 0.2 m to starboard, heading north (ENU pi/2)
    hull = Hull(length_m=2.0, beam_m=1.0, antenna_forward_m=-0.8, antenna_starboard_m=0.2)
    cx, cy = hull_centre(10.0, 20.0, math.pi / 2, hull)
    assert (cx, cy) == pytest.approx((9.8, 20.8))  # centre ahead (north), to port (west)
    outline = own_outline(10.0, 20.0, math.pi / 2, hull)
    assert outline.bounds == pytest.approx((9.3, 19.8, 10.3, 21.8))
    assert outline.covers(Point(10.0, 20.0))  # the antenna is on the hull


@pytest.mark.parametrize("kwargs, words", [
    ({"length_m": 0.0}, "> 0"),
    ({"beam_m": math.nan}, "finite"),
    ({"antenna_forward_m": 1.5}, "on the hull"),
    ({"antenna_starboard_m": -0.6}, "on the hull"),
])
def test_a_hull_that_cannot_be_is_refused(kwargs: dict, words: str) -> None:
    with pytest.raises(ValueError, match=words):
        Hull(**kwargs)


def test_clearance_is_measured_from_the_outline() -> None:
    hull = Hull(length_m=4.0, beam_m=2.0)
    outline = own_outline(0.0, 0.0, 0.0, hull)  # heading east: bow at x = 2
    rocks = [circle_polygon(12.0, 0.0, 5.0), circle_polygon(0.0, -30.0, 5.0)]
    got = hull_clearances_m(outline, rocks)
    assert got[0] == pytest.approx(12.0 - 5.0 - 2.0, abs=0.02)
    assert got[1] == pytest.approx(30.0 - 5.0 - 1.0, abs=0.02)
    assert hull_clearances_m(outline, []).shape == (0,)


def sampled_cpa(a, va, b, vb, horizon_s: float, dt_s: float = 0.01) -> tuple[float, float]:
    """Brute force: the hulls' distance at every dt over the horizon."""
    best = (math.inf, 0.0)
    for t in np.arange(0.0, horizon_s + dt_s, dt_s):
        from shapely.affinity import translate
        d = translate(a, va[0] * t, va[1] * t).distance(translate(b, vb[0] * t, vb[1] * t))
        if d < best[0] - 1e-12:
            best = (d, float(t))
    return best


@pytest.mark.parametrize("case", [
    # crossing: other from the north heading south, passes ahead of us
    ((0.0, 0.0, 0.0), (2.0, 0.0), (40.0, 30.0, -math.pi / 2), (0.0, -1.5)),
    # overtaking on a parallel course, 6 m abeam
    ((0.0, 0.0, 0.0), (3.0, 0.0), (20.0, 6.0, 0.0), (1.0, 0.0)),
    # opening: already past
    ((0.0, 0.0, 0.0), (2.0, 0.0), (-30.0, 5.0, math.pi), (-2.0, 0.0)),
])
def test_hull_cpa_agrees_with_sampling_the_motion(case) -> None:
    (ox, oy, oh), ov, (tx, ty, th), tv = case
    own = own_outline(ox, oy, oh, Hull(2.0, 1.0, -0.5, 0.0))
    other = contact_outline(tx, ty, th, 12.0, 4.0)
    cpa, tcpa = hull_cpa(own, ov, other, tv, horizon_s=60.0)
    want_cpa, want_t = sampled_cpa(own, ov, other, tv, 60.0)
    assert cpa == pytest.approx(want_cpa, abs=1e-3)
    if want_cpa > 1e-6:
        assert tcpa == pytest.approx(want_t, abs=0.02)


def test_a_collision_course_gives_zero_and_the_time_of_first_contact() -> None:
    own = rectangle_outline(0.0, 0.0, 0.0, 2.0, 1.0)
    other = rectangle_outline(50.0, 0.0, math.pi, 10.0, 3.0)
    cpa, tcpa = hull_cpa(own, (2.0, 0.0), other, (-3.0, 0.0))
    # bows meet when the 50 m centre gap has closed to 1 + 5 = 6 m at 5 m/s
    assert cpa == 0.0 and tcpa == pytest.approx(44.0 / 5.0)
    assert hull_cpa(own, (1.0, 0.0), own, (1.0, 0.0)) == (0.0, 0.0)  # already touching
    apart = rectangle_outline(0.0, 10.0, 0.0, 2.0, 1.0)
    assert hull_cpa(own, (1.0, 1.0), apart, (1.0, 1.0)) == pytest.approx((9.0, 0.0))


def test_unknown_orientation_covers_the_hull_at_any_heading() -> None:
    disc = contact_outline(0.0, 0.0, None, 10.0, 4.0)
    for h in np.linspace(0.0, math.pi, 7):
        assert disc.covers(rectangle_outline(0.0, 0.0, float(h), 10.0, 4.0))


def test_hull_cpa_refuses_bad_input() -> None:
    own = rectangle_outline(0.0, 0.0, 0.0, 2.0, 1.0)
    with pytest.raises(ValueError, match="horizon_s"):
        hull_cpa(own, (0.0, 0.0), own, (1.0, 0.0), horizon_s=0.0)
    with pytest.raises(ValueError, match="other_v_mps"):
        hull_cpa(own, (0.0, 0.0), own, (math.nan, 0.0))

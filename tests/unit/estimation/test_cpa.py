"""CPA/TCPA against a brute-force scan of the range over time (hypothesis), and edge cases."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from papf_companion.estimation.cpa import cpa_tcpa

# Millimetres and micrometres per second: fine enough for any boat, coarse enough that
# neither side's arithmetic underflows (a relative speed of 1e-240 m/s meets its CPA after
# 1e240 s, which no float scan can find).
coord = st.floats(-5000.0, 5000.0, allow_nan=False).map(lambda v: round(v, 3))
speed = st.floats(-30.0, 30.0, allow_nan=False).map(lambda v: round(v, 6))
pair_xy = st.tuples(coord, coord)
pair_v = st.tuples(speed, speed)


def scan(own: tuple[float, float], own_v: tuple[float, float], other: tuple[float, float],
         other_v: tuple[float, float]) -> tuple[float, float, float]:
    """(min range, time of it, grid step) over a time window that must contain the CPA."""
    rel = np.subtract(other, own)
    w = np.subtract(other_v, own_v)
    w_norm = float(np.hypot(*w))
    # t* <= |r| / |w|: the CPA lies inside this window whatever the geometry.
    horizon = 1.5 * float(np.hypot(*rel)) / w_norm + 1.0 if w_norm > 0.0 else 1.0
    t = np.linspace(0.0, horizon, 20001)
    d = np.hypot(rel[0] + w[0] * t, rel[1] + w[1] * t)
    i = int(np.argmin(d))
    return float(d[i]), float(t[i]), float(t[1] - t[0])


@settings(max_examples=300, deadline=None)
@given(pair_xy, pair_v, pair_xy, pair_v)
def test_matches_a_brute_force_scan(own: tuple[float, float], own_v: tuple[float, float],
                                    other: tuple[float, float],
                                    other_v: tuple[float, float]) -> None:
    cpa, tcpa = cpa_tcpa(own, own_v, other, other_v)
    d_min, t_min, step = scan(own, own_v, other, other_v)
    w = math.hypot(other_v[0] - own_v[0], other_v[1] - own_v[1])
    range_now = math.hypot(other[0] - own[0], other[1] - own[1])
    tol = w * step + 1e-6 * (1.0 + range_now)
    assert cpa <= d_min + 1e-6 * (1.0 + range_now)  # never more optimistic than the scan
    assert d_min <= cpa + tol
    if tcpa > 0.0:
        assert abs(tcpa - t_min) <= step + 1e-6 * (1.0 + tcpa)
    else:  # diverging (or constant range): the closest is now
        assert cpa == pytest.approx(range_now, abs=1e-9 * (1.0 + range_now))
        assert range_now <= d_min + 1e-6 * (1.0 + range_now)


def test_head_on() -> None:
    cpa, tcpa = cpa_tcpa((0.0, 0.0), (0.0, 2.0), (0.0, 1000.0), (0.0, -3.0))
    assert cpa == pytest.approx(0.0, abs=1e-9) and tcpa == pytest.approx(200.0)


def test_crossing_with_offset() -> None:
    # Own north at 2 m/s; the other west at 2 m/s, starting 100 m east and 110 m north.
    cpa, tcpa = cpa_tcpa((0.0, 0.0), (0.0, 2.0), (100.0, 110.0), (-2.0, 0.0))
    # Relative motion (-2, -2) from (100, 110): closest to the origin at t = 52.5 s.
    assert tcpa == pytest.approx(52.5)
    assert cpa == pytest.approx(10.0 / math.sqrt(2.0))


def test_diverging_reports_the_current_range() -> None:
    cpa, tcpa = cpa_tcpa((0.0, 0.0), (0.0, -1.0), (30.0, 40.0), (1.0, 1.0))
    assert tcpa < 0.0 and cpa == pytest.approx(50.0)


def test_parallel_equal_velocity() -> None:
    cpa, tcpa = cpa_tcpa((0.0, 0.0), (3.0, 1.0), (-6.0, 8.0), (3.0, 1.0))
    assert (cpa, tcpa) == (10.0, 0.0)


@pytest.mark.parametrize("bad", [(math.nan, 0.0), (0.0,), "xy", None])
def test_bad_input_names_the_argument(bad: object) -> None:
    with pytest.raises(ValueError, match="other_v_mps"):
        cpa_tcpa((0.0, 0.0), (0.0, 0.0), (1.0, 1.0), bad)  # type: ignore[arg-type]

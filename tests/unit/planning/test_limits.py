"""Angle limit (eqs 5-7) and velocity adjustment (Algorithm 1)."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from papf_companion.planning import PlannerParams, Variant
from papf_companion.planning.limits import (
    SpeedBand,
    angle_limit,
    ideal_turn,
    speed_band,
    velocity_adjustment,
)


@given(st.floats(-math.pi, math.pi), st.floats(1e-4, 1.0))
def test_angle_limit_saturates_and_passes_small_turns(turn: float, limit: float) -> None:
    out = angle_limit(turn, limit)
    assert abs(out) <= limit
    if abs(turn) <= limit:
        assert out == turn
    else:
        assert out == math.copysign(limit, turn)


def test_ideal_turn_takes_the_short_way_round() -> None:
    assert ideal_turn(math.radians(170), math.radians(-170)) == pytest.approx(math.radians(-20))
    assert ideal_turn(math.radians(-170), math.radians(170)) == pytest.approx(math.radians(20))


def test_limit_comes_from_turn_rate_and_dt() -> None:
    p = PlannerParams(turn_rate_max_radps=math.radians(15), dt_s=0.5)
    assert p.max_turn_per_step_rad == pytest.approx(math.radians(7.5))


@pytest.mark.parametrize(
    ("turn_deg", "band"),
    [
        (0, SpeedBand.ACCELERATE),
        (5, SpeedBand.ACCELERATE),
        (5.01, SpeedBand.REGRESS),
        (-30, SpeedBand.REGRESS),
        (30.01, SpeedBand.DECELERATE),
        (180, SpeedBand.DECELERATE),
    ],
)
def test_speed_bands_at_their_edges(turn_deg: float, band: SpeedBand) -> None:
    assert speed_band(math.radians(turn_deg), math.radians(5), math.radians(30)) is band


def test_velocity_adjustment_respects_accel_and_decel_limits() -> None:
    args = dict(v_min_mps=1.0, v_c_mps=2.0, v_max_mps=3.0, accel_mps2=0.5, decel_mps2=1.0, dt_s=0.2)
    assert velocity_adjustment(2.0, SpeedBand.ACCELERATE, **args) == pytest.approx(2.1)
    assert velocity_adjustment(2.95, SpeedBand.ACCELERATE, **args) == pytest.approx(3.0)
    assert velocity_adjustment(3.0, SpeedBand.REGRESS, **args) == pytest.approx(2.8)
    assert velocity_adjustment(1.5, SpeedBand.REGRESS, **args) == pytest.approx(1.6)
    assert velocity_adjustment(2.0, SpeedBand.DECELERATE, **args) == pytest.approx(1.8)
    assert velocity_adjustment(1.1, SpeedBand.DECELERATE, **args) == pytest.approx(1.0)
    assert velocity_adjustment(0.5, SpeedBand.DECELERATE, **args) == pytest.approx(0.6)


def test_variants_are_switches_of_one_planner() -> None:
    assert PlannerParams.for_variant("tapf").variant is Variant.TAPF
    p = PlannerParams.for_variant(Variant.AL_VA, k_rep=10.0)
    assert (p.angle_limit, p.velocity_adjustment, p.predictive) == (True, True, False)
    assert p.k_rep == 10.0
    assert PlannerParams().variant is Variant.PAPF


@pytest.mark.parametrize(
    ("field", "value", "match"),
    [
        ("dt_s", 0.0, "dt_s must be > 0"),
        ("k_att", math.nan, "k_att must be finite"),
        ("k_rep", -1.0, "k_rep must be >= 0"),
        ("min_speed_mps", 5.0, "min_speed_mps <="),
        ("rep_goal_exponent", 50.0, "rep_goal_exponent must be <= 4"),
    ],
)
def test_bad_parameters_name_the_field(field: str, value: float, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        PlannerParams(**{field: value})

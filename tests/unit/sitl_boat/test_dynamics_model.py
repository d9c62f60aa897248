"""The pure dynamics: speed, acceleration and turn-rate limits, turning, drift."""

from __future__ import annotations

import math

import pytest

from sitl_boat.dynamics import CALM, Actuators, BoatParams, BoatState, EnvironmentSample, step

DT = 0.02
P = BoatParams()


def run(actuators: Actuators, seconds: float, state: BoatState | None = None,
        env: EnvironmentSample = CALM, params: BoatParams = P) -> list[BoatState]:
    s = state if state is not None else BoatState()
    out = []
    for _ in range(round(seconds / DT)):
        s = step(s, actuators, env, params, DT)
        out.append(s)
    return out


def test_full_throttle_reaches_but_never_exceeds_top_speed() -> None:
    states = run(Actuators(1.0, 0.0), 40.0)
    speeds = [s.surge_mps for s in states]
    assert max(speeds) <= P.top_speed_mps + 1e-9
    assert speeds[-1] == pytest.approx(P.top_speed_mps, abs=0.03)


def test_acceleration_is_limited() -> None:
    states = run(Actuators(1.0, 0.0), 10.0)
    prev = 0.0
    for s in states:
        assert (s.surge_mps - prev) / DT <= P.max_accel_mps2 + 1e-9
        prev = s.surge_mps
    assert P.max_accel_mps2 <= 1.0


def test_full_reverse_from_top_speed_decelerates_within_limit() -> None:
    s0 = BoatState(surge_mps=P.top_speed_mps, vel_north_mps=P.top_speed_mps)
    states = run(Actuators(-1.0, 0.0), 30.0, s0)
    prev = s0.surge_mps
    for s in states:
        assert abs(s.surge_mps - prev) / DT <= P.max_accel_mps2 + 1e-9
        prev = s.surge_mps
    # Reverse thrust is weaker: astern top speed is below the ahead one.
    assert states[-1].surge_mps == pytest.approx(-P.reverse_top_speed_mps, abs=0.05)
    assert P.reverse_top_speed_mps < 0.8 * P.top_speed_mps


def test_no_turning_at_zero_speed() -> None:
    states = run(Actuators(0.0, 1.0), 5.0)
    assert states[-1].heading_rad == 0.0
    assert states[-1].yaw_rate_radps == 0.0


def test_turn_rate_limit_and_direction() -> None:
    s0 = BoatState(surge_mps=P.top_speed_mps, vel_north_mps=P.top_speed_mps)
    states = run(Actuators(1.0, 1.0), 10.0, s0)
    rates = [s.yaw_rate_radps for s in states]
    assert max(rates) <= P.max_turn_rate_radps + 1e-12
    assert rates[-1] == pytest.approx(P.max_turn_rate_radps, rel=0.01)
    left = run(Actuators(1.0, -1.0), 5.0, s0)
    assert left[-1].yaw_rate_radps < 0.0  # negative steering turns anticlockwise


def test_steady_turn_radius_is_plausible_and_drift_is_small() -> None:
    s0 = BoatState(surge_mps=2.0, vel_north_mps=2.0)
    states = run(Actuators(0.5, 1.0), 30.0, s0)
    last = states[-1]
    radius = last.speed_mps / abs(last.yaw_rate_radps)
    assert 2.0 <= radius <= 20.0
    # The hull skids outward a little: sway to port in a starboard turn, under 10 % of surge.
    assert last.sway_mps < 0.0
    assert abs(last.sway_mps) < 0.1 * last.surge_mps
    # Path radius from the swept circle agrees with speed / rate.
    xs = [s.x_east_m for s in states[-400:]]
    assert (max(xs) - min(xs)) / 2 == pytest.approx(radius, rel=0.1)


def test_current_drifts_a_stopped_boat() -> None:
    env = EnvironmentSample(current_east_mps=0.5, current_north_mps=-0.2)
    states = run(Actuators(0.0, 0.0), 10.0, env=env)
    assert states[-1].x_east_m == pytest.approx(5.0, rel=1e-6)
    assert states[-1].y_north_m == pytest.approx(-2.0, rel=1e-6)
    assert states[-1].surge_mps == 0.0


def test_wind_drift_is_a_small_fraction_of_wind() -> None:
    env = EnvironmentSample(wind_east_mps=10.0)
    states = run(Actuators(0.0, 0.0), 10.0, env=env)
    assert states[-1].vel_east_mps == pytest.approx(10.0 * P.wind_drift_coeff)


def test_heading_is_wrapped_and_course_follows_velocity() -> None:
    s0 = BoatState(heading_rad=0.01, surge_mps=2.0, vel_north_mps=2.0)
    states = run(Actuators(0.5, -1.0), 3.0, s0)
    assert all(0.0 <= s.heading_rad < 2 * math.pi for s in states)
    assert states[-1].heading_rad > math.pi  # went through north anticlockwise
    s = states[-1]
    expected = math.atan2(s.vel_east_mps, s.vel_north_mps) % (2 * math.pi)
    assert s.course_rad == pytest.approx(expected)


def test_step_is_pure() -> None:
    s0 = BoatState(surge_mps=1.0, vel_north_mps=1.0)
    a = step(s0, Actuators(0.7, 0.3), CALM, P, DT)
    b = step(s0, Actuators(0.7, 0.3), CALM, P, DT)
    assert a == b
    assert s0 == BoatState(surge_mps=1.0, vel_north_mps=1.0)


def test_bad_params_are_rejected() -> None:
    with pytest.raises(ValueError, match="top_speed_mps"):
        BoatParams(top_speed_mps=0.0)
    with pytest.raises(ValueError, match="reverse_thrust_ratio"):
        BoatParams(reverse_thrust_ratio=1.5)

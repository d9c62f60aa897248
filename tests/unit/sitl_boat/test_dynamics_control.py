"""The heading, turn-rate and speed controllers against the dynamics."""

from __future__ import annotations

import itertools
import math

import pytest

from sitl_boat.control import Actuators, Controller, ControlTarget, sqrt_controller, wrap_pi
from sitl_boat.dynamics import CALM, BoatParams, BoatState, EnvironmentSample, step

DT = 0.02
P = BoatParams()


def simulate(target: ControlTarget, seconds: float, state: BoatState,
             env: EnvironmentSample = CALM) -> tuple[list[BoatState], Controller]:
    ctl = Controller(P)
    out = []
    s = state
    for _ in range(round(seconds / DT)):
        s = step(s, ctl.update(target, s, DT), env, P, DT)
        out.append(s)
    return out, ctl


def cruising(speed: float = 2.0, heading: float = 0.0) -> BoatState:
    return BoatState(heading_rad=heading, surge_mps=speed, vel_east_mps=speed * math.sin(heading),
                     vel_north_mps=speed * math.cos(heading))


@pytest.mark.parametrize("step_deg", [30.0, 90.0, -135.0])
def test_heading_step_settles_without_large_overshoot(step_deg: float) -> None:
    goal = math.radians(step_deg) % (2 * math.pi)
    states, _ = simulate(ControlTarget("heading", heading_rad=goal, speed_mps=2.0), 20.0,
                         cruising())
    errors = [math.degrees(wrap_pi(s.heading_rad - goal)) for s in states]
    sign = math.copysign(1.0, step_deg)
    overshoot = max(sign * e for e in errors)  # degrees past the goal in the turn direction
    assert overshoot < 3.0
    settle_s = 4.0 + abs(step_deg) / 31.5  # turn at ~90 % of 35 deg/s, then settle
    settled = [abs(e) for e in errors[round(settle_s / DT):]]
    assert max(settled) < 1.0


def test_heading_target_turns_the_short_way() -> None:
    states, _ = simulate(ControlTarget("heading", heading_rad=math.radians(350), speed_mps=2.0),
                         1.0, cruising(heading=math.radians(10)))
    assert states[-1].yaw_rate_radps < 0.0


def test_speed_tracking() -> None:
    states, _ = simulate(ControlTarget("heading", heading_rad=0.0, speed_mps=1.5), 30.0,
                         BoatState())
    speeds = [s.speed_mps for s in states]
    assert max(speeds) < 1.5 * 1.05
    assert speeds[-1] == pytest.approx(1.5, abs=0.02)
    # accel-limited target: never faster than the hull's limit
    assert all((b - a) / DT <= P.max_accel_mps2 + 1e-9 for a, b in itertools.pairwise(speeds))


def test_speed_holds_against_a_head_current() -> None:
    env = EnvironmentSample(current_north_mps=-0.5)
    states, _ = simulate(ControlTarget("heading", heading_rad=0.0, speed_mps=1.5), 60.0,
                         BoatState(), env)
    assert states[-1].vel_north_mps == pytest.approx(1.5, abs=0.05)


def test_reverse_speed_target_goes_astern() -> None:
    states, _ = simulate(ControlTarget("heading", heading_rad=0.0, speed_mps=-0.8), 20.0,
                         BoatState())
    assert states[-1].surge_mps == pytest.approx(-0.8, abs=0.05)
    assert abs(wrap_pi(states[-1].heading_rad)) < math.radians(2.0)


def test_turn_rate_target_is_tracked() -> None:
    rate = math.radians(15.0)
    states, _ = simulate(ControlTarget("turn_rate", turn_rate_radps=rate, speed_mps=2.0), 8.0,
                         cruising())
    assert states[-1].yaw_rate_radps == pytest.approx(rate, abs=math.radians(0.5))


def test_turn_rate_target_is_limited() -> None:
    states, _ = simulate(ControlTarget("turn_rate", turn_rate_radps=5.0, speed_mps=2.0), 5.0,
                         cruising())
    assert states[-1].yaw_rate_radps <= P.max_turn_rate_radps + 1e-9


def test_stop_and_manual() -> None:
    ctl = Controller(P)
    assert ctl.update(ControlTarget("stop"), cruising(), DT) == Actuators(0.0, 0.0)
    out = ctl.update(ControlTarget("manual", throttle=2.0, steering=-0.4), cruising(), DT)
    assert out == Actuators(1.0, -0.4)


def test_sqrt_controller_is_linear_then_sqrt() -> None:
    assert sqrt_controller(0.01, 2.0, 1.0) == pytest.approx(0.02)
    far = sqrt_controller(3.0, 2.0, 1.0)
    assert far == pytest.approx(math.sqrt(2.0 * (3.0 - 0.125)))
    assert sqrt_controller(-3.0, 2.0, 1.0) == pytest.approx(-far)


def test_wrap_pi() -> None:
    assert wrap_pi(math.pi) == pytest.approx(math.pi)
    assert wrap_pi(-math.pi) == pytest.approx(math.pi)
    assert wrap_pi(3 * math.pi / 2) == pytest.approx(-math.pi / 2)

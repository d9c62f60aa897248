"""Low-level controllers: a ControlTarget in, normalised Actuators out.

Shaped like ArduRover's attitude controller (AR_AttitudeControl) so that the simulated boat
answers guided targets the way a tuned Rover does:

* heading: wrapped heading error -> desired turn rate through a square-root controller (linear
  near the target, limited by a turn-rate acceleration further out, so large steps arrive
  without overshoot), capped by the maximum turn rate and a lateral-acceleration limit;
* turn rate: feed-forward from the plant gain plus PI on the rate error -> steering;
* speed: an acceleration-limited speed target, feed-forward throttle from the drag model
  (the throttle that holds that speed), plus PI on the speed error -> throttle.

The controller knows the hull's :class:`BoatParams` only to compute its feed-forward terms,
the way a tuned Rover's FF gains encode its own boat.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from sitl_boat.dynamics import Actuators, BoatParams, BoatState

__all__ = ["Actuators", "ControlGains", "ControlTarget", "Controller", "wrap_pi"]

TWO_PI = 2.0 * math.pi


def wrap_pi(angle_rad: float) -> float:
    """Wrap an angle difference to (-pi, pi]."""
    a = math.fmod(angle_rad, TWO_PI)
    if a > math.pi:
        a -= TWO_PI
    elif a <= -math.pi:
        a += TWO_PI
    return a


@dataclass(frozen=True, slots=True)
class ControlTarget:
    """What the autopilot wants the hull to do this instant."""

    kind: Literal["stop", "heading", "turn_rate", "manual"]
    heading_rad: float = 0.0
    """NED compass heading target (kind == "heading")."""
    turn_rate_radps: float = 0.0
    """Turn-rate target (kind == "turn_rate"), positive = clockwise."""
    speed_mps: float = 0.0
    """Signed speed target; negative = astern (heading / turn_rate kinds)."""
    throttle: float = 0.0
    """[-1, 1] (kind == "manual")."""
    steering: float = 0.0
    """[-1, 1] (kind == "manual")."""


STOP = ControlTarget(kind="stop")


@dataclass(frozen=True, slots=True)
class ControlGains:
    """Controller tuning; names follow the matching ArduRover ATC_* parameters."""

    heading_p_per_s: float = 2.0
    """ATC_STR_ANG_P: desired turn rate per radian of heading error."""
    turn_accel_max_radps2: float = math.radians(45.0)
    """ATC_STR_ACC_MAX: turn-rate acceleration used by the heading square-root controller."""
    turn_rate_max_radps: float | None = None
    """ATC_STR_RAT_MAX; None = 90 % of the hull's maximum, so the rate loop keeps authority."""
    lateral_accel_max_mps2: float = 2.0
    """TURN_MAX_G * g: caps the turn rate at speed (r <= a_lat / |u|)."""
    rate_p: float = 2.0
    """Turn-rate P, as a multiple of the plant's inverse gain (dimensionless)."""
    rate_i_per_s: float = 0.3
    """Turn-rate I, as a multiple of the plant's inverse gain per second."""
    rate_i_max: float = 0.3
    """Steering authority of the turn-rate integrator."""
    rate_i_window_radps: float = math.radians(5.0)
    """The turn-rate integrator runs only while |rate error| is below this."""
    min_steer_effectiveness: float = 0.2
    """Floor on g(u) in the feed-forward so a slow boat does not get infinite steering."""
    speed_p_per_mps: float = 0.6
    """ATC_SPEED_P: throttle per m/s of speed error."""
    speed_i_per_mps_s: float = 0.4
    """ATC_SPEED_I: throttle per m/s of speed error per second."""
    speed_i_max: float = 0.3
    """Throttle authority of the speed integrator."""
    speed_i_window_mps: float = 0.2
    """The speed integrator runs only while |speed error| is below this."""
    speed_accel_max_mps2: float | None = None
    """ATC_ACCEL_MAX: ramp limit for the speed target; None = 0.8 x the hull's acceleration."""


def sqrt_controller(error: float, p: float, accel_max: float) -> float:
    """ArduPilot's sqrt_controller: P near zero, sqrt(2*a*e) far out so it can stop in time."""
    if accel_max <= 0.0 or p <= 0.0:
        return error * p
    linear_dist = accel_max / (p * p)
    if error > linear_dist:
        return math.sqrt(2.0 * accel_max * (error - 0.5 * linear_dist))
    if error < -linear_dist:
        return -math.sqrt(2.0 * accel_max * (-error - 0.5 * linear_dist))
    return error * p


class Controller:
    """Heading / turn-rate / speed controllers with their integrator and ramp state."""

    def __init__(self, boat: BoatParams | None = None, gains: ControlGains | None = None) -> None:
        self.boat = boat if boat is not None else BoatParams()
        self.gains = gains if gains is not None else ControlGains()
        g = self.gains
        self._rate_max = (g.turn_rate_max_radps if g.turn_rate_max_radps is not None
                          else 0.9 * self.boat.max_turn_rate_radps)
        self._speed_accel = (g.speed_accel_max_mps2 if g.speed_accel_max_mps2 is not None
                             else 0.8 * self.boat.max_accel_mps2)
        self.reset()

    def reset(self) -> None:
        """Clear integrators and the speed ramp (on mode changes and stops)."""
        self._rate_i = 0.0
        self._speed_i = 0.0
        self._speed_target: float | None = None
        self.desired_turn_rate_radps = 0.0
        self.desired_speed_mps = 0.0

    def update(self, target: ControlTarget, state: BoatState, dt_s: float) -> Actuators:
        """One control cycle."""
        kind = target.kind
        if kind == "heading":
            err = wrap_pi(target.heading_rad - state.heading_rad)
            g = self.gains
            rate = sqrt_controller(err, g.heading_p_per_s, g.turn_accel_max_radps2)
            # A boat moving astern turns the opposite way for the same steering; the rate
            # controller handles that sign, the heading loop still asks for the nose's rate.
            return self._drive(rate, target.speed_mps, state, dt_s)
        if kind == "turn_rate":
            return self._drive(target.turn_rate_radps, target.speed_mps, state, dt_s)
        if kind == "manual":
            self.reset()
            return Actuators(throttle=_clamp(target.throttle, 1.0),
                             steering=_clamp(target.steering, 1.0))
        self.reset()
        return Actuators(throttle=0.0, steering=0.0)

    def _drive(self, rate_radps: float, speed_mps: float, state: BoatState,
               dt_s: float) -> Actuators:
        # Speed over ground along the heading: what Rover's speed controller measures
        # (GPS/EKF); both loops read it, so it is computed once.
        h = state.heading_rad
        u = state.vel_east_mps * math.sin(h) + state.vel_north_mps * math.cos(h)
        throttle = self._speed(speed_mps, u, dt_s)
        steering = self._turn_rate(rate_radps, speed_mps, u, state.yaw_rate_radps, dt_s)
        return Actuators(throttle, steering)

    def _turn_rate(self, rate_radps: float, speed_mps: float, u: float,
                   yaw_rate_radps: float, dt_s: float) -> float:
        g, boat = self.gains, self.boat
        limit = self._rate_max
        abs_u = abs(u)
        if abs_u > 1e-3:
            limit = min(limit, g.lateral_accel_max_mps2 / abs_u)
        rate = _clamp(rate_radps, limit)
        self.desired_turn_rate_radps = rate
        # Plant: steady r = K * steering * g(u), K = max turn rate, g(u) = clamp(u / u_steer).
        eff = _clamp(u / boat.steer_full_speed_mps, 1.0)
        if abs(eff) < g.min_steer_effectiveness:
            direction = 1.0 if (u if abs_u > 1e-3 else speed_mps) >= 0.0 else -1.0
            eff = direction * g.min_steer_effectiveness
        inv_gain = 1.0 / (boat.max_turn_rate_radps * eff)
        err = rate - yaw_rate_radps
        ff_p = rate * inv_gain + g.rate_p * err * inv_gain
        # Integrate only near the target rate while the output is unsaturated and the hull can
        # turn: the integrator trims small model errors, it must not wind up during transients.
        if abs(ff_p + self._rate_i) < 1.0 and abs_u > 0.1 and abs(err) < g.rate_i_window_radps:
            self._rate_i = _clamp(self._rate_i + g.rate_i_per_s * err * inv_gain * dt_s,
                                  g.rate_i_max)
        return _clamp(ff_p + self._rate_i, 1.0)

    def _speed(self, speed_mps: float, u: float, dt_s: float) -> float:
        g, boat = self.gains, self.boat
        # max(-reverse, min(top, speed)) as comparisons, NaN included (it gives top)
        target = speed_mps if speed_mps < boat.top_speed_mps else boat.top_speed_mps
        if not target > -boat.reverse_top_speed_mps:
            target = -boat.reverse_top_speed_mps
        ramped = self._speed_target if self._speed_target is not None else u
        ramped += _clamp(target - ramped, self._speed_accel * dt_s)
        self._speed_target = ramped
        self.desired_speed_mps = ramped
        err = ramped - u
        ff_p = boat.throttle_for_speed(ramped) + g.speed_p_per_mps * err
        out = ff_p + self._speed_i
        # Integrate only once the ramp has arrived (FF + P carry the transient) and only while
        # the output is unsaturated or the error unwinds it (anti-windup).
        settled = ramped == target and abs(err) < g.speed_i_window_mps
        unwinds = (out >= 1.0 and err < 0.0) or (out <= -1.0 and err > 0.0)
        if settled and (abs(out) < 1.0 or unwinds):
            self._speed_i = _clamp(self._speed_i + g.speed_i_per_mps_s * err * dt_s,
                                   g.speed_i_max)
        return _clamp(ff_p + self._speed_i, 1.0)


def _clamp(value: float, limit: float) -> float:
    return limit if value > limit else (-limit if value < -limit else value)

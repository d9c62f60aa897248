"""Pure 3-DOF surface-vessel dynamics: surge u, sway v, yaw rate r.

One function, :func:`step`, advances a frozen :class:`BoatState` by ``dt_s``; it has no state,
no clock and no randomness, so the world, tests and benchmarks can all call it directly.

Frames: position is local ENU (x east, y north, metres); heading is a NED compass heading
(0 = north, clockwise positive, radians, wrapped to [0, 2*pi)). Body axes: u forward, v to
starboard, r clockwise positive.

Model (per unit mass, see docs/sitl_boat_world.md for the derivation of the coefficients):

    thrust  a_T = throttle * a_max                      (throttle >= 0)
            a_T = throttle * a_max * reverse_ratio      (throttle < 0)
    surge   u_dot = a_T - c1*u - c2*u*|u|,  |u_dot| <= a_max
            c1 = a_max * f_lin / U,  c2 = a_max * (1 - f_lin) / U^2   (so u -> U at full throttle)
    yaw     r_dot = (K * steering * g(u) - r) / T,  |r| <= r_max       (first-order Nomoto)
            g(u) = clamp(u / u_steer, -1, 1)        (no turning at zero speed)
    sway    v_dot = (-k_v * u * r - v) / T_v        (a small outward skid in turns)
    ground  [v_E, v_N] = R(psi) [u, v] + current + k_wind * wind
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

TWO_PI = 2.0 * math.pi


@dataclass(frozen=True, slots=True)
class BoatParams:
    """Physical parameters of the own ship; defaults describe a 2 m electric survey USV."""

    top_speed_mps: float = 3.0
    """Steady forward speed through the water at full throttle."""
    max_accel_mps2: float = 0.8
    """Thrust acceleration at full throttle from rest; also caps |du/dt|."""
    linear_drag_fraction: float = 0.3
    """Share of the drag at top speed that is linear in u (the rest is quadratic)."""
    reverse_thrust_ratio: float = 0.5
    """Reverse thrust as a fraction of forward thrust (propellers are less efficient astern)."""
    max_turn_rate_radps: float = math.radians(35.0)
    """Hard limit on |r|; also the Nomoto gain K (steady turn rate at full steering)."""
    yaw_time_constant_s: float = 0.8
    """Nomoto time constant T."""
    steer_full_speed_mps: float = 1.0
    """Speed at and above which steering is fully effective (g(u) = 1)."""
    sway_drift_coeff_s: float = 0.1
    """k_v: steady sway is -k_v * u * r (m/s per (m/s * rad/s))."""
    sway_time_constant_s: float = 1.0
    """T_v: how quickly sway settles."""
    wind_drift_coeff: float = 0.02
    """Leeway: fraction of the wind velocity added to the velocity over ground."""
    length_m: float = 2.0
    """Hull length (used for the ground-truth hull rectangle)."""
    beam_m: float = 1.0
    """Hull beam (used for the ground-truth hull rectangle)."""
    # Derived coefficients, computed once: the controller and the physics read them every
    # frame, and a frozen instance can never make them stale.
    _c1: float = field(init=False, repr=False, compare=False)
    _c2: float = field(init=False, repr=False, compare=False)
    _step_c2: float = field(init=False, repr=False, compare=False)
    """c2 as :func:`step` computes it: with U * U, which can differ from the property's U ** 2
    in the last bit."""
    _reverse_top_mps: float = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        positive = ("top_speed_mps", "max_accel_mps2", "max_turn_rate_radps",
                    "yaw_time_constant_s", "steer_full_speed_mps", "sway_time_constant_s",
                    "length_m", "beam_m")
        for name in positive:
            value = getattr(self, name)
            if not (value > 0.0 and math.isfinite(value)):
                raise ValueError(f"BoatParams.{name} must be a finite number > 0, got {value!r}")
        for name in ("linear_drag_fraction", "reverse_thrust_ratio"):
            value = getattr(self, name)
            if not 0.0 <= value <= 1.0:
                raise ValueError(f"BoatParams.{name} must be in [0, 1], got {value!r}")
        for name in ("sway_drift_coeff_s", "wind_drift_coeff"):
            value = getattr(self, name)
            if not (value >= 0.0 and math.isfinite(value)):
                raise ValueError(f"BoatParams.{name} must be a finite number >= 0, got {value!r}")
        a_max, f_lin, top = self.max_accel_mps2, self.linear_drag_fraction, self.top_speed_mps
        c1 = a_max * f_lin / top
        c2 = a_max * (1.0 - f_lin) / top ** 2
        a_rev = a_max * self.reverse_thrust_ratio
        reverse = a_rev / c1 if c2 == 0.0 else \
            (-c1 + math.sqrt(c1 * c1 + 4.0 * c2 * a_rev)) / (2.0 * c2)
        object.__setattr__(self, "_c1", c1)
        object.__setattr__(self, "_c2", c2)
        object.__setattr__(self, "_step_c2", a_max * (1.0 - f_lin) / (top * top))
        object.__setattr__(self, "_reverse_top_mps", reverse)

    @property
    def linear_drag_per_s(self) -> float:
        """c1 in u_dot = a_T - c1*u - c2*u*|u|."""
        return self._c1

    @property
    def quadratic_drag_per_m(self) -> float:
        """c2 in u_dot = a_T - c1*u - c2*u*|u|."""
        return self._c2

    @property
    def reverse_top_speed_mps(self) -> float:
        """Steady astern speed at full reverse throttle (positive number)."""
        return self._reverse_top_mps

    def throttle_for_speed(self, speed_mps: float) -> float:
        """Throttle that holds ``speed_mps`` through the water in steady state (the model inverse).

        Used as the speed controller's feed-forward.
        """
        u = speed_mps
        drag = self._c1 * u + self._c2 * u * abs(u)
        thr = drag / self.max_accel_mps2
        if thr < 0.0:
            thr /= self.reverse_thrust_ratio if self.reverse_thrust_ratio > 0.0 else 1.0
        # max(-1.0, min(1.0, thr)) without two builtin calls (NaN still gives 1.0)
        thr = thr if thr < 1.0 else 1.0
        return thr if thr > -1.0 else -1.0


@dataclass(frozen=True, slots=True)
class BoatState:
    """True kinematic state of the own ship."""

    x_east_m: float = 0.0
    y_north_m: float = 0.0
    heading_rad: float = 0.0
    """NED compass heading, [0, 2*pi)."""
    surge_mps: float = 0.0
    """u: forward speed through the water (negative = astern)."""
    sway_mps: float = 0.0
    """v: starboard speed through the water."""
    yaw_rate_radps: float = 0.0
    """r: clockwise positive."""
    vel_east_mps: float = 0.0
    """Velocity over ground, east component (water velocity + current + wind drift)."""
    vel_north_mps: float = 0.0
    """Velocity over ground, north component."""

    @property
    def speed_mps(self) -> float:
        """Speed over ground."""
        return math.hypot(self.vel_east_mps, self.vel_north_mps)

    @property
    def course_rad(self) -> float:
        """Course over ground as a NED compass angle in [0, 2*pi); the heading when stopped."""
        if self.vel_east_mps * self.vel_east_mps + self.vel_north_mps * self.vel_north_mps < 1e-8:
            return self.heading_rad
        return math.atan2(self.vel_east_mps, self.vel_north_mps) % TWO_PI


@dataclass(frozen=True, slots=True)
class Actuators:
    """Normalised actuator demands."""

    throttle: float
    """[-1, 1]; negative = astern."""
    steering: float
    """[-1, 1]; positive = turn right (clockwise)."""


@dataclass(frozen=True, slots=True)
class EnvironmentSample:
    """The environment at one instant, as seen by the hull (velocities in ENU, m/s)."""

    current_east_mps: float = 0.0
    current_north_mps: float = 0.0
    wind_east_mps: float = 0.0
    """Wind velocity the air moves *towards*, east component."""
    wind_north_mps: float = 0.0


CALM = EnvironmentSample()


def _clamp(value: float, limit: float) -> float:
    return limit if value > limit else (-limit if value < -limit else value)


def step(state: BoatState, actuators: Actuators, env: EnvironmentSample, params: BoatParams,
         dt_s: float) -> BoatState:
    """Advance the vessel by ``dt_s`` seconds (semi-implicit Euler: rates first, then pose).

    Pure: the same inputs always give the same output. Stable for dt_s up to about 0.5 s with
    the default parameters; the world uses 0.02 s.
    """
    throttle = _clamp(actuators.throttle, 1.0)
    steering = _clamp(actuators.steering, 1.0)
    a_max = params.max_accel_mps2
    u, v, r = state.surge_mps, state.sway_mps, state.yaw_rate_radps

    # Surge: thrust against linear + quadratic drag, acceleration-limited.
    thrust = throttle * a_max if throttle >= 0.0 else throttle * a_max * params.reverse_thrust_ratio
    c1 = params._c1
    c2 = params._step_c2
    u_dot = _clamp(thrust - c1 * u - c2 * u * abs(u), a_max)
    u_new = u + u_dot * dt_s
    if (u > 0.0 > u_new or u < 0.0 < u_new) and thrust == 0.0:
        u_new = 0.0  # drag alone never reverses the boat
    u_new = min(u_new, params.top_speed_mps)

    # Yaw: first-order Nomoto with speed-dependent steering effectiveness.
    effectiveness = _clamp(u_new / params.steer_full_speed_mps, 1.0)
    r_max = params.max_turn_rate_radps
    r_cmd = r_max * steering * effectiveness
    tau = params.yaw_time_constant_s
    r_new = r_cmd if dt_s >= tau else r + (r_cmd - r) * dt_s / tau
    r_new = _clamp(r_new, r_max)

    # Sway: damped towards a small outward skid proportional to u * r.
    v_target = -params.sway_drift_coeff_s * u_new * r_new
    tv = params.sway_time_constant_s
    v_new = v_target if dt_s >= tv else v + (v_target - v) * dt_s / tv

    # Pose.
    heading = (state.heading_rad + r_new * dt_s) % TWO_PI
    if heading >= TWO_PI:  # -1e-17 % 2pi rounds up to 2pi
        heading = 0.0
    s, c = math.sin(heading), math.cos(heading)
    k_wind = params.wind_drift_coeff
    ve = u_new * s + v_new * c + env.current_east_mps + k_wind * env.wind_east_mps
    vn = u_new * c - v_new * s + env.current_north_mps + k_wind * env.wind_north_mps
    # positional: a frozen dataclass's keyword __init__ costs ~1 us more, every frame
    return BoatState(state.x_east_m + ve * dt_s, state.y_north_m + vn * dt_s, heading, u_new,
                     v_new, r_new, ve, vn)

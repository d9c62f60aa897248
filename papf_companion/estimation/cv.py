"""A constant-velocity Kalman filter in local ENU metres, behind our own types.

Own ship and every contact share this model: state (x, vx, y, vy), random acceleration as
process noise (one 2x2 block per axis) and position (+ optional velocity) measurements. Two
noise models, because the update intervals differ by three orders of magnitude:
- `discrete_accel_noise` (filterpy's `Q_discrete_white_noise`): an acceleration constant over
  each step, right for the own ship's steady 5-10 Hz fixes;
- `continuous_accel_noise` (filterpy's `Q_continuous_white_noise`): white acceleration,
  velocity variance growing linearly with time, right for AIS contacts reporting every 2 s
  to 3 min. (The discrete model there would let a moored vessel's velocity wander by
  accel x 180 s.)
The axes never couple, so the filter is two closed-form (position, velocity) filters
(`axis.RateAxis`): a few float operations a step where filterpy's general matrix code spends
tens of microseconds on small arrays, and the service predicts every contact every cycle and
fuses several samples a message.
The state order is declared once, in `STATE`; the rest of the package asks for named indices.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from papf_companion.estimation.axis import RateAxis

STATE = ("x_m", "vx_mps", "y_m", "vy_mps")
"""Ordered by dimension (each position followed by its rate): `order_by_dim=True` below."""
IX, IVX, IY, IVY = (STATE.index(n) for n in ("x_m", "vx_mps", "y_m", "vy_mps"))
POSITION = (IX, IY)
VELOCITY = (IVX, IVY)


def transition(dt_s: float) -> np.ndarray:
    """F for a constant-velocity step of dt_s, in STATE order."""
    f = np.eye(len(STATE))
    f[IX, IVX] = dt_s
    f[IY, IVY] = dt_s
    return f


AxisNoise = tuple[float, float, float]
"""One axis's Q entries for a step: (position, position-velocity, velocity)."""


def _per_axis(pos_var: float, cross: float, vel_var: float) -> np.ndarray:
    q = np.zeros((len(STATE), len(STATE)))
    for ip, iv in ((IX, IVX), (IY, IVY)):
        q[ip, ip] = pos_var
        q[ip, iv] = q[iv, ip] = cross
        q[iv, iv] = vel_var
    return q


class NoiseModel:
    """dt_s -> Q: `per_axis(dt_s)` one axis's entries (what the filter uses), a call the
    whole 4x4 matrix in STATE order."""

    __slots__ = ("per_axis",)

    def __init__(self, per_axis: Callable[[float], AxisNoise]) -> None:
        self.per_axis = per_axis

    def __call__(self, dt_s: float) -> np.ndarray:
        return _per_axis(*self.per_axis(dt_s))


# The two Q's below are filterpy's Q_discrete_white_noise / Q_continuous_white_noise
# (dim=2, block_size=2, order_by_dim=True) in closed form: filterpy builds them through
# scipy's block_diag (~40 us each), and the service predicts every contact every cycle with a
# dt that never repeats. tests/unit/estimation/test_cv.py checks them against filterpy.
def discrete_accel_noise(accel_std_mps2: float) -> NoiseModel:
    """Q for an acceleration constant over each step, 1 sigma per axis."""
    var = accel_std_mps2**2

    def q(dt_s: float) -> AxisNoise:
        dt2 = dt_s * dt_s
        return 0.25 * dt2 * dt2 * var, 0.5 * dt2 * dt_s * var, dt2 * var

    return NoiseModel(q)


def continuous_accel_noise(accel_psd_m2ps3: float) -> NoiseModel:
    """Q for white acceleration of the given spectral density per axis (m^2/s^3)."""
    psd = accel_psd_m2ps3

    def q(dt_s: float) -> AxisNoise:
        dt2 = dt_s * dt_s
        return dt2 * dt_s / 3.0 * psd, 0.5 * dt2 * psd, dt_s * psd

    return NoiseModel(q)


class Prediction(NamedTuple):
    """The filter's state at a time, as plain floats."""

    x_m: float
    y_m: float
    vx_mps: float
    vy_mps: float
    pos_std_m: float
    """1-sigma position uncertainty along the worst direction (see `position_std_m`)."""


class ConstantVelocityFilter:
    """One target's (x, vx, y, vy) estimate and covariance, valid at `t_s`."""

    def __init__(
        self,
        x_m: float,
        y_m: float,
        vx_mps: float,
        vy_mps: float,
        pos_var_m2: float,
        vel_var_m2ps2: float,
        noise: NoiseModel,
        t_s: float,
    ):
        self.noise = noise
        self.t_s = t_s
        self._ax = RateAxis(float(x_m), float(vx_mps), pos_var_m2, vel_var_m2ps2)
        self._ay = RateAxis(float(y_m), float(vy_mps), pos_var_m2, vel_var_m2ps2)

    @property
    def x(self) -> np.ndarray:
        """The state in STATE order (a copy)."""
        out = np.empty(len(STATE))
        out[[IX, IVX, IY, IVY]] = (self._ax.value, self._ax.rate, self._ay.value,
                                   self._ay.rate)
        return out

    @property
    def covariance(self) -> np.ndarray:
        return _covariance(self._ax.a, self._ax.b, self._ax.c, self._ay.a, self._ay.b,
                           self._ay.c)

    def _axes_at(self, t_s: float) -> tuple[tuple[float, ...], tuple[float, ...]]:
        dt = max(0.0, t_s - self.t_s)
        q = self.noise.per_axis(dt)
        return self._ax.predicted(dt, *q), self._ay.predicted(dt, *q)

    def predicted(self, t_s: float) -> tuple[np.ndarray, np.ndarray]:
        """(state, covariance) at t_s without changing the filter; never predicts backwards."""
        (x, vx, ax, bx, cx), (y, vy, ay, by, cy) = self._axes_at(t_s)
        state = np.empty(len(STATE))
        state[[IX, IVX, IY, IVY]] = (x, vx, y, vy)
        return state, _covariance(ax, bx, cx, ay, by, cy)

    def prediction(self, t_s: float) -> Prediction:
        """`predicted` as plain floats, without building arrays (the per-cycle path)."""
        (x, vx, ax, _, _), (y, vy, ay, _, _) = self._axes_at(t_s)
        return Prediction(x, y, vx, vy, _largest_std(ax, ay, 0.0))

    def advance(self, t_s: float) -> None:
        """Predict forward to t_s (no-op for t_s at or before the filter's time)."""
        dt = t_s - self.t_s
        if dt > 0.0:
            q = self.noise.per_axis(dt)
            self._ax.predict(dt, *q)
            self._ay.predict(dt, *q)
            self.t_s = t_s

    def open_velocity(self, t_s: float, vel_var_m2ps2: float) -> None:
        """Predict to t_s, then widen the velocity uncertainty to at least vel_var_m2ps2 and
        forget its correlation with the position: a detected manoeuvre (the white-acceleration
        model cannot follow a vessel getting under way or turning hard), so the next velocity
        measurement is weighed against a loose prior instead of being gated out."""
        self.advance(t_s)
        for axis in (self._ax, self._ay):
            axis.b = 0.0
            axis.c = max(axis.c, vel_var_m2ps2)

    def reseed_velocity(self, t_s: float, velocity_mps: tuple[float, float],
                        vel_var_m2ps2: float) -> None:
        """Predict to t_s, then restart the velocity from a measurement, uncorrelated with the
        position: the vessel changed its motion (it got under way), so the positions before
        say nothing about its velocity now."""
        self.advance(t_s)
        for axis, v in ((self._ax, velocity_mps[0]), (self._ay, velocity_mps[1])):
            axis.rate, axis.b, axis.c = float(v), 0.0, vel_var_m2ps2

    def position_gate(self, t_s: float, x_m: float, y_m: float, pos_var_m2: float) -> float:
        """Squared Mahalanobis distance of a position measured at t_s from the prediction.

        Pure: a measurement that fails the gate leaves the filter exactly as it was.
        """
        (px, _, ax, _, _), (py, _, ay, _, _) = self._axes_at(t_s)
        ix, iy = x_m - px, y_m - py
        return ix * ix / (ax + pos_var_m2) + iy * iy / (ay + pos_var_m2)

    def velocity_gate(
        self, t_s: float, velocity_mps: tuple[float, float], vel_var_m2ps2: float
    ) -> float:
        """Squared Mahalanobis distance of a (vx, vy) measured at t_s from the prediction."""
        (_, vx, _, _, cx), (_, vy, _, _, cy) = self._axes_at(t_s)
        ix, iy = velocity_mps[0] - vx, velocity_mps[1] - vy
        return ix * ix / (cx + vel_var_m2ps2) + iy * iy / (cy + vel_var_m2ps2)

    def update(
        self,
        t_s: float,
        x_m: float,
        y_m: float,
        pos_var_m2: float,
        velocity_mps: tuple[float, float] | None = None,
        vel_var_m2ps2: float = math.inf,
    ) -> None:
        """Predict to t_s, then fuse a position (and, when given, a (vx, vy) velocity)."""
        self.advance(t_s)
        if velocity_mps is None:
            self._ax.update_value(x_m, pos_var_m2)
            self._ay.update_value(y_m, pos_var_m2)
            return
        self._ax.update_both(x_m, velocity_mps[0], pos_var_m2, vel_var_m2ps2)
        self._ay.update_both(y_m, velocity_mps[1], pos_var_m2, vel_var_m2ps2)


def _covariance(ax: float, bx: float, cx: float, ay: float, by: float, cy: float
                ) -> np.ndarray:
    p = np.zeros((len(STATE), len(STATE)))
    p[IX, IX], p[IX, IVX], p[IVX, IX], p[IVX, IVX] = ax, bx, bx, cx
    p[IY, IY], p[IY, IVY], p[IVY, IY], p[IVY, IVY] = ay, by, by, cy
    return p


def _largest_std(a: float, c: float, b: float) -> float:
    half = 0.5 * (a - c)
    largest = 0.5 * (a + c) + math.sqrt(half * half + b * b)
    return math.sqrt(max(0.0, largest))


def position_std_m(covariance: np.ndarray) -> float:
    """1-sigma position uncertainty along the worst horizontal direction.

    The larger eigenvalue of the 2x2 position block, in closed form.
    """
    return _largest_std(float(covariance[IX, IX]), float(covariance[IY, IY]),
                        float(covariance[IX, IY]))

"""A constant-velocity Kalman filter in local ENU metres: filterpy, behind our own types.

Own ship and every contact share this model: state (x, vx, y, vy), random acceleration as
process noise (one 2x2 block per axis) and position (+ optional velocity) measurements. Two
noise models, because the update intervals differ by three orders of magnitude:
- `discrete_accel_noise` (filterpy's `Q_discrete_white_noise`): an acceleration constant over
  each step, right for the own ship's steady 5-10 Hz fixes;
- `continuous_accel_noise` (filterpy's `Q_continuous_white_noise`): white acceleration,
  velocity variance growing linearly with time, right for AIS contacts reporting every 2 s
  to 3 min. (The discrete model there would let a moored vessel's velocity wander by
  accel x 180 s.)
The state order is declared once, in `STATE`; the rest of the package asks for named indices.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from filterpy.kalman import KalmanFilter

STATE = ("x_m", "vx_mps", "y_m", "vy_mps")
"""Ordered by dimension (each position followed by its rate): `order_by_dim=True` below."""
IX, IVX, IY, IVY = (STATE.index(n) for n in ("x_m", "vx_mps", "y_m", "vy_mps"))
POSITION = (IX, IY)
VELOCITY = (IVX, IVY)
_H_ROWS = {name: np.eye(len(STATE))[STATE.index(name)] for name in STATE}
H_POSITION = np.array([_H_ROWS["x_m"], _H_ROWS["y_m"]])
H_VELOCITY = np.array([_H_ROWS["vx_mps"], _H_ROWS["vy_mps"]])
H_POSITION_VELOCITY = np.array(
    [_H_ROWS["x_m"], _H_ROWS["y_m"], _H_ROWS["vx_mps"], _H_ROWS["vy_mps"]]
)


def transition(dt_s: float) -> np.ndarray:
    """F for a constant-velocity step of dt_s, in STATE order."""
    f = np.eye(len(STATE))
    f[IX, IVX] = dt_s
    f[IY, IVY] = dt_s
    return f


NoiseModel = Callable[[float], np.ndarray]
"""dt_s -> Q (in STATE order)."""


def _per_axis(pos_var: float, cross: float, vel_var: float) -> np.ndarray:
    q = np.zeros((len(STATE), len(STATE)))
    for ip, iv in ((IX, IVX), (IY, IVY)):
        q[ip, ip] = pos_var
        q[ip, iv] = q[iv, ip] = cross
        q[iv, iv] = vel_var
    return q


# The two Q's below are filterpy's Q_discrete_white_noise / Q_continuous_white_noise
# (dim=2, block_size=2, order_by_dim=True) in closed form: filterpy builds them through
# scipy's block_diag (~40 us each), and the service predicts every contact every cycle with a
# dt that never repeats. tests/unit/estimation/test_cv.py checks them against filterpy.
def discrete_accel_noise(accel_std_mps2: float) -> NoiseModel:
    """Q for an acceleration constant over each step, 1 sigma per axis."""
    var = accel_std_mps2**2

    def q(dt_s: float) -> np.ndarray:
        dt2 = dt_s * dt_s
        return _per_axis(0.25 * dt2 * dt2 * var, 0.5 * dt2 * dt_s * var, dt2 * var)

    return q


def continuous_accel_noise(accel_psd_m2ps3: float) -> NoiseModel:
    """Q for white acceleration of the given spectral density per axis (m^2/s^3)."""
    psd = accel_psd_m2ps3

    def q(dt_s: float) -> np.ndarray:
        dt2 = dt_s * dt_s
        return _per_axis(dt2 * dt_s / 3.0 * psd, 0.5 * dt2 * psd, dt_s * psd)

    return q


def chi2_gate(innovation: np.ndarray, covariance: np.ndarray) -> float:
    """Squared Mahalanobis distance of an innovation (compare with a chi-square quantile)."""
    return float(innovation @ np.linalg.solve(covariance, innovation))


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
        self._kf = KalmanFilter(dim_x=len(STATE), dim_z=2)
        x = np.zeros(len(STATE))
        x[[IX, IY, IVX, IVY]] = (x_m, y_m, vx_mps, vy_mps)
        self._kf.x = x.reshape(-1, 1)
        diag = np.zeros(len(STATE))
        diag[list(POSITION)] = pos_var_m2
        diag[list(VELOCITY)] = vel_var_m2ps2
        self._kf.P = np.diag(diag)

    @property
    def x(self) -> np.ndarray:
        """The state in STATE order (a copy)."""
        return self._kf.x[:, 0].copy()

    @property
    def covariance(self) -> np.ndarray:
        return self._kf.P.copy()

    def predicted(self, t_s: float) -> tuple[np.ndarray, np.ndarray]:
        """(state, covariance) at t_s without changing the filter; never predicts backwards."""
        dt = max(0.0, t_s - self.t_s)
        f = transition(dt)
        x = f @ self._kf.x[:, 0]
        p = f @ self._kf.P @ f.T + self.noise(dt)
        return x, p

    def advance(self, t_s: float) -> None:
        """Predict forward to t_s (no-op for t_s at or before the filter's time)."""
        dt = t_s - self.t_s
        if dt > 0.0:
            self._kf.predict(F=transition(dt), Q=self.noise(dt))
            self.t_s = t_s

    def _gate(self, t_s: float, z: np.ndarray, h: np.ndarray, var: float) -> float:
        x, p = self.predicted(t_s)
        s = h @ p @ h.T + np.eye(len(z)) * var
        return chi2_gate(z - h @ x, s)

    def position_gate(self, t_s: float, x_m: float, y_m: float, pos_var_m2: float) -> float:
        """Squared Mahalanobis distance of a position measured at t_s from the prediction.

        Pure: a measurement that fails the gate leaves the filter exactly as it was.
        """
        return self._gate(t_s, np.array([x_m, y_m]), H_POSITION, pos_var_m2)

    def velocity_gate(
        self, t_s: float, velocity_mps: tuple[float, float], vel_var_m2ps2: float
    ) -> float:
        """Squared Mahalanobis distance of a (vx, vy) measured at t_s from the prediction."""
        return self._gate(t_s, np.array(velocity_mps), H_VELOCITY, vel_var_m2ps2)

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
            z = np.array([[x_m], [y_m]])
            self._kf.update(z, R=np.eye(2) * pos_var_m2, H=H_POSITION)
            return
        z = np.array([[x_m], [y_m], [velocity_mps[0]], [velocity_mps[1]]])
        r = np.diag([pos_var_m2, pos_var_m2, vel_var_m2ps2, vel_var_m2ps2])
        self._kf.update(z, R=r, H=H_POSITION_VELOCITY)


def position_std_m(covariance: np.ndarray) -> float:
    """1-sigma position uncertainty along the worst horizontal direction.

    The larger eigenvalue of the 2x2 position block, in closed form.
    """
    a = float(covariance[IX, IX])
    c = float(covariance[IY, IY])
    b = float(covariance[IX, IY])
    half = 0.5 * (a - c)
    largest = 0.5 * (a + c) + math.sqrt(half * half + b * b)
    return math.sqrt(max(0.0, largest))

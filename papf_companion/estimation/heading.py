"""Own-ship heading and yaw rate: a two-state Kalman filter (filterpy) on a circle.

A linear filter knows nothing of angles, so every measurement is unwrapped to lie within pi of
the prediction before fusing (the innovation is the wrapped difference) and the state is
wrapped back to (-pi, pi] afterwards: a heading crossing +-pi moves by its true few degrees
instead of spinning the long way round.
"""

from __future__ import annotations

import functools
import math

import numpy as np
from filterpy.common import Q_discrete_white_noise
from filterpy.kalman import KalmanFilter

from papf_companion.planning.angles import wrap_pi

HEADING_STATE = ("heading_enu_rad", "yaw_rate_radps")
_H_HEADING = np.array([[1.0, 0.0]])
_H_BOTH = np.eye(2)


def _transition(dt_s: float) -> np.ndarray:
    return np.array([[1.0, dt_s], [0.0, 1.0]])


@functools.lru_cache(maxsize=256)
def _noise(dt_s: float, yaw_accel_std_radps2: float) -> np.ndarray:
    """Q for a yaw acceleration constant over the step (cached: steps repeat)."""
    q = np.array(Q_discrete_white_noise(dim=2, dt=dt_s, var=yaw_accel_std_radps2**2))
    q.setflags(write=False)
    return q


class HeadingFilter:
    """Heading (ENU rad) and yaw rate (rad/s, + = counter-clockwise), valid at `t_s`."""

    def __init__(
        self,
        heading_enu_rad: float,
        yaw_rate_radps: float,
        heading_var_rad2: float,
        yaw_rate_var_rad2ps2: float,
        yaw_accel_std_radps2: float,
        t_s: float,
    ):
        self.yaw_accel_std_radps2 = yaw_accel_std_radps2
        self.t_s = t_s
        self._kf = KalmanFilter(dim_x=2, dim_z=1)
        self._kf.x = np.array([[wrap_pi(heading_enu_rad)], [yaw_rate_radps]])
        self._kf.P = np.diag([heading_var_rad2, yaw_rate_var_rad2ps2])

    def predicted(self, t_s: float) -> tuple[float, float, float]:
        """(heading_enu_rad, yaw_rate_radps, heading_var_rad2) at t_s, filter unchanged."""
        dt = max(0.0, t_s - self.t_s)
        f = _transition(dt)
        x = f @ self._kf.x[:, 0]
        p = f @ self._kf.P @ f.T + _noise(dt, self.yaw_accel_std_radps2)
        return wrap_pi(float(x[0])), float(x[1]), float(p[0, 0])

    def advance(self, t_s: float) -> None:
        dt = t_s - self.t_s
        if dt > 0.0:
            self._kf.predict(F=_transition(dt), Q=_noise(dt, self.yaw_accel_std_radps2))
            self._kf.x[0, 0] = wrap_pi(float(self._kf.x[0, 0]))
            self.t_s = t_s

    def update(
        self,
        t_s: float,
        heading_enu_rad: float,
        heading_var_rad2: float,
        yaw_rate_radps: float | None = None,
        yaw_rate_var_rad2ps2: float = math.inf,
    ) -> None:
        """Predict to t_s, then fuse a heading (and a yaw rate when given)."""
        self.advance(t_s)
        predicted = float(self._kf.x[0, 0])
        unwrapped = predicted + wrap_pi(heading_enu_rad - predicted)
        if yaw_rate_radps is None:
            self._kf.update(
                np.array([[unwrapped]]), R=np.array([[heading_var_rad2]]), H=_H_HEADING
            )
        else:
            self._kf.update(
                np.array([[unwrapped], [yaw_rate_radps]]),
                R=np.diag([heading_var_rad2, yaw_rate_var_rad2ps2]),
                H=_H_BOTH,
            )
        self._kf.x[0, 0] = wrap_pi(float(self._kf.x[0, 0]))

"""Own-ship heading and yaw rate: a two-state Kalman filter on a circle.

A linear filter knows nothing of angles, so every measurement is unwrapped to lie within pi of
the prediction before fusing (the innovation is the wrapped difference) and the state is
wrapped back to (-pi, pi] afterwards: a heading crossing +-pi moves by its true few degrees
instead of spinning the long way round. The filter is `axis.RateAxis` (filterpy's equations in
closed form) with filterpy's `Q_discrete_white_noise` for a yaw acceleration constant over
each step.
"""

from __future__ import annotations

import math

from papf_companion.estimation.axis import RateAxis
from papf_companion.planning.angles import wrap_pi

HEADING_STATE = ("heading_enu_rad", "yaw_rate_radps")


def _noise(dt_s: float, yaw_accel_std_radps2: float) -> tuple[float, float, float]:
    """Q for a yaw acceleration constant over the step: Q_discrete_white_noise(dim=2)."""
    var = yaw_accel_std_radps2 * yaw_accel_std_radps2
    dt2 = dt_s * dt_s
    return 0.25 * dt2 * dt2 * var, 0.5 * dt2 * dt_s * var, dt2 * var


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
        self._axis = RateAxis(wrap_pi(heading_enu_rad), float(yaw_rate_radps),
                              heading_var_rad2, yaw_rate_var_rad2ps2)

    def predicted(self, t_s: float) -> tuple[float, float, float]:
        """(heading_enu_rad, yaw_rate_radps, heading_var_rad2) at t_s, filter unchanged."""
        dt = max(0.0, t_s - self.t_s)
        heading, rate, var, _, _ = self._axis.predicted(
            dt, *_noise(dt, self.yaw_accel_std_radps2))
        return wrap_pi(heading), rate, var

    def advance(self, t_s: float) -> None:
        dt = t_s - self.t_s
        if dt > 0.0:
            axis = self._axis
            axis.predict(dt, *_noise(dt, self.yaw_accel_std_radps2))
            axis.value = wrap_pi(axis.value)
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
        axis = self._axis
        predicted = axis.value
        unwrapped = predicted + wrap_pi(heading_enu_rad - predicted)
        if yaw_rate_radps is None:
            axis.update_value(unwrapped, heading_var_rad2)
        else:
            axis.update_both(unwrapped, yaw_rate_radps, heading_var_rad2, yaw_rate_var_rad2ps2)
        axis.value = wrap_pi(axis.value)

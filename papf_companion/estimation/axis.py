"""One (value, rate) Kalman filter in closed form: the building block of every filter here.

The own-ship position, each contact track and the own-ship heading are all constant-rate
models whose axes never couple: F, Q and H act per axis and R is diagonal, so a 4-state
(x, vx, y, vy) filter started from a diagonal covariance is two independent 2-state filters,
exactly. Written out for two states, a predict or an update is a dozen float operations;
the general matrix code (filterpy's `KalmanFilter`, numpy's `inv` on 2x2 and 4x4 arrays)
costs tens of microseconds a call in array set-up, and the service makes several calls for
every message it receives.

The equations are filterpy's: P = F P F' + Q; K = P H' inv(S); the Joseph form
P = (I - K H) P (I - K H)' + K R K' (stable for any gain). tests/unit/estimation/test_axis.py
checks them against filterpy's `KalmanFilter` on random sequences.
"""

from __future__ import annotations


class RateAxis:
    """State (value, rate) and its covariance [[a, b], [b, c]]; mutable, no validation."""

    __slots__ = ("a", "b", "c", "rate", "value")

    def __init__(self, value: float, rate: float, value_var: float, rate_var: float) -> None:
        self.value = value
        self.rate = rate
        self.a = value_var
        self.b = 0.0
        self.c = rate_var

    def predicted(self, dt_s: float, q_aa: float, q_ab: float, q_bb: float
                  ) -> tuple[float, float, float, float, float]:
        """(value, rate, a, b, c) after a step of dt_s with process noise Q; self unchanged."""
        b_dt = self.b + dt_s * self.c
        return (self.value + dt_s * self.rate, self.rate,
                self.a + dt_s * self.b + dt_s * b_dt + q_aa, b_dt + q_ab, self.c + q_bb)

    def predict(self, dt_s: float, q_aa: float, q_ab: float, q_bb: float) -> None:
        self.value, self.rate, self.a, self.b, self.c = self.predicted(dt_s, q_aa, q_ab, q_bb)

    def update_value(self, z: float, r: float) -> None:
        """Fuse a measurement of the value alone (H = [1, 0]) with variance r."""
        a, b, c = self.a, self.b, self.c
        si = 1.0 / (a + r)
        k0, k1 = a * si, b * si
        y = z - self.value
        self.value += k0 * y
        self.rate += k1 * y
        m00 = 1.0 - k0
        p00, p01 = m00 * a, m00 * b  # (I - K H) P, first row
        p10, p11 = b - k1 * a, c - k1 * b  # second row
        self.a = p00 * m00 + r * k0 * k0
        self.b = -p00 * k1 + p01 + r * k0 * k1
        self.c = -p10 * k1 + p11 + r * k1 * k1

    def update_both(self, z_value: float, z_rate: float, r_value: float, r_rate: float) -> None:
        """Fuse a measurement of both states (H = I) with variances r_value, r_rate."""
        a, b, c = self.a, self.b, self.c
        s00, s11 = a + r_value, c + r_rate
        inv_det = 1.0 / (s00 * s11 - b * b)
        i00, i01, i11 = s11 * inv_det, -b * inv_det, s00 * inv_det
        k00, k01 = a * i00 + b * i01, a * i01 + b * i11
        k10, k11 = b * i00 + c * i01, b * i01 + c * i11
        y0, y1 = z_value - self.value, z_rate - self.rate
        self.value += k00 * y0 + k01 * y1
        self.rate += k10 * y0 + k11 * y1
        m00, m01, m10, m11 = 1.0 - k00, -k01, -k10, 1.0 - k11
        p00, p01 = m00 * a + m01 * b, m00 * b + m01 * c  # (I - K) P
        p10, p11 = m10 * a + m11 * b, m10 * b + m11 * c
        self.a = p00 * m00 + p01 * m01 + r_value * k00 * k00 + r_rate * k01 * k01
        self.b = p00 * m10 + p01 * m11 + r_value * k00 * k10 + r_rate * k01 * k11
        self.c = p10 * m10 + p11 * m11 + r_value * k10 * k10 + r_rate * k11 * k11

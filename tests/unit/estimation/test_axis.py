"""The closed-form filters agree with filterpy's `KalmanFilter` (the general matrix form)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from filterpy.common import Q_discrete_white_noise
from filterpy.kalman import KalmanFilter

from papf_companion.estimation.cv import (
    IVX,
    IVY,
    IX,
    IY,
    STATE,
    ConstantVelocityFilter,
    continuous_accel_noise,
    discrete_accel_noise,
    position_std_m,
    transition,
)
from papf_companion.estimation.heading import HeadingFilter
from papf_companion.planning.angles import wrap_pi

H_POSITION = np.eye(4)[[IX, IY]]
H_BOTH = np.eye(4)[[IX, IY, IVX, IVY]]
H_VELOCITY = np.eye(4)[[IVX, IVY]]


def _close(a: np.ndarray, b: np.ndarray) -> None:
    assert np.allclose(a, b, rtol=1e-9, atol=1e-12), (a, b)


def _reference(x: float, y: float, vx: float, vy: float, pos_var: float, vel_var: float
               ) -> KalmanFilter:
    kf = KalmanFilter(dim_x=4, dim_z=2)
    state = np.zeros(4)
    state[[IX, IY, IVX, IVY]] = (x, y, vx, vy)
    kf.x = state.reshape(-1, 1)
    diag = np.zeros(4)
    diag[[IX, IY]] = pos_var
    diag[[IVX, IVY]] = vel_var
    kf.P = np.diag(diag)
    return kf


def _gate(kf: KalmanFilter, f: np.ndarray, q: np.ndarray, z: np.ndarray, h: np.ndarray,
          var: float) -> float:
    x = f @ kf.x[:, 0]
    p = f @ kf.P @ f.T + q
    s = h @ p @ h.T + np.eye(len(z)) * var
    innovation = z - h @ x
    return float(innovation @ np.linalg.solve(s, innovation))


@pytest.mark.parametrize("noise", [discrete_accel_noise(0.5), continuous_accel_noise(0.01)])
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_constant_velocity_filter_equals_filterpy(noise, seed: int) -> None:
    rng = np.random.default_rng(seed)
    ours = ConstantVelocityFilter(3.0, -4.0, 1.0, 0.5, 2.25, 9.0, noise, 10.0)
    ref = _reference(3.0, -4.0, 1.0, 0.5, 2.25, 9.0)
    t = 10.0
    for _ in range(60):
        dt = float(rng.choice([0.0, 0.2, rng.uniform(0.01, 30.0)]))
        t += dt
        z = rng.normal(0.0, 5.0, 2) + ref.x[[IX, IY], 0]
        vel = rng.normal(0.0, 1.0, 2) + ref.x[[IVX, IVY], 0]
        pos_var, vel_var = float(rng.uniform(0.5, 20.0)), float(rng.uniform(0.05, 2.0))
        f, q = transition(t - ours.t_s), noise(t - ours.t_s)
        assert ours.position_gate(t, *z, pos_var) == pytest.approx(
            _gate(ref, f, q, z, H_POSITION, pos_var), rel=1e-9)
        assert ours.velocity_gate(t, tuple(vel), vel_var) == pytest.approx(
            _gate(ref, f, q, vel, H_VELOCITY, vel_var), rel=1e-9)
        state, cov = ours.predicted(t)
        _close(state, f @ ref.x[:, 0])
        _close(cov, f @ ref.P @ f.T + q)
        fast = ours.prediction(t)
        assert (fast.x_m, fast.vx_mps, fast.y_m, fast.vy_mps) == tuple(state[[IX, IVX, IY, IVY]])
        assert fast.pos_std_m == pytest.approx(position_std_m(cov), rel=1e-12)
        if dt > 0.0:
            ref.predict(F=f, Q=q)
        with_velocity = rng.random() < 0.5
        ours.update(t, *z, pos_var, tuple(vel) if with_velocity else None, vel_var)
        if with_velocity:
            ref.update(np.concatenate((z, vel)).reshape(-1, 1),
                       R=np.diag([pos_var, pos_var, vel_var, vel_var]), H=H_BOTH)
        else:
            ref.update(z.reshape(-1, 1), R=np.eye(2) * pos_var, H=H_POSITION)
        _close(ours.x, ref.x[:, 0])
        _close(ours.covariance, ref.P)
    assert len(ours.x) == len(STATE)


@pytest.mark.parametrize("seed", [4, 5, 6])
def test_heading_filter_equals_filterpy(seed: int) -> None:
    rng = np.random.default_rng(seed)
    accel = 0.5
    ours = HeadingFilter(3.0, 0.1, 0.01, 0.25, accel, 0.0)
    ref = KalmanFilter(dim_x=2, dim_z=1)
    ref.x = np.array([[wrap_pi(3.0)], [0.1]])
    ref.P = np.diag([0.01, 0.25])
    t = 0.0
    for _ in range(80):
        dt = float(rng.choice([0.0, 0.1, rng.uniform(0.01, 3.0)]))
        t += dt
        f = np.array([[1.0, t - ours.t_s], [0.0, 1.0]])
        q = Q_discrete_white_noise(dim=2, dt=t - ours.t_s, var=accel**2)
        heading, rate, var = ours.predicted(t)
        x = f @ ref.x[:, 0]
        p = f @ ref.P @ f.T + q
        assert heading == pytest.approx(wrap_pi(float(x[0])), abs=1e-12)
        assert (rate, var) == pytest.approx((float(x[1]), float(p[0, 0])), rel=1e-9)
        if dt > 0.0:
            ref.predict(F=f, Q=q)
            ref.x[0, 0] = wrap_pi(float(ref.x[0, 0]))
        measured = wrap_pi(float(ref.x[0, 0]) + rng.normal(0.0, 0.2))
        h_var, r_var = float(rng.uniform(1e-4, 0.01)), float(rng.uniform(1e-4, 0.01))
        unwrapped = float(ref.x[0, 0]) + wrap_pi(measured - float(ref.x[0, 0]))
        if rng.random() < 0.5:
            yaw_rate = float(rng.normal(0.0, 0.3))
            ours.update(t, measured, h_var, yaw_rate, r_var)
            ref.update(np.array([[unwrapped], [yaw_rate]]), R=np.diag([h_var, r_var]),
                       H=np.eye(2))
        else:
            ours.update(t, measured, h_var)
            ref.update(np.array([[unwrapped]]), R=np.array([[h_var]]),
                       H=np.array([[1.0, 0.0]]))
        ref.x[0, 0] = wrap_pi(float(ref.x[0, 0]))
        heading, rate, var = ours.predicted(t)
        assert math.isclose(heading, float(ref.x[0, 0]), abs_tol=1e-12)
        assert (rate, var) == pytest.approx((float(ref.x[1, 0]), float(ref.P[0, 0])),
                                            rel=1e-9)

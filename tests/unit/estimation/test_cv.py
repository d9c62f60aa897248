"""The constant-velocity model's closed forms agree with filterpy's and numpy's."""

from __future__ import annotations

import numpy as np
from filterpy.common import Q_continuous_white_noise, Q_discrete_white_noise
from hypothesis import given
from hypothesis import strategies as st

from papf_companion.estimation.cv import (
    continuous_accel_noise,
    discrete_accel_noise,
    position_std_m,
    transition,
)

DT = st.floats(min_value=1e-3, max_value=400.0)


@given(DT, st.floats(min_value=0.01, max_value=5.0))
def test_discrete_q_equals_filterpy(dt_s: float, accel_std: float) -> None:
    ref = Q_discrete_white_noise(dim=2, dt=dt_s, var=accel_std**2, block_size=2,
                                 order_by_dim=True)
    np.testing.assert_allclose(discrete_accel_noise(accel_std)(dt_s), ref, rtol=1e-12)


@given(DT, st.floats(min_value=1e-4, max_value=5.0))
def test_continuous_q_equals_filterpy(dt_s: float, psd: float) -> None:
    ref = Q_continuous_white_noise(dim=2, dt=dt_s, spectral_density=psd, block_size=2,
                                   order_by_dim=True)
    np.testing.assert_allclose(continuous_accel_noise(psd)(dt_s), ref, rtol=1e-12)


@given(DT)
def test_transition_equals_the_kronecker_form(dt_s: float) -> None:
    ref = np.kron(np.eye(2), np.array([[1.0, dt_s], [0.0, 1.0]]))
    np.testing.assert_array_equal(transition(dt_s), ref)


@given(st.floats(0.0, 1e4), st.floats(0.0, 1e4), st.floats(-1.0, 1.0))
def test_position_std_is_the_largest_eigenvalue(a: float, c: float, rho: float) -> None:
    b = rho * np.sqrt(a * c)
    p = np.zeros((4, 4))
    p[0, 0], p[2, 2], p[0, 2], p[2, 0] = a, c, b, b
    ref = np.sqrt(max(0.0, float(np.max(np.linalg.eigvalsh(np.array([[a, b], [b, c]]))))))
    assert abs(position_std_m(p) - ref) <= 1e-9 * max(1.0, ref)

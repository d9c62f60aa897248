"""The potential fields of the paper and their forces, each force = -grad(potential).

Every function is vectorised over obstacles and pure. Forces are 2-D vectors in local ENU
(x east, y north). Directions are derived from the potentials, not copied from the paper, where
the paper is inconsistent:

* Eq 3c/3d give F_rep1 the goal direction and F_rep2 the obstacle direction. Differentiating
  eq 2a shows the opposite: F_rep1 = K (1/rho - 1/d_o) d^n / rho^2 along (q - q_o)/rho, away
  from the obstacle, and F_rep2 = (n K / 2) (1/rho - 1/d_o)^2 d^(n-1) along (q_g - q)/d, toward
  the goal (the paper's minus sign in eq 2d together with a goal->vehicle direction).
* Eq 4c writes theta_rep = arctan(Fx/Fy); the angle of a vector is atan2(Fy, Fx).
* Eq 9d gives |F_prd2| = U_prd, the derivative of U_prd with respect to the bearing deviation.
  The Cartesian gradient of that part is U_prd * |grad theta_tb|, which falls off as 1/r with
  the distance r to the obstacle; beyond d_prd the radial part (U/d_prd) would then dominate and
  the vessel would brake instead of steering round. We keep the paper's magnitude (the
  generalised force conjugate to the bearing) and take its direction from the gradient: along
  grad theta_tb, i.e. theta_tb -/+ pi/2 (eq 10b). Tests check both against finite differences.
"""

from __future__ import annotations

import math

import numpy as np

MIN_DISTANCE_M = 1e-9  # distances are clamped here so 1/rho stays finite on an outline


def attractive_potential(q: np.ndarray, goal: np.ndarray, k_att: float, d_g_m: float) -> float:
    """Eq 1a: 1/2 K d^2 within d_g, d_g K d - 1/2 K d_g^2 beyond (continuous, C1 at d_g)."""
    d = float(math.hypot(goal[0] - q[0], goal[1] - q[1]))
    if d <= d_g_m:
        return 0.5 * k_att * d * d
    return d_g_m * k_att * d - 0.5 * k_att * d_g_m * d_g_m


def attractive_force(q: np.ndarray, goal: np.ndarray, k_att: float, d_g_m: float) -> np.ndarray:
    """Eq 1b-1e: K (q_g - q) within d_g, constant magnitude d_g K toward the goal beyond."""
    delta = goal - q
    d = math.hypot(delta[0], delta[1])
    if d <= d_g_m:
        return k_att * delta
    return (d_g_m * k_att / d) * delta


def attractive_force_xy(
    q: tuple[float, float], goal: tuple[float, float], k_att: float, d_g_m: float
) -> tuple[float, float]:
    """`attractive_force` on plain float pairs: the planner's per-step path.

    The same operations in the same order, so the same bits, without the 2-element arrays
    whose construction costs more than the arithmetic.
    """
    dx, dy = goal[0] - q[0], goal[1] - q[1]
    d = math.hypot(dx, dy)
    if d <= d_g_m:
        return k_att * dx, k_att * dy
    scale = d_g_m * k_att / d
    return scale * dx, scale * dy


def repulsive_potential(
    rho_m: np.ndarray, d_goal_m: float, k_rep: float, d_o_m: float, n: float
) -> np.ndarray:
    """Eq 2a per obstacle: 1/2 K (1/rho - 1/d_o)^2 d^n within d_o of the outline, else 0."""
    rho = np.asarray(rho_m, dtype=float)
    active = rho <= d_o_m
    term = np.where(active, 1.0 / np.maximum(rho, MIN_DISTANCE_M) - 1.0 / d_o_m, 0.0)
    return 0.5 * k_rep * term * term * d_goal_m**n


def repulsive_forces(
    q: np.ndarray,
    closest: np.ndarray,
    rho_m: np.ndarray,
    goal: np.ndarray,
    k_rep: float,
    d_o_m: float,
    n: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Eq 2c/2d with directions from the gradient of eq 2a: (F_rep1, F_rep2), each (N, 2).

    F_rep1 pushes from the closest outline point to the vehicle; F_rep2 pulls toward the goal
    and vanishes at the goal, so a goal near an obstacle stays reachable.
    """
    rho = np.maximum(rho_m, MIN_DISTANCE_M)
    active = rho_m <= d_o_m
    inv = np.where(active, 1.0 / rho - 1.0 / d_o_m, 0.0)
    to_goal = goal - q
    d = math.hypot(to_goal[0], to_goal[1])
    away = (q - closest) / rho[:, None]
    mag1 = k_rep * inv * d**n / (rho * rho)
    f1 = mag1[:, None] * away
    if d > 0.0 and n > 0.0:
        mag2 = 0.5 * n * k_rep * inv * inv * d ** (n - 1.0)
        f2 = mag2[:, None] * (to_goal / d)[None, :]
    else:
        f2 = np.zeros_like(f1)
    return f1, f2


def bisector_deviation(
    tangent_lo_rad: np.ndarray, tangent_hi_rad: np.ndarray, heading_ideal_rad: float
) -> tuple[np.ndarray, np.ndarray]:
    """Eq 8: bisector theta_tb of the two tangent lines and deviation theta_tb - theta_v.

    The deviation is wrapped to (-pi, pi]; a tie (0) counts as >= 0 (eq 10b), which steers the
    vessel to the right of the bisector: to starboard, as seamanship prefers.
    """
    tb = 0.5 * (tangent_lo_rad + tangent_hi_rad)
    dev = np.pi - np.mod(np.pi - (tb - heading_ideal_rad), 2.0 * np.pi)
    return tb, dev


def predictive_potential(
    rho_m: np.ndarray, deviation_rad: np.ndarray, k_prd: float, d_prd_m: float
) -> np.ndarray:
    """Eq 9a: K_prd exp(-rho / d_prd - |theta_tb - theta_v|)."""
    return k_prd * np.exp(-np.asarray(rho_m) / d_prd_m - np.abs(deviation_rad))


def predictive_forces(
    q: np.ndarray,
    closest: np.ndarray,
    rho_m: np.ndarray,
    bisector_rad: np.ndarray,
    deviation_rad: np.ndarray,
    k_prd: float,
    d_prd_m: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Eq 9c/9d/10: (F_prd1, F_prd2), each (N, 2).

    F_prd1 = U / d_prd from the closest outline point to the vehicle (-dU/drho along grad rho).
    F_prd2 = U (= -dU/d|dev|) perpendicular to the bisector, on the side that increases the
    deviation: theta_tb - pi/2 when the deviation is >= 0, theta_tb + pi/2 otherwise.
    """
    u = predictive_potential(rho_m, deviation_rad, k_prd, d_prd_m)
    rho = np.maximum(rho_m, MIN_DISTANCE_M)
    away = (q - closest) / rho[:, None]
    f1 = (u / d_prd_m)[:, None] * away
    # Unit vector at theta_tb - pi/2 is (sin tb, -cos tb); at theta_tb + pi/2 its negative.
    signed_u = np.where(deviation_rad >= 0.0, u, -u)
    f2 = np.stack((signed_u * np.sin(bisector_rad), -signed_u * np.cos(bisector_rad)), axis=1)
    return f1, f2


def predictive_force_sums(
    q: tuple[float, float],
    closest: np.ndarray,
    rho_m: np.ndarray,
    tangent_lo_rad: np.ndarray,
    tangent_hi_rad: np.ndarray,
    heading_ideal_rad: float,
    k_prd: float,
    d_prd_m: float,
) -> tuple[float, float, float, float]:
    """F_prd1 and F_prd2 summed over obstacles, as (f1x, f1y, f2x, f2y): the planner's path."""
    tb, dev = bisector_deviation(tangent_lo_rad, tangent_hi_rad, heading_ideal_rad)
    f1, f2 = predictive_forces(np.array(q), closest, rho_m, tb, dev, k_prd, d_prd_m)
    f1x, f1y = np.add.reduce(f1, axis=0).tolist()
    f2x, f2y = np.add.reduce(f2, axis=0).tolist()
    return f1x, f1y, f2x, f2y


def repulsive_force_sums(
    q: tuple[float, float],
    closest: np.ndarray,
    rho_m: np.ndarray,
    goal: tuple[float, float],
    k_rep: float,
    d_o_m: float,
    n: float,
) -> tuple[float, float, float, float]:
    """F_rep1 and F_rep2 summed over obstacles, as (f1x, f1y, f2x, f2y).

    The planner's per-step path: `repulsive_forces` on just the obstacles within d_o (the
    others contribute exact zeros), which are usually none or a few.
    """
    active = (rho_m <= d_o_m).nonzero()[0]
    if not active.size:
        return 0.0, 0.0, 0.0, 0.0
    f1, f2 = repulsive_forces(
        np.array(q), closest[active], rho_m[active], np.array(goal), k_rep, d_o_m, n
    )
    f1x, f1y = np.add.reduce(f1, axis=0).tolist()
    f2x, f2y = np.add.reduce(f2, axis=0).tolist()
    return f1x, f1y, f2x, f2y

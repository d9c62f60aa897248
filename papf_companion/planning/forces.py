"""The forces of one planner step, summed over obstacles, and the heading they give.

Eqs 1-4 (attractive + repulsive) give the ideal heading theta_v; eqs 8-10 (predictive) are
built on it. The chart gets all of them; the moving footprints now get the repulsive field
only, the footprints at the closest approach the predictive field only; near a static
obstacle, a moving term's push toward it is taken away (static obstacles win). What each
term came to is returned as `ForceTerms`, the step's diagnostics. Pure: no I/O, no clock.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from papf_companion.planning import fields
from papf_companion.planning.channel import ChannelAdvice
from papf_companion.planning.obstacles import ObstacleSet
from papf_companion.planning.params import PlannerParams

# Inside a moving footprint the repulsive field is taken at this fraction of d_o from the
# outline, pushing out through the nearest side: strong (the force grows as 1/rho^3) yet
# finite, where the field at the outline itself would overflow.
INSIDE_MOVING_RHO_FRACTION = 0.1


@dataclass(frozen=True)
class ForceTerms:
    """Each force term summed over obstacles, ENU (fx, fy); the diagnostics of one step."""

    attractive: tuple[float, float] = (0.0, 0.0)
    repulsive_1: tuple[float, float] = (0.0, 0.0)
    repulsive_2: tuple[float, float] = (0.0, 0.0)
    predictive_1: tuple[float, float] = (0.0, 0.0)
    predictive_2: tuple[float, float] = (0.0, 0.0)
    moving_repulsive_1: tuple[float, float] = (0.0, 0.0)  # on the footprints now
    moving_repulsive_2: tuple[float, float] = (0.0, 0.0)
    moving_predictive_1: tuple[float, float] = (0.0, 0.0)  # on the footprints at TCPA
    moving_predictive_2: tuple[float, float] = (0.0, 0.0)

    @property
    def total(self) -> tuple[float, float]:
        terms = (
            self.attractive,
            self.repulsive_1,
            self.repulsive_2,
            self.predictive_1,
            self.predictive_2,
        )
        moving = (
            self.moving_repulsive_1,
            self.moving_repulsive_2,
            self.moving_predictive_1,
            self.moving_predictive_2,
        )
        if any(t != (0.0, 0.0) for t in moving):  # else the static sum, bit for bit
            terms += moving
        return (sum(t[0] for t in terms), sum(t[1] for t in terms))


def step_forces(
    q: tuple[float, float],
    g: tuple[float, float],
    course_enu_rad: float | None,
    static: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None,
    i_near: int,
    moving: ObstacleSet,
    moving_query: tuple[np.ndarray, np.ndarray, np.ndarray] | None,
    predicted: ObstacleSet | None,
    chan: ChannelAdvice,
    params: PlannerParams,
) -> tuple[ForceTerms, float, float, float]:
    """(terms, theta_v, total Fx, total Fy) at q for the field's goal g.

    `course_enu_rad`: an advised course (seamanship) turns the attraction onto it, same size.
    `static`: the chart seen from q (closest points, clearances, tangent bearings lo and hi;
    None without obstacles), `i_near` the nearest; `moving_query`: the moving footprints'
    (closest, clearance, inside), None when there are none. The sums run in a fixed order, so
    a step is reproducible to the bit.
    """
    f_att = fields.attractive_force_xy(q, g, params.k_att, params.d_goal_parabolic_m)
    if course_enu_rad is not None:
        size = math.hypot(f_att[0], f_att[1])
        f_att = (size * math.cos(course_enu_rad), size * math.sin(course_enu_rad))
    rep1x = rep1y = rep2x = rep2y = 0.0
    if static is not None:
        closest, clearance, tangent_lo, tangent_hi = static
        rep1x, rep1y, rep2x, rep2y = fields.repulsive_force_sums(
            q, closest, clearance, g, params.k_rep, min(params.d_rep_m, chan.bank_range_m),
            params.rep_goal_exponent)
    ideal_x = f_att[0] + rep1x + rep2x
    ideal_y = f_att[1] + rep1y + rep2y
    mrep1x = mrep1y = mrep2x = mrep2y = 0.0
    # Static obstacles win: near one, a moving term may not push the vehicle toward it.
    yield_to_static = None
    if static is not None:
        min_clearance = float(clearance[i_near])
        if min_clearance < params.d_rep_m:
            yield_to_static = _toward_static(q, closest[i_near], min_clearance, params.d_rep_m)
    if moving_query is not None:
        m_closest, m_clearance, m_inside = moving_query
        short = None  # channel vessels: the field only across the slack outside their margin
        if chan.handled:
            short = np.array([n in chan.handled for n in moving.names])
        mrep1x, mrep1y, mrep2x, mrep2y = _moving_repulsion(
            q, g, moving, m_closest, m_clearance, m_inside, params, short, chan.vessel_range_m
        )
        if yield_to_static is not None:
            mrep1x, mrep1y = _yield(mrep1x, mrep1y, yield_to_static)
            mrep2x, mrep2y = _yield(mrep2x, mrep2y, yield_to_static)
        ideal_x = ideal_x + mrep1x + mrep2x
        ideal_y = ideal_y + mrep1y + mrep2y
    heading_ideal = math.atan2(ideal_y, ideal_x)  # eq 4c, as atan2(Fy, Fx)

    # Predictive (eqs 8-10), on the ideal heading.
    prd1x = prd1y = prd2x = prd2y = 0.0
    # In a channel the lane (chosen on the free water ahead) takes the place of the chart's
    # predictive term, whose push round a buoy in the lane would be toward the other lane.
    if params.predictive and static is not None and not chan.channel:
        prd1x, prd1y, prd2x, prd2y = fields.predictive_force_sums(
            q,
            closest,
            clearance,
            tangent_lo,
            tangent_hi,
            heading_ideal,
            params.k_prd,
            params.d_prd_m,
        )
    total_x = ideal_x + prd1x + prd2x
    total_y = ideal_y + prd1y + prd2y
    mprd1x = mprd1y = mprd2x = mprd2y = 0.0
    if params.predictive and predicted is not None and len(predicted):
        mprd1x, mprd1y, mprd2x, mprd2y = _predicted_forces(q, predicted, heading_ideal, params)
        if yield_to_static is not None:
            mprd1x, mprd1y = _yield(mprd1x, mprd1y, yield_to_static)
            mprd2x, mprd2y = _yield(mprd2x, mprd2y, yield_to_static)
        total_x = total_x + mprd1x + mprd2x
        total_y = total_y + mprd1y + mprd2y
    forces = ForceTerms(
        f_att,
        (rep1x, rep1y),
        (rep2x, rep2y),
        (prd1x, prd1y),
        (prd2x, prd2y),
        (mrep1x, mrep1y),
        (mrep2x, mrep2y),
        (mprd1x, mprd1y),
        (mprd2x, mprd2y),
    )
    return forces, heading_ideal, total_x, total_y


def _toward_static(
    q: tuple[float, float], closest: object, clearance_m: float, d_rep_m: float
) -> tuple[float, float, float]:
    """(unit vector from the vehicle to the nearest static obstacle, weight in [0, 1]).

    The weight grows from 0 at d_rep to 1 at contact: how much of a moving term's push toward
    the obstacle is taken away. A vessel's safety margin is a preference; a reef is not, so in
    a channel too narrow for the full margin the boat keeps off the bank and accepts a closer
    pass (its own repulsion from the vessel still acts along the bank and ahead).
    """
    cx, cy = float(closest[0]), float(closest[1])  # type: ignore[index]
    dx, dy = cx - q[0], cy - q[1]
    norm = math.hypot(dx, dy)
    if norm <= 0.0:
        return (0.0, 0.0, 0.0)
    weight = min(1.0, max(0.0, 1.0 - clearance_m / d_rep_m))
    return (dx / norm, dy / norm, weight)


def _yield(fx: float, fy: float, toward: tuple[float, float, float]) -> tuple[float, float]:
    """Remove `weight` of the force's component toward the static obstacle (if it has one)."""
    ux, uy, weight = toward
    along = fx * ux + fy * uy
    if along <= 0.0 or weight <= 0.0:
        return fx, fy
    return fx - weight * along * ux, fy - weight * along * uy


def _moving_repulsion(
    q: tuple[float, float],
    g: tuple[float, float],
    moving: ObstacleSet,
    closest: np.ndarray,
    clearance: np.ndarray,
    inside: np.ndarray,
    params: PlannerParams,
    short: np.ndarray | None = None,
    short_range_m: float = math.inf,
) -> tuple[float, float, float, float]:
    """Eq 2 on the moving footprints, summed; from inside one, a strong push out of it.

    Inside a footprint the outline point is replaced by a virtual one behind the vehicle, at
    `INSIDE_MOVING_RHO_FRACTION * d_o`, so F_rep1 points out through the nearest side (from
    the centroid outward when the vehicle is on the outline itself). Holding there would leave
    the boat in the other vessel's way.
    """
    if inside.any():
        closest = closest.copy()
        clearance = clearance.copy()
        for i in np.flatnonzero(inside):
            near = params.d_rep_m if short is None or not short[i] else short_range_m
            rho_in = INSIDE_MOVING_RHO_FRACTION * min(params.d_rep_m, near)
            out_x, out_y = closest[i, 0] - q[0], closest[i, 1] - q[1]
            norm = math.hypot(out_x, out_y)
            if norm <= fields.MIN_DISTANCE_M:
                centroid = moving.polygons[i].centroid
                out_x, out_y = q[0] - centroid.x, q[1] - centroid.y
                norm = math.hypot(out_x, out_y)
            if norm <= fields.MIN_DISTANCE_M:
                out_x, out_y, norm = 1.0, 0.0, 1.0  # at the very centre: any way out will do
            closest[i] = (q[0] - rho_in * out_x / norm, q[1] - rho_in * out_y / norm)
            clearance[i] = rho_in
    k, d_o, n = params.k_rep, params.d_rep_m, params.rep_goal_exponent
    if short is None or not short.any():
        return fields.repulsive_force_sums(q, closest, clearance, g, k, d_o, n)
    far = fields.repulsive_force_sums(q, closest[~short], clearance[~short], g, k, d_o, n)
    near = fields.repulsive_force_sums(q, closest[short], clearance[short], g, k,
                                       min(d_o, short_range_m), n)
    return far[0] + near[0], far[1] + near[1], far[2] + near[2], far[3] + near[3]


def _predicted_forces(
    q: tuple[float, float], predicted: ObstacleSet, heading_ideal_rad: float, params: PlannerParams
) -> tuple[float, float, float, float]:
    """Eqs 8-10 on the predicted footprints, summed as (F_prd1, F_prd2).

    A predicted footprint round the vehicle (the contact will be where we are now) has no
    tangents to bisect. There the potential is at its peak, K_prd, and its push goes from the
    footprint's centroid to the vehicle, counted in F_prd1: the keep-out extension moves the
    centroid onto the side we must not take, so the push is toward the side we must.
    """
    closest, clearance, inside, lo, hi = predicted.query_arrays(*q)
    in_x = in_y = 0.0
    if inside.any():
        for i in np.flatnonzero(inside):
            centroid = predicted.polygons[i].centroid
            away_x, away_y = q[0] - centroid.x, q[1] - centroid.y
            norm = math.hypot(away_x, away_y)
            if norm > fields.MIN_DISTANCE_M:
                in_x += params.k_prd * away_x / norm
                in_y += params.k_prd * away_y / norm
        keep = ~inside
        if not keep.any():
            return in_x, in_y, 0.0, 0.0
        closest, clearance, lo, hi = closest[keep], clearance[keep], lo[keep], hi[keep]
    f1x, f1y, f2x, f2y = fields.predictive_force_sums(
        q, closest, clearance, lo, hi, heading_ideal_rad, params.k_prd, params.d_prd_m
    )
    return f1x + in_x, f1y + in_y, f2x, f2y

"""One PAPF planner step: `plan(inputs, params, memory) -> (output, memory)`.

Pure: no I/O, no clock, no logging. The only state that crosses steps (the progress watchdog)
is passed in and handed back explicitly, so a run is a fold over steps and is reproducible.

Order of one step (the paper's Chart 1): attractive + repulsive forces give the ideal heading
theta_v; the predictive force, built on theta_v, is added to give the desired heading; velocity
adjustment picks the speed from the desired turn; the angle limit saturates the turn.

Moving contacts (see `moving.py`) come as two optional obstacle sets: their footprints now,
which get the repulsive field only (it joins theta_v), and their shaped footprints at the time
of closest approach, which get the predictive field only. Without them a step is exactly the
static planner's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from enum import StrEnum

import numpy as np

from papf_companion.planning import fields
from papf_companion.planning.angles import wrap_pi
from papf_companion.planning.channel import ChannelAdvice, ChannelSet, with_margins
from papf_companion.planning.lanes import channel_advice
from papf_companion.planning.limits import (
    SpeedBand,
    angle_limit,
    ideal_turn,
    speed_band,
    velocity_adjustment,
)
from papf_companion.planning.obstacles import ObstacleSet
from papf_companion.planning.params import PlannerParams
from papf_companion.planning.route import route_length_m, route_step
from papf_companion.planning.seamanship import Advice, SeamanshipMemory, advise
from papf_companion.planning.traffic import Traffic

# Inside a moving footprint the repulsive field is taken at this fraction of d_o from the
# outline, pushing out through the nearest side: strong (the force grows as 1/rho^3) yet
# finite, where the field at the outline itself would overflow.
INSIDE_MOVING_RHO_FRACTION = 0.1
_NO_OBSTACLES = ObstacleSet([])


class Status(StrEnum):
    """What the caller should do with the output (the safety layer keys on this)."""

    OK = "ok"  # steer the heading at the speed
    REACHED = "reached"  # within the goal's acceptance radius: stop or take the next goal
    STALLED = "stalled"  # local minimum or no progress: hold and report
    NO_SAFE_COMMAND = "no_safe_command"  # bad input or unreachable goal: hold
    INSIDE_OBSTACLE = "inside_obstacle"  # the vehicle is inside an obstacle: hold


@dataclass(frozen=True)
class OwnShip:
    """Own-ship pose in local ENU metres; heading counter-clockwise from east."""

    x_m: float
    y_m: float
    heading_enu_rad: float
    speed_mps: float


@dataclass(frozen=True)
class Goal:
    """A goal in local ENU metres, reached within its acceptance radius."""

    x_m: float
    y_m: float
    acceptance_radius_m: float = 5.0


@dataclass(frozen=True)
class PlannerInputs:
    """One step's inputs. `obstacles` are static; the moving sets come from `moving.py`.

    `moving`: contact footprints now (hull + safety margin), repulsive field only: the
    predictive field on where a contact is now would push us across its bow, toward where it
    is going. `predicted`: footprints at the time of closest approach, predictive field only
    (the paper's moving-obstacle prediction).
    """

    own: OwnShip
    goal: Goal
    obstacles: ObstacleSet
    moving: ObstacleSet | None = None
    predicted: ObstacleSet | None = None
    traffic: Traffic | None = None  # the vessels for the seamanship layer (MovingPicture's)
    channels: ChannelSet | None = None  # charted narrow channels (rule 9, `channel.py`)


@dataclass(frozen=True)
class PlannerMemory:
    """The progress watchdog and the seamanship engagement, carried between steps."""

    goal_xy_m: tuple[float, float] | None = None
    best_goal_distance_m: float = math.inf
    steps_without_progress: int = 0
    seamanship: SeamanshipMemory | None = None
    route: tuple[tuple[float, float], ...] = ()  # waypoints round large, slow hulls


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


@dataclass(frozen=True)
class PlannerOutput:
    status: Status
    reason: str
    heading_enu_rad: float  # the command: heading after the angle limit
    speed_mps: float  # the command: 0 unless status is OK
    heading_ideal_enu_rad: float = math.nan  # theta_v: attractive + repulsive
    heading_desired_enu_rad: float = math.nan  # with the predictive force
    turn_ideal_rad: float = 0.0  # eq 6
    turn_rad: float = 0.0  # eq 7, after the angle limit
    band: SpeedBand = SpeedBand.CONSTANT
    goal_distance_m: float = math.nan
    min_clearance_m: float = math.inf
    nearest_obstacle: str = ""
    forces: ForceTerms = field(default_factory=ForceTerms)
    min_moving_clearance_m: float = math.inf  # to the nearest moving footprint (0 inside)
    nearest_moving: str = ""
    inside_moving: str = ""  # the footprint the vehicle is inside: it steers out, not holds
    advice: Advice = field(default_factory=Advice)  # the seamanship manoeuvre in force
    channel: ChannelAdvice = field(default_factory=ChannelAdvice)  # rule 9 in force
    bad_input: bool = False  # NO_SAFE_COMMAND on inputs that cannot be planned on (no data)


def _hold(status: Status, reason: str, own: OwnShip, **extra: object) -> PlannerOutput:
    heading = own.heading_enu_rad if math.isfinite(own.heading_enu_rad) else 0.0
    return PlannerOutput(status, reason, heading, 0.0, **extra)  # type: ignore[arg-type]


# Local-frame coordinates beyond this are a frame or units mistake (the local frame is a
# tangent plane: 1000 km is already far beyond its use); bounding them keeps d^n finite.
MAX_COORDINATE_M = 1e6
MAX_SPEED_MPS = 100.0


def _bad_input(inputs: PlannerInputs) -> str | None:
    """Why the inputs cannot be planned on, or None. Names the field and the allowed range."""
    own, goal = inputs.own, inputs.goal
    lim = MAX_COORDINATE_M
    if (
        -lim <= own.x_m <= lim
        and -lim <= own.y_m <= lim
        and -lim <= goal.x_m <= lim
        and -lim <= goal.y_m <= lim
        and math.isfinite(own.heading_enu_rad)
        and 0.0 <= own.speed_mps <= MAX_SPEED_MPS
        and 0.0 < goal.acceptance_radius_m <= lim
    ):
        return None  # the common case, checked without building the table below
    checks = (
        ("own.x_m", own.x_m, -lim, lim),
        ("own.y_m", own.y_m, -lim, lim),
        ("own.heading_enu_rad", own.heading_enu_rad, -math.inf, math.inf),
        ("own.speed_mps", own.speed_mps, 0.0, MAX_SPEED_MPS),
        ("goal.x_m", goal.x_m, -lim, lim),
        ("goal.y_m", goal.y_m, -lim, lim),
        ("goal.acceptance_radius_m", goal.acceptance_radius_m, 0.0, lim),
    )
    for name, value, low, high in checks:
        if not math.isfinite(value):
            return f"non-finite input {name}={value!r}"
        if not low <= value <= high:
            return f"input {name}={value!r} is outside [{low:g}, {high:g}]"
    return f"goal.acceptance_radius_m must be > 0, got {goal.acceptance_radius_m}"


def plan(
    inputs: PlannerInputs, params: PlannerParams, memory: PlannerMemory | None = None
) -> tuple[PlannerOutput, PlannerMemory]:
    """One planner step. Never raises on bad inputs: the status says what went wrong.

    The 2-vectors are plain float pairs and the per-obstacle work is a handful of array
    operations (`ObstacleSet.query_arrays`, `fields.repulsive_force_sums`,
    `fields.predictive_force_sums`): at tens of obstacles a step's cost is mostly fixed
    per-call overhead, so the step avoids small temporary arrays and objects.
    """
    memory = memory or PlannerMemory()
    own, goal, obstacles = inputs.own, inputs.goal, inputs.obstacles
    bad = _bad_input(inputs)
    if bad is not None:
        return _hold(Status.NO_SAFE_COMMAND, bad, own, bad_input=True), memory

    n_obstacles = len(obstacles)
    if n_obstacles:
        blocked = obstacles.first_within(goal.x_m, goal.y_m, params.goal_clearance_m)
        if blocked is not None:
            name = obstacles.names[blocked]
            return _hold(
                Status.NO_SAFE_COMMAND,
                f"goal ({goal.x_m:.1f}, {goal.y_m:.1f}) is inside or within "
                f"{params.goal_clearance_m} m of obstacle {name!r}; move the goal",
                own,
            ), memory

    q = (own.x_m, own.y_m)
    g = (goal.x_m, goal.y_m)
    goal_distance = math.hypot(g[0] - q[0], g[1] - q[1])
    nearest = ""
    min_clearance = math.inf
    if n_obstacles:
        closest, clearance, inside, tangent_lo, tangent_hi = obstacles.query_arrays(*q)
        if inside.any():
            nearest = obstacles.names[int(inside.argmax())]  # the first obstacle containing q
            return _hold(
                Status.INSIDE_OBSTACLE,
                f"vehicle is inside obstacle {nearest!r}",
                own,
                goal_distance_m=goal_distance,
                min_clearance_m=0.0,
                nearest_obstacle=nearest,
            ), memory
        i_near = int(clearance.argmin())
        nearest = obstacles.names[i_near]
        min_clearance = float(clearance[i_near])

    where = {
        "goal_distance_m": goal_distance,
        "min_clearance_m": min_clearance,
        "nearest_obstacle": nearest,
    }
    moving = inputs.moving if inputs.moving is not None else _NO_OBSTACLES
    traffic = inputs.traffic
    # Rule 9: in a charted channel, the lane, the channel traffic and its margins.
    chan = ChannelAdvice()
    if inputs.channels is not None and inputs.channels.channels:
        chan = channel_advice(own.x_m, own.y_m, own.heading_enu_rad, own.speed_mps, g,
                              inputs.channels, obstacles, moving, traffic,
                              params.cruise_speed_mps)
        if chan.margins_m and traffic is not None:
            moving = with_margins(moving, chan, traffic.params.safety_margin_m)
    n_moving = len(moving)
    inside_moving = ""
    if n_moving:
        m_closest, m_clearance, m_inside, _, _ = moving.query_arrays(*q)
        if m_inside.any():
            inside_moving = moving.names[int(m_inside.argmax())]  # the first containing q
            where.update(
                min_moving_clearance_m=0.0,
                nearest_moving=inside_moving,
                inside_moving=inside_moving,
            )
        else:
            j_near = int(m_clearance.argmin())
            where.update(
                min_moving_clearance_m=float(m_clearance[j_near]),
                nearest_moving=moving.names[j_near],
            )
    if goal_distance <= goal.acceptance_radius_m:
        return _hold(Status.REACHED, "goal reached", own, **where), PlannerMemory()

    seamanship_on = traffic is not None and traffic.params.enabled
    # A route round large, slow hulls, once the field makes no progress among them.
    route = memory.route if memory.goal_xy_m == g else ()
    if seamanship_on:
        assert traffic is not None
        route, blocked = route_step(q, g, route, memory.steps_without_progress, obstacles,
                                    moving, traffic, params)
        if blocked:
            return _hold(Status.STALLED, blocked, own, **where), memory
    g_field = route[0] if route else g  # the field steers for the next waypoint
    if chan.lane_goal_xy_m is not None and not route:
        g_field = chan.lane_goal_xy_m  # in a channel: for the lane line ahead
    progress_distance = route_length_m(q, route) if route else goal_distance
    # Seamanship: a give-way or stand-on manoeuvre turns the attraction onto its course.
    advice, sea_memory = Advice(), None
    if seamanship_on:
        assert traffic is not None
        if chan.handled:  # met in the lanes, not by an open-water manoeuvre
            traffic = replace(traffic, contacts=tuple(
                c for c in traffic.contacts if c.contact_id not in chan.handled))
        advice, sea_memory = advise(
            own.x_m, own.y_m, own.heading_enu_rad, own.speed_mps, g_field, traffic,
            params.cruise_speed_mps, params.min_speed_mps, memory.seamanship)
    g = g_field
    # Attractive + repulsive (eqs 1-4) -> ideal heading theta_v.
    f_att = fields.attractive_force_xy(q, g, params.k_att, params.d_goal_parabolic_m)
    if advice.course_enu_rad is not None:
        size = math.hypot(f_att[0], f_att[1])
        f_att = (size * math.cos(advice.course_enu_rad), size * math.sin(advice.course_enu_rad))
    rep1x = rep1y = rep2x = rep2y = 0.0
    if n_obstacles:
        rep1x, rep1y, rep2x, rep2y = fields.repulsive_force_sums(
            q, closest, clearance, g, params.k_rep, min(params.d_rep_m, chan.bank_range_m),
            params.rep_goal_exponent)
    ideal_x = f_att[0] + rep1x + rep2x
    ideal_y = f_att[1] + rep1y + rep2y
    mrep1x = mrep1y = mrep2x = mrep2y = 0.0
    # Static obstacles win: near one, a moving term may not push the vehicle toward it.
    yield_to_static = None
    if n_obstacles and min_clearance < params.d_rep_m:
        yield_to_static = _toward_static(q, closest[i_near], min_clearance, params.d_rep_m)
    if n_moving:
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
    if params.predictive and n_obstacles and not chan.channel:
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
    predicted = inputs.predicted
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
    terms = {"forces": forces, "heading_ideal_enu_rad": heading_ideal}

    force_norm = math.hypot(total_x, total_y)
    if not math.isfinite(force_norm):  # parameters so extreme that a force overflowed
        reason = "force overflowed: check the planner parameters"
        return _hold(Status.NO_SAFE_COMMAND, reason, own, **where), memory
    if force_norm < params.force_epsilon:
        reason = "net force vanished: local minimum"
        return _hold(Status.STALLED, reason, own, **where, **terms), memory

    # Progress watchdog: no approach by stall_progress_m within the window -> stalled.
    # Manoeuvring for traffic is not a local minimum: the watchdog starts afresh after it.
    # On a route, progress is measured along the route that is left.
    g = (goal.x_m, goal.y_m)
    if (memory.goal_xy_m == g and not advice.action and not chan.waiting
            and route == memory.route):
        best, idle = memory.best_goal_distance_m, memory.steps_without_progress
    else:  # a new goal (or route) starts the watchdog afresh
        best, idle = math.inf, 0
    if progress_distance < best - params.stall_progress_m:
        memory = PlannerMemory(g, progress_distance, 0, sea_memory, route)
    else:
        memory = PlannerMemory(g, best, idle + 1, sea_memory, route)
    if memory.steps_without_progress >= params.stall_window_steps:
        reason = f"no progress toward the goal for {params.stall_window_s:.0f} s: local minimum"
        return _hold(Status.STALLED, reason, own, **where, **terms), memory

    heading_desired = math.atan2(total_y, total_x)
    turn_ideal = ideal_turn(heading_desired, own.heading_enu_rad)
    turn = (
        angle_limit(turn_ideal, params.max_turn_per_step_rad) if params.angle_limit else turn_ideal
    )
    if params.velocity_adjustment:
        band = speed_band(turn_ideal, params.va_theta1_rad, params.va_theta2_rad)
        speed = velocity_adjustment(
            own.speed_mps,
            band,
            params.min_speed_mps,
            params.cruise_speed_mps,
            params.max_speed_mps,
            params.accel_mps2,
            params.decel_mps2,
            params.dt_s,
        )
    else:
        band, speed = SpeedBand.CONSTANT, params.cruise_speed_mps
    speed = _advised_speed(speed, own.speed_mps, advice, params)
    if chan.speed_cap_mps is not None and speed > chan.speed_cap_mps:  # speed before margins
        speed = max(chan.speed_cap_mps, min(speed, own.speed_mps - params.decel_mps2 * params.dt_s))
    heading = wrap_pi(own.heading_enu_rad + turn)
    reason = "; ".join(r for r in (chan.reason, advice.reason) if r)
    if inside_moving:
        reason = f"inside the safety margin of contact {inside_moving!r}: steering out of it"
    return PlannerOutput(
        Status.OK,
        reason,
        heading,
        speed,
        heading_ideal_enu_rad=heading_ideal,
        heading_desired_enu_rad=heading_desired,
        turn_ideal_rad=turn_ideal,
        turn_rad=turn,
        band=band,
        **where,  # type: ignore[arg-type]
        forces=forces,
        advice=advice,
        channel=chan,
    ), memory


def _advised_speed(speed_mps: float, own_speed_mps: float, advice: Advice,
                   params: PlannerParams) -> float:
    """Speed as an avoidance action: not reduced (stand-on: Algorithm 1 may still reach its
    V_max, the speed the give-way vessel sees us settle on) or capped (give-way), within the
    deceleration limit of Algorithm 1; below V_min down to a stop if the manoeuvre asks."""
    if advice.hold_speed:
        return max(speed_mps, min(own_speed_mps, params.max_speed_mps))
    if advice.speed_cap_mps is None or speed_mps <= advice.speed_cap_mps:
        return speed_mps
    return max(advice.speed_cap_mps, own_speed_mps - params.decel_mps2 * params.dt_s)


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

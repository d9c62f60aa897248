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

The force terms are summed in `forces.py`; the records a step reads and returns are in
`step_types.py`.
"""

from __future__ import annotations

import math
from dataclasses import replace

from papf_companion.planning.angles import wrap_pi
from papf_companion.planning.channel import ChannelAdvice, with_margins
from papf_companion.planning.forces import step_forces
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
from papf_companion.planning.seamanship import Advice, advise
from papf_companion.planning.step_types import (
    OwnShip,
    PlannerInputs,
    PlannerMemory,
    PlannerOutput,
    Status,
)

_NO_OBSTACLES = ObstacleSet([])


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
    static = None  # the chart seen from q, for the forces
    i_near = 0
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
        static = (closest, clearance, tangent_lo, tangent_hi)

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
    moving_query = None
    if n_moving:
        m_closest, m_clearance, m_inside, _, _ = moving.query_arrays(*q)
        moving_query = (m_closest, m_clearance, m_inside)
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
    # Attractive + repulsive (eqs 1-4) -> ideal heading theta_v; predictive (eqs 8-10) on it.
    forces, heading_ideal, total_x, total_y = step_forces(
        q, g, advice.course_enu_rad, static, i_near, moving, moving_query, inputs.predicted,
        chan, params)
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


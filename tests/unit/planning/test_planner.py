"""The planner's statuses: every case gives a clear status, never a crash or an endless loop."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from papf_companion.planning import (
    Goal,
    ObstacleSet,
    OwnShip,
    PlannerInputs,
    PlannerParams,
    Status,
    circle_polygon,
    plan,
)
from papf_companion.reproduction.kinematic import run_kinematic

ISLAND = ObstacleSet([circle_polygon(100.0, 0.0, 20.0)], ["island"])
NONE = ObstacleSet([])
FLAT = ObstacleSet([shapely.box(90.0, -20.0, 110.0, 20.0)], ["flat"])


def step(own: OwnShip, goal: Goal, obstacles: ObstacleSet = ISLAND, **kw):
    out, _ = plan(PlannerInputs(own, goal, obstacles), PlannerParams(**kw))
    return out


@pytest.mark.parametrize("quadrant", [(1, 1), (-1, 1), (-1, -1), (1, -1), (0, -1), (-1, 0)])
def test_ideal_heading_is_atan2_of_the_force_in_every_quadrant(quadrant) -> None:
    """Eq 4c's arctan(Fx/Fy) would be wrong in three quadrants; atan2(Fy, Fx) is right."""
    gx, gy = 300.0 * quadrant[0], 200.0 * quadrant[1]
    out = step(OwnShip(0, 0, 0, 2), Goal(gx, gy), NONE, angle_limit=False)
    assert out.status is Status.OK
    assert out.heading_ideal_enu_rad == pytest.approx(math.atan2(gy, gx))
    assert out.heading_enu_rad == pytest.approx(math.atan2(gy, gx))


def test_no_obstacles_goes_straight_to_the_goal() -> None:
    run = run_kinematic(OwnShip(0, 0, 0.0, 2), Goal(300, 100, 5), NONE, PlannerParams(), 5000)
    assert run.metrics.reached
    straight = math.hypot(300, 100) - 5
    assert straight <= run.metrics.path_length_m < straight * 1.05


def test_goal_inside_an_obstacle_is_no_safe_command_naming_it() -> None:
    out = step(OwnShip(0, 0, 0, 2), Goal(100, 0))
    assert out.status is Status.NO_SAFE_COMMAND
    assert "island" in out.reason and out.speed_mps == 0.0


def test_goal_touching_an_obstacle_is_no_safe_command() -> None:
    box = ObstacleSet([shapely.box(50, -10, 70, 10)], ["pier"])
    out = step(OwnShip(0, 0, 0, 2), Goal(50.0, 0.0), box)
    assert out.status is Status.NO_SAFE_COMMAND and "pier" in out.reason
    assert step(OwnShip(0, 0, 0, 2), Goal(49.0, 0.0), box).status is Status.OK


def test_start_inside_an_obstacle() -> None:
    out = step(OwnShip(100, 5, 0, 2), Goal(300, 0))
    assert out.status is Status.INSIDE_OBSTACLE and "island" in out.reason
    assert out.speed_mps == 0.0


def test_reached_inside_the_acceptance_radius() -> None:
    out = step(OwnShip(297, 1, 0, 2), Goal(300, 0, 5.0))
    assert out.status is Status.REACHED and out.speed_mps == 0.0


@pytest.mark.parametrize(
    "own",
    [
        OwnShip(math.nan, 0, 0, 2),
        OwnShip(0, math.inf, 0, 2),
        OwnShip(0, 0, math.nan, 2),
        OwnShip(0, 0, 0, -math.inf),
    ],
)
def test_non_finite_inputs_are_no_safe_command_naming_the_field(own: OwnShip) -> None:
    out = step(own, Goal(300, 0))
    assert out.status is Status.NO_SAFE_COMMAND
    assert "non-finite input own." in out.reason
    assert math.isfinite(out.heading_enu_rad) and out.speed_mps == 0.0


@pytest.mark.parametrize(
    ("goal", "field"),
    [
        (Goal(math.nan, 0), "goal.x_m"),
        (Goal(0, math.inf), "goal.y_m"),
        (Goal(300, 0, math.nan), "goal.acceptance_radius_m"),
        (Goal(300, 0, 0.0), "goal.acceptance_radius_m"),
        (Goal(1e160, 0), "goal.x_m"),
        (Goal(1.7e308, 1.7e308), "goal.x_m"),
    ],
)
def test_bad_goal_fields_are_no_safe_command_naming_the_field(goal: Goal, field: str) -> None:
    for variant in ("tapf", "papf"):
        out, _ = plan(
            PlannerInputs(OwnShip(0, 0, 0, 2), goal, ISLAND), PlannerParams.for_variant(variant)
        )
        assert out.status is Status.NO_SAFE_COMMAND
        assert field in out.reason and out.speed_mps == 0.0


@pytest.mark.parametrize("speed", [-5.0, 1e3])
def test_out_of_range_own_speed_is_no_safe_command(speed: float) -> None:
    out = step(OwnShip(0, 0, 0, speed), Goal(300, 0))
    assert out.status is Status.NO_SAFE_COMMAND and "own.speed_mps" in out.reason


def test_vehicle_exactly_on_an_outline_is_inside() -> None:
    box = ObstacleSet([shapely.box(50, -10, 70, 10)], ["pier"])
    out = step(OwnShip(50.0, 0.0, 0, 2), Goal(300, 0), box)
    assert out.status is Status.INSIDE_OBSTACLE


def test_a_lagoon_counts_as_part_of_its_island() -> None:
    """Holes are filled: the outline is the shore, a boat in the lagoon is inside."""
    atoll = circle_polygon(0, 0, 50).difference(circle_polygon(0, 0, 30))
    obstacles = ObstacleSet([atoll], ["atoll"])
    assert not obstacles.polygons[0].interiors
    assert step(OwnShip(-10, 0, 0, 2), Goal(300, 0), obstacles).status is Status.INSIDE_OBSTACLE
    out = step(OwnShip(-70, 0, 0, 2), Goal(300, 0), obstacles)
    assert out.status is Status.OK and out.min_clearance_m == pytest.approx(20.0, abs=0.2)


def test_headings_far_outside_pi_are_wrapped() -> None:
    out = step(OwnShip(0, 0, 41 * math.pi, 2), Goal(300, 0), NONE)
    assert out.status is Status.OK and -math.pi < out.heading_enu_rad <= math.pi


def test_goal_at_the_vehicle_is_reached() -> None:
    assert step(OwnShip(300, 0, 0, 0), Goal(300, 0), NONE).status is Status.REACHED


@pytest.mark.filterwarnings("ignore:overflow:RuntimeWarning", "ignore:invalid:RuntimeWarning")
def test_overflowing_forces_are_no_safe_command_not_an_exception() -> None:
    params = PlannerParams(k_rep=1e300, rep_goal_exponent=4.0)
    out, _ = plan(PlannerInputs(OwnShip(75, 0, 0, 2), Goal(9e5, 0), ISLAND), params)
    assert out.status is Status.NO_SAFE_COMMAND and "overflow" in out.reason


def test_collinear_tapf_stalls_with_a_status_and_papf_gets_round() -> None:
    """Start, flat-faced obstacle and goal on one line: the TAPF gradient has no lateral part."""
    start, goal = OwnShip(0, 0, 0.0, 2.0), Goal(250, 0, 5)
    tapf = run_kinematic(start, goal, FLAT, PlannerParams.for_variant("tapf"), 5000)
    assert tapf.metrics.status == "stalled"
    assert "local minimum" in tapf.metrics.reason
    assert tapf.metrics.steps < 5000  # detected by the watchdog, not by the step cap
    papf = run_kinematic(start, goal, FLAT, PlannerParams.for_variant("papf"), 5000)
    assert papf.metrics.reached and papf.metrics.min_clearance_m > 0


def test_exactly_cancelling_forces_report_a_local_minimum() -> None:
    """Where attraction and repulsion cancel, the planner says so instead of steering."""
    params = PlannerParams.for_variant("tapf")
    goal = Goal(1000.0, 0.0)  # behind the wall: pulled east, pushed west

    def net_fx(face_x: float) -> float:
        wall = ObstacleSet([shapely.box(face_x, -50.0, face_x + 10.0, 50.0)])
        out = step(
            OwnShip(0, 0, 0, 2),
            goal,
            wall,
            angle_limit=False,
            velocity_adjustment=False,
            predictive=False,
        )
        return out.forces.total[0]

    lo, hi = 1.0, params.d_rep_m - 1e-6  # repulsion wins near the wall, attraction far from it
    assert net_fx(lo) < 0 < net_fx(hi)
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if (net_fx(mid) < 0) == (net_fx(lo) < 0):
            lo = mid
        else:
            hi = mid
    wall = ObstacleSet([shapely.box(lo, -50.0, lo + 10.0, 50.0)])
    out, _ = plan(PlannerInputs(OwnShip(0, 0, 0, 2), goal, wall), params)
    assert out.status is Status.STALLED
    assert "local minimum" in out.reason and out.speed_mps == 0.0


def test_step_cap_ends_every_run() -> None:
    run = run_kinematic(OwnShip(0, 0, 0, 2), Goal(1000, 0), NONE, PlannerParams(), 10)
    assert run.metrics.steps == 10 and run.metrics.status == "step_cap"
    assert "step cap" in run.metrics.reason


def test_many_obstacles_still_plan() -> None:
    rng = np.random.default_rng(3)
    polys = [
        circle_polygon(float(x), float(y), 4.0, vertices=16)
        for x, y in rng.uniform(50, 950, size=(300, 2))
    ]
    merged = shapely.unary_union(polys)
    obstacles = ObstacleSet.from_geometries([merged])
    out = step(OwnShip(0, 0, 0, 2), Goal(1100, 1100), obstacles)
    assert out.status is Status.OK and math.isfinite(out.heading_enu_rad)
    assert len(obstacles) > 100


def test_diagnostics_carry_each_force_term() -> None:
    out = step(OwnShip(60, 2, 0, 2), Goal(300, 0))
    f = out.forces
    assert f.attractive[0] > 0
    assert f.repulsive_1[0] < 0  # the island ahead pushes back
    assert math.hypot(*f.predictive_2) > 0
    total = f.total
    assert math.atan2(total[1], total[0]) == pytest.approx(out.heading_desired_enu_rad)
    assert out.nearest_obstacle == "island" and out.min_clearance_m == pytest.approx(20.0, abs=0.1)


def test_angle_limit_caps_every_turn() -> None:
    p = PlannerParams.for_variant("al")
    run = run_kinematic(OwnShip(0, 0, math.pi, 2), Goal(300, 20), ISLAND, p, 5000)
    assert run.metrics.reached
    assert run.metrics.max_turn_deg_per_step <= math.degrees(p.max_turn_per_step_rad) + 1e-9

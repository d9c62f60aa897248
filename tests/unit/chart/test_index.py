"""The chart's spatial index: the subset it gives is exactly the outlines in range, and a
planner step on that subset steers as a step on the whole chart does."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from papf_companion.chart import ChartIndex, planner_range_m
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
from papf_companion.planning.angles import wrap_pi


def scattered(n: int, side_m: float, seed: int = 1) -> ObstacleSet:
    rng = np.random.default_rng(seed)
    centres = rng.uniform(0.0, side_m, (n, 2))
    radii = rng.uniform(3.0, 20.0, n)
    return ObstacleSet([circle_polygon(float(x), float(y), float(r), vertices=16)
                        for (x, y), r in zip(centres, radii, strict=True)])


def test_the_subset_is_exactly_the_outlines_in_range() -> None:
    obstacles = scattered(2000, 5000.0)
    index = ChartIndex(obstacles)
    rng = np.random.default_rng(2)
    geoms = np.array(obstacles.polygons, dtype=object)
    for x, y in rng.uniform(0.0, 5000.0, (20, 2)):
        for range_m in (0.0, 50.0, 400.0):
            brute = np.flatnonzero(shapely.distance(geoms, shapely.Point(x, y)) <= range_m)
            got = index.indices_in_range(float(x), float(y), range_m)
            assert got.tolist() == brute.tolist()
    subset = index.in_range(2500.0, 2500.0, 400.0)
    assert subset.names == tuple(obstacles.names[i] for i in
                                 index.indices_in_range(2500.0, 2500.0, 400.0))


def test_the_same_neighbourhood_gives_the_same_set_object() -> None:
    index = ChartIndex(scattered(500, 3000.0))
    a = index.in_range(1500.0, 1500.0, 300.0)
    b = index.in_range(1500.5, 1500.0, 300.0)
    assert a is b or a.names != b.names
    far = index.in_range(100.0, 100.0, 300.0)
    assert far is not a and far.names != a.names


def test_obstacles_at_the_goal_are_kept_so_the_planner_still_sees_a_blocked_goal() -> None:
    obstacles = ObstacleSet([circle_polygon(0.0, 0.0, 5.0), circle_polygon(2000.0, 0.0, 5.0)],
                            ["near", "at goal"])
    index = ChartIndex(obstacles)
    params = PlannerParams()
    goal = Goal(2000.0, 3.0, acceptance_radius_m=5.0)
    subset = index.in_range(30.0, 0.0, planner_range_m(params), (goal.x_m, goal.y_m),
                            params.goal_clearance_m)
    assert subset.names == ("near", "at goal")
    out, _ = plan(PlannerInputs(OwnShip(30.0, 0.0, 0.0, 2.0), goal, subset), params)
    assert out.status is Status.NO_SAFE_COMMAND and "at goal" in out.reason


def test_planner_range_covers_the_repulsive_and_predictive_reach() -> None:
    params = PlannerParams()
    reach = planner_range_m(params)
    assert reach >= params.d_rep_m
    k = params.k_prd * math.exp(-reach / params.d_prd_m)
    assert k <= 1e-3 * params.k_att * params.d_goal_parabolic_m * (1 + 1e-9)
    no_prd = PlannerParams(predictive=False)
    assert planner_range_m(no_prd) == no_prd.d_rep_m
    with pytest.raises(ValueError, match="force_share"):
        planner_range_m(params, 0.0)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_a_step_on_the_subset_steers_as_a_step_on_the_whole_chart(seed: int) -> None:
    params = PlannerParams()
    obstacles = scattered(3000, 8000.0, seed)
    index = ChartIndex(obstacles)
    union = shapely.union_all(obstacles.polygons)
    rng = np.random.default_rng(seed + 10)
    reach = planner_range_m(params)
    compared = 0
    worst = 0.0
    while compared < 40:
        x, y = (float(v) for v in rng.uniform(500.0, 7500.0, 2))
        gx, gy = (float(v) for v in rng.uniform(500.0, 7500.0, 2))
        if union.distance(shapely.Point(x, y)) < 3.0 or union.distance(
                shapely.Point(gx, gy)) < 5.0:
            continue
        own = OwnShip(x, y, float(rng.uniform(-math.pi, math.pi)), 2.0)
        goal = Goal(gx, gy, acceptance_radius_m=5.0)
        full, _ = plan(PlannerInputs(own, goal, obstacles), params)
        near = index.in_range(x, y, reach, (gx, gy), params.goal_clearance_m)
        assert len(near) < len(obstacles) / 10
        part, _ = plan(PlannerInputs(own, goal, near), params)
        assert part.status is full.status
        assert part.speed_mps == pytest.approx(full.speed_mps, abs=1e-6)
        worst = max(worst, abs(wrap_pi(part.heading_desired_enu_rad
                                       - full.heading_desired_enu_rad)))
        compared += 1
    assert worst < math.radians(0.5)


def test_nothing_in_range_is_an_empty_set_the_planner_takes() -> None:
    index = ChartIndex(ObstacleSet([circle_polygon(0.0, 0.0, 5.0)]))
    empty = index.in_range(1000.0, 1000.0, 100.0)
    assert len(empty) == 0
    out, _ = plan(PlannerInputs(OwnShip(1000.0, 1000.0, 0.0, 2.0), Goal(1100.0, 1000.0, 5.0),
                                empty), PlannerParams())
    assert out.status is Status.OK
    assert len(ChartIndex(ObstacleSet([])).in_range(0.0, 0.0, 10.0)) == 0
    with pytest.raises(ValueError, match="range_m"):
        index.in_range(0.0, 0.0, math.nan)

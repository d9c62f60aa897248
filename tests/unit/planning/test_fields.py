"""Each force term against a finite-difference gradient of its potential."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from papf_companion.planning import ObstacleSet, circle_polygon
from papf_companion.planning import fields as f

H = 1e-5


def fd_grad(fun, q: np.ndarray, h: float = H) -> np.ndarray:
    """Central finite-difference gradient of a scalar function of a 2-vector."""
    g = np.zeros(2)
    for i in range(2):
        dq = np.zeros(2)
        dq[i] = h
        g[i] = (fun(q + dq) - fun(q - dq)) / (2 * h)
    return g


@pytest.mark.parametrize("q", [(3.0, 4.0), (-7.0, 2.0), (150.0, -80.0), (-30.0, -300.0)])
def test_attractive_force_is_minus_gradient_in_both_regimes(q: tuple[float, float]) -> None:
    goal = np.array([10.0, -5.0])
    qv = np.array(q)
    force = f.attractive_force(qv, goal, 1.3, 20.0)
    grad = fd_grad(lambda p: f.attractive_potential(p, goal, 1.3, 20.0), qv)
    np.testing.assert_allclose(force, -grad, rtol=1e-6, atol=1e-6)


def test_attractive_force_magnitude_is_constant_beyond_d_g() -> None:
    goal = np.zeros(2)
    for d in (25.0, 100.0, 1000.0):
        force = f.attractive_force(np.array([d, 0.0]), goal, 2.0, 20.0)
        assert math.hypot(*force) == pytest.approx(40.0)
        assert force[0] < 0.0  # toward the goal


def _rep_potential(obstacles: ObstacleSet, goal: np.ndarray, k: float, d_o: float, n: float):
    def fun(p: np.ndarray) -> float:
        rho = obstacles.distances(p[0], p[1])
        d = math.hypot(*(goal - p))
        return float(f.repulsive_potential(rho, d, k, d_o, n).sum())

    return fun


@pytest.mark.parametrize("n", [0.0, 1.0, 2.0])
@pytest.mark.parametrize(
    ("poly", "q"),
    [
        (circle_polygon(0.0, 0.0, 10.0, vertices=256), (14.0, 3.0)),
        (shapely.box(-10, -10, 10, 10), (13.0, 2.0)),  # closest point on an edge
        (shapely.box(-10, -10, 10, 10), (14.0, 16.0)),  # closest point a vertex
        (shapely.Polygon([(0, 0), (20, 0), (20, 20), (10, 5), (0, 20)]), (13.0, 12.0)),  # concave
    ],
)
def test_repulsive_forces_sum_to_minus_gradient(poly, q, n: float) -> None:
    obstacles = ObstacleSet([poly])
    goal = np.array([60.0, 40.0])
    qv = np.array(q)
    k, d_o = 50.0, 15.0
    query = obstacles.query(*qv)
    f1, f2 = f.repulsive_forces(qv, query.closest_xy_m, query.clearance_m, goal, k, d_o, n)
    grad = fd_grad(_rep_potential(obstacles, goal, k, d_o, n), qv)
    np.testing.assert_allclose(f1[0] + f2[0], -grad, rtol=1e-5, atol=1e-7)


def test_repulsive_directions_are_the_derived_ones_not_eq3c_3d() -> None:
    """F_rep1 points from the obstacle to the vehicle, F_rep2 from the vehicle to the goal."""
    obstacles = ObstacleSet([circle_polygon(0.0, 0.0, 10.0)])
    q = np.array([0.0, 15.0])  # north of the obstacle
    goal = np.array([100.0, 15.0])  # east of the vehicle
    query = obstacles.query(*q)
    f1, f2 = f.repulsive_forces(q, query.closest_xy_m, query.clearance_m, goal, 50.0, 25.0, 2.0)
    assert f1[0, 1] > 0 and abs(f1[0, 0]) < 1e-6 * abs(f1[0, 1])  # north: away from obstacle
    assert f2[0, 0] > 0 and abs(f2[0, 1]) < 1e-9  # east: toward the goal


def test_repulsion_is_zero_beyond_d_o() -> None:
    obstacles = ObstacleSet([circle_polygon(0.0, 0.0, 10.0)])
    q = np.array([0.0, 40.0])
    query = obstacles.query(*q)
    f1, f2 = f.repulsive_forces(q, query.closest_xy_m, query.clearance_m, np.ones(2), 50, 25, 2)
    assert not f1.any() and not f2.any()


def _prd_setup(poly, q, heading_v):
    obstacles = ObstacleSet([poly])
    query = obstacles.query(*q)
    tb, dev = f.bisector_deviation(query.tangent_lo_rad, query.tangent_hi_rad, heading_v)
    return obstacles, query, tb, dev


def _prd_potential(obstacles: ObstacleSet, heading_v: float, k: float, d: float):
    def fun(p: np.ndarray) -> float:
        qq = obstacles.query(p[0], p[1])
        _, dev = f.bisector_deviation(qq.tangent_lo_rad, qq.tangent_hi_rad, heading_v)
        return float(f.predictive_potential(qq.clearance_m, dev, k, d).sum())

    return fun


@pytest.mark.parametrize(
    ("q", "heading_v"), [((-80.0, 7.0), 0.05), ((-60.0, -20.0), 0.6), ((30.0, 90.0), -1.2)]
)
def test_predictive_force1_is_the_radial_part_of_the_gradient(q, heading_v: float) -> None:
    """Around a circle the bearing to the centre is unchanged by a radial move, so the
    finite-difference gradient's radial part is F_prd1 alone; both directions come from
    shapely distances, independently of the planner's closest-point formula."""
    poly = circle_polygon(0.0, 0.0, 20.0, vertices=512)
    qv = np.array(q)
    obstacles, query, tb, dev = _prd_setup(poly, qv, heading_v)
    k, d = 54.4, 60.0
    f1, _ = f.predictive_forces(qv, query.closest_xy_m, query.clearance_m, tb, dev, k, d)
    grad_rho = fd_grad(lambda p: float(obstacles.distances(p[0], p[1])[0]), qv)
    grad_rho /= np.linalg.norm(grad_rho)
    grad_u = fd_grad(_prd_potential(obstacles, heading_v, k, d), qv, h=1e-4)
    radial = -float(grad_u @ grad_rho)
    assert math.hypot(*f1[0]) == pytest.approx(radial, rel=2e-3)
    np.testing.assert_allclose(f1[0] / math.hypot(*f1[0]), grad_rho, atol=1e-6)


@pytest.mark.parametrize(
    ("poly", "q", "heading_v"),
    [
        (shapely.box(60, -20, 100, 20), (0.0, 5.0), 0.0),
        (shapely.box(60, -20, 100, 20), (10.0, -40.0), 0.5),
        (circle_polygon(200, 0, 60).difference(circle_polygon(170, 0, 55)), (0.0, 3.0), 0.0),
        (circle_polygon(200, 0, 60).difference(circle_polygon(170, 0, 55)), (60.0, -30.0), 0.2),
    ],
)
def test_predictive_force2_descends_the_potential_for_polygons(poly, q, heading_v) -> None:
    """For any outline F_prd2 lies along the bearing part of -grad U_prd (the two tangent
    vertices need not be equidistant, so not exactly): it always descends the potential."""
    qv = np.array(q)
    obstacles, query, tb, dev = _prd_setup(poly, qv, heading_v)
    f1, f2 = f.predictive_forces(qv, query.closest_xy_m, query.clearance_m, tb, dev, 54.4, 60.0)
    grad = fd_grad(_prd_potential(obstacles, heading_v, 54.4, 60.0), qv, h=1e-4)
    bearing_part = -grad - f1[0]
    cos = float(bearing_part @ f2[0]) / (np.linalg.norm(bearing_part) * np.linalg.norm(f2[0]))
    assert cos > 0.9


@pytest.mark.parametrize(
    ("q", "heading_v"), [((-80.0, 7.0), 0.05), ((-60.0, -20.0), 0.6), ((30.0, 90.0), -1.2)]
)
def test_predictive_force2_magnitude_and_direction_from_the_gradient(q, heading_v) -> None:
    """|F_prd2| = |dU/d(dev)| (eq 9d); its direction is that of the Cartesian gradient's
    bearing part: for a circle that part is exactly U * |grad theta_tb| = U / r along F_prd2."""
    centre = np.zeros(2)
    poly = circle_polygon(*centre, 20.0, vertices=512)
    qv = np.array(q)
    obstacles, query, tb, dev = _prd_setup(poly, qv, heading_v)
    k, d = 54.4, 60.0
    f1, f2 = f.predictive_forces(qv, query.closest_xy_m, query.clearance_m, tb, dev, k, d)
    rho = query.clearance_m
    dudev = (
        f.predictive_potential(rho, dev + H, k, d) - f.predictive_potential(rho, dev - H, k, d)
    )[0] / (2 * H)
    assert math.hypot(*f2[0]) == pytest.approx(abs(dudev), rel=1e-6)
    grad = fd_grad(_prd_potential(obstacles, heading_v, k, d), qv, h=1e-4)
    bearing_part = -grad - f1[0]
    r = math.hypot(*(qv - centre))
    expected = f2[0] / r
    np.testing.assert_allclose(bearing_part, expected, atol=1e-3 * math.hypot(*expected))


def test_predictive_force2_steers_away_from_the_side_the_obstacle_is_on() -> None:
    poly = circle_polygon(100.0, 0.0, 20.0)
    q = np.zeros(2)
    for heading_v, expect_north in ((-0.1, False), (0.1, True)):
        # Obstacle centre (bearing 0) is left of a heading of -0.1 rad: push right (south).
        _, query, tb, dev = _prd_setup(poly, q, heading_v)
        _, f2 = f.predictive_forces(q, query.closest_xy_m, query.clearance_m, tb, dev, 50, 60)
        assert bool(f2[0, 1] > 0) is expect_north


def test_predictive_potential_decays_with_distance_and_deviation() -> None:
    u = f.predictive_potential(np.array([0.0, 60.0, 60.0]), np.array([0.0, 0.0, 1.0]), 10.0, 60.0)
    assert u[0] == pytest.approx(10.0)
    assert u[1] == pytest.approx(10.0 / math.e)
    assert u[2] == pytest.approx(10.0 / math.e**2)


def test_planner_force_terms_equal_the_reference_field_functions() -> None:
    """The planner's summed per-step path gives what the per-obstacle field functions give."""
    from papf_companion.planning import Goal, OwnShip, PlannerInputs, PlannerParams, plan

    rng = np.random.default_rng(7)
    polys = [
        circle_polygon(float(x), float(y), float(r), vertices=16)
        for x, y, r in zip(
            rng.uniform(-150, 150, 40),
            rng.uniform(-150, 150, 40),
            rng.uniform(3, 12, 40),
            strict=True,
        )
    ]
    obstacles = ObstacleSet.from_geometries([shapely.unary_union(polys)])
    params = PlannerParams()
    checked = 0
    for qx, qy in rng.uniform(-160, 160, size=(300, 2)):
        goal = np.array([400.0, 50.0])
        out, _ = plan(PlannerInputs(OwnShip(qx, qy, 0.3, 2.0), Goal(*goal), obstacles), params)
        if out.status.value != "ok":
            continue
        q = np.array([qx, qy])
        query = obstacles.query(qx, qy)
        att = f.attractive_force(q, goal, params.k_att, params.d_goal_parabolic_m)
        r1, r2 = f.repulsive_forces(
            q,
            query.closest_xy_m,
            query.clearance_m,
            goal,
            params.k_rep,
            params.d_rep_m,
            params.rep_goal_exponent,
        )
        ideal = att + r1.sum(axis=0) + r2.sum(axis=0)
        tb, dev = f.bisector_deviation(
            query.tangent_lo_rad, query.tangent_hi_rad, math.atan2(ideal[1], ideal[0])
        )
        p1, p2 = f.predictive_forces(
            q, query.closest_xy_m, query.clearance_m, tb, dev, params.k_prd, params.d_prd_m
        )
        terms = out.forces
        np.testing.assert_allclose(terms.attractive, att, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(terms.repulsive_1, r1.sum(axis=0), rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(terms.repulsive_2, r2.sum(axis=0), rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(terms.predictive_1, p1.sum(axis=0), rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(terms.predictive_2, p2.sum(axis=0), rtol=1e-9, atol=1e-9)
        checked += 1
    assert checked > 200

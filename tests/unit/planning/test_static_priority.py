"""Static obstacles win: a vessel's field may not push the boat onto a bank."""

from __future__ import annotations

import math

from shapely.geometry import Polygon

from papf_companion.planning import Goal, ObstacleSet, OwnShip, PlannerInputs, PlannerParams, plan
from papf_companion.planning.moving import moving_obstacles
from papf_companion.planning.moving_inputs import MovingContact, MovingParams

PAPER = MovingParams(seamanship=False)  # the yield acts on the paper's predictive terms
BANK = Polygon([(12.0, -100.0), (200.0, -100.0), (200.0, 900.0), (12.0, 900.0)])


def step(x_m: float, with_bank: bool) -> tuple[float, float]:
    """Net planner force (x) for an own ship at x_m heading north, a vessel passing west."""
    own = OwnShip(x_m, 0.0, math.pi / 2, 2.0)
    ferry = MovingContact("ferry", -10.0, 40.0, 0.0, -3.0, 25.0, 7.0)
    picture, _ = moving_obstacles(own, (0.0, 2.0), [ferry], PAPER, None)
    statics = ObstacleSet([BANK], ["bank"]) if with_bank else ObstacleSet([], [])
    inputs = PlannerInputs(own, Goal(x_m, 800.0), statics, moving=picture.current,
                           predicted=picture.predicted)
    out, _ = plan(inputs, PlannerParams())
    f = out.forces
    toward_bank = f.moving_repulsive_1[0] + f.moving_repulsive_2[0] + \
        f.moving_predictive_1[0] + f.moving_predictive_2[0]
    return toward_bank, out.heading_desired_enu_rad


def test_moving_terms_lose_their_push_toward_a_near_bank() -> None:
    free, _ = step(6.0, with_bank=False)
    near, _ = step(6.0, with_bank=True)  # 6 m from the bank
    assert free > 0.0  # the vessel pushes us east, toward where the bank is
    assert 0.0 <= near < 0.5 * free  # most of that push is gone next to the bank


def test_far_from_the_bank_the_moving_terms_are_untouched() -> None:
    far_free, _ = step(-60.0, with_bank=False)
    far, _ = step(-60.0, with_bank=True)  # 72 m from the bank: beyond d_rep
    assert far == far_free


def test_several_vessels_near_one_static_obstacle() -> None:
    """The yield uses the nearest *static* obstacle even when a later vessel is nearest."""
    own = OwnShip(6.0, 0.0, math.pi / 2, 2.0)
    far = MovingContact("far", -150.0, 300.0, 0.0, -2.0, 12.0, 4.0)
    near = MovingContact("near", -10.0, 40.0, 0.0, -3.0, 25.0, 7.0)
    picture, _ = moving_obstacles(own, (0.0, 2.0), [far, near], PAPER, None)
    inputs = PlannerInputs(own, Goal(6.0, 800.0), ObstacleSet([BANK], ["bank"]),
                           moving=picture.current, predicted=picture.predicted)
    out, _ = plan(inputs, PlannerParams())
    assert out.nearest_obstacle == "bank"
    assert out.nearest_moving == "near"
    assert out.status.value == "ok"

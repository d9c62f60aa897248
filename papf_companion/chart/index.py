"""The obstacles in range of a position, from a spatial index over the whole chart.

A planner step costs in proportion to the obstacles it is given (every outline's closest
point and tangents). Far obstacles add nothing it can notice: the repulsive field ends at
d_rep, and the predictive potential falls as exp(-rho / d_prd). So before each step the caller
asks `ChartIndex.in_range` for the obstacles within `planner_range_m(params)` of the boat (an
STRtree query, logarithmic in the chart's size) and plans on that subset. The subset is
remembered: while the boat moves within one neighbourhood it is the same set, so the planner's
per-set memo (`first_within`) and the outlines' preparation carry over from step to step.
"""

from __future__ import annotations

import math

import numpy as np
import shapely

from papf_companion.planning.obstacles import ObstacleSet
from papf_companion.planning.params import PlannerParams

FORCE_SHARE = 1e-3
"""An obstacle whose predictive push is below this share of the far-field goal pull (k_att
d_g) is out of range: one such obstacle turns the heading by at most ~0.06 degrees."""


def planner_range_m(params: PlannerParams, force_share: float = FORCE_SHARE) -> float:
    """The distance beyond which no static obstacle changes a planner step noticeably.

    The predictive potential is k_prd exp(-rho/d_prd - |dev|) <= k_prd exp(-rho/d_prd), and
    its force (U/d_prd, radial, plus the lateral part of the same size) is below
    `force_share` k_att d_g beyond rho = d_prd ln(k_prd / (force_share k_att d_g d_prd)),
    counted generously (without the 1/d_prd) here. Never less than the repulsive range d_rep.
    """
    if not 0.0 < force_share < 1.0:
        raise ValueError(f"force_share must be in (0, 1), got {force_share!r}")
    reach = params.d_rep_m
    if params.predictive:
        pull = params.k_att * params.d_goal_parabolic_m
        ratio = params.k_prd / (force_share * pull)
        if ratio > 1.0:
            reach = max(reach, params.d_prd_m * math.log(ratio))
    return float(reach)


class ChartIndex:
    """An STRtree over an ObstacleSet's outlines; `in_range` gives the subset near a point."""

    def __init__(self, obstacles: ObstacleSet) -> None:
        self.obstacles = obstacles
        self._polygons = obstacles.polygons
        self._names = obstacles.names
        self._tree = shapely.STRtree(list(self._polygons))
        self._last_key: bytes | None = None
        self._last: ObstacleSet = ObstacleSet([])

    def __len__(self) -> int:
        return len(self._polygons)

    def indices_in_range(self, x_m: float, y_m: float, range_m: float,
                         goal_xy_m: tuple[float, float] | None = None,
                         goal_clearance_m: float = 0.0) -> np.ndarray:
        """Sorted indices of the outlines within `range_m` of (x_m, y_m) (inside counts),
        plus those within `goal_clearance_m` of the goal (the planner checks the goal)."""
        if not (math.isfinite(range_m) and range_m >= 0.0):
            raise ValueError(f"range_m must be a finite number >= 0, got {range_m!r}")
        if not len(self._polygons):
            return np.zeros(0, dtype=np.intp)
        near = self._tree.query(shapely.Point(x_m, y_m), predicate="dwithin", distance=range_m)
        if goal_xy_m is not None:
            at_goal = self._tree.query(shapely.Point(*goal_xy_m), predicate="dwithin",
                                       distance=goal_clearance_m)
            if at_goal.size:
                near = np.union1d(near, at_goal)
        return np.sort(near).astype(np.intp)

    def in_range(self, x_m: float, y_m: float, range_m: float,
                 goal_xy_m: tuple[float, float] | None = None,
                 goal_clearance_m: float = 0.0) -> ObstacleSet:
        """The obstacles for one planner step at (x_m, y_m), in the chart's order.

        The same subset as last time is the same ObstacleSet object (its memo kept).
        """
        idx = self.indices_in_range(x_m, y_m, range_m, goal_xy_m, goal_clearance_m)
        key = idx.tobytes()
        if key != self._last_key:
            # The outlines were checked (and prepared) when the whole set was built.
            self._last = ObstacleSet.from_valid([self._polygons[i] for i in idx],
                                                [self._names[i] for i in idx])
            self._last_key = key
        return self._last

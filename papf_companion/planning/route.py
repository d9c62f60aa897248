"""A way through a field of large, slow hulls: a grid search round their footprints.

The potential field is local: among several hulls hundreds of metres long (ArduPilot's
simulated AIS reports up to 512 x 44 m, many not moving) the repulsive and attractive forces
can balance in a bay between them and the boat makes no progress. When that happens the
planner asks this module for a route: an 8-connected A* search on a grid over the footprints
(grown by a clearance), shortened by line of sight to a few waypoints. The planner then
steers for the waypoints (the field still acts round every outline), or, when no route
exists, reports which outlines close the way. Pure: shapely and numpy, no I/O.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
import shapely
from shapely.geometry import LineString, Polygon
from shapely.ops import unary_union

if TYPE_CHECKING:
    from papf_companion.planning.obstacles import ObstacleSet
    from papf_companion.planning.params import PlannerParams
    from papf_companion.planning.traffic import Traffic

MAX_CELLS = 250_000  # the grid is coarsened to stay below this
WAYPOINT_REACHED_M = 15.0  # a route waypoint counts as passed this close


def find_route(start_xy_m: tuple[float, float], goal_xy_m: tuple[float, float],
               outlines: Sequence[Polygon], clearance_m: float, cell_m: float = 10.0,
               pad_m: float = 300.0) -> list[tuple[float, float]] | None:
    """Waypoints from start to goal (goal last, start excluded) keeping `clearance_m` off
    every outline, or None when the grown outlines close every way within the search box.
    The start and goal cells count as free (the boat may already be inside a clearance)."""
    blocked_shape = unary_union([p.buffer(clearance_m, quad_segs=2) for p in outlines]) \
        if outlines else None
    (sx, sy), (gx, gy) = start_xy_m, goal_xy_m
    if blocked_shape is None or not LineString([start_xy_m, goal_xy_m]).intersects(
            blocked_shape):
        return [goal_xy_m]
    x0, x1 = min(sx, gx) - pad_m, max(sx, gx) + pad_m
    y0, y1 = min(sy, gy) - pad_m, max(sy, gy) + pad_m
    while ((x1 - x0) / cell_m + 1) * ((y1 - y0) / cell_m + 1) > MAX_CELLS:
        cell_m *= 1.5
    nx, ny = int((x1 - x0) / cell_m) + 1, int((y1 - y0) / cell_m) + 1
    xs, ys = x0 + cell_m * np.arange(nx), y0 + cell_m * np.arange(ny)
    grid_x, grid_y = np.meshgrid(xs, ys, indexing="ij")
    blocked = shapely.contains_xy(blocked_shape, grid_x, grid_y)

    def cell(x: float, y: float) -> tuple[int, int]:
        return (min(nx - 1, max(0, round((x - x0) / cell_m))),
                min(ny - 1, max(0, round((y - y0) / cell_m))))

    start, goal = cell(sx, sy), cell(gx, gy)
    blocked[start] = blocked[goal] = False
    path = _astar(blocked, start, goal)
    if path is None:
        return None
    points = [(float(xs[i]), float(ys[j])) for i, j in path]
    points[0], points[-1] = start_xy_m, goal_xy_m
    return _shorten(points, blocked_shape)[1:]


_STEPS = [(di, dj, math.hypot(di, dj)) for di in (-1, 0, 1) for dj in (-1, 0, 1)
          if di or dj]


def _astar(blocked: np.ndarray, start: tuple[int, int], goal: tuple[int, int]
           ) -> list[tuple[int, int]] | None:
    nx, ny = blocked.shape
    came: dict[tuple[int, int], tuple[int, int]] = {}
    cost = {start: 0.0}
    heap = [(math.dist(start, goal), start)]
    while heap:
        _, node = heapq.heappop(heap)
        if node == goal:
            path = [node]
            while node in came:
                node = came[node]
                path.append(node)
            return path[::-1]
        base = cost[node]
        for di, dj, step in _STEPS:
            nxt = (node[0] + di, node[1] + dj)
            if not (0 <= nxt[0] < nx and 0 <= nxt[1] < ny) or blocked[nxt]:
                continue
            new = base + step
            if new < cost.get(nxt, math.inf):
                cost[nxt] = new
                came[nxt] = node
                heapq.heappush(heap, (new + math.dist(nxt, goal), nxt))
    return None


def _shorten(points: list[tuple[float, float]], blocked_shape: object
             ) -> list[tuple[float, float]]:
    """Line-of-sight shortening: from each kept point, jump to the furthest visible one."""
    out = [points[0]]
    i = 0
    while i < len(points) - 1:
        j = len(points) - 1
        while j > i + 1 and LineString([points[i], points[j]]).intersects(blocked_shape):
            j -= 1
        out.append(points[j])
        i = j
    return out


def blocking(start_xy_m: tuple[float, float], goal_xy_m: tuple[float, float],
             outlines: Sequence[Polygon], names: Sequence[str], clearance_m: float
             ) -> list[str]:
    """The outlines (names) that the straight line to the goal runs through, grown."""
    line = LineString([start_xy_m, goal_xy_m])
    return [n for p, n in zip(outlines, names, strict=True)
            if line.intersects(p.buffer(clearance_m, quad_segs=2))]


def route_length_m(q: tuple[float, float], route: Sequence[tuple[float, float]]) -> float:
    """Distance left along a route from q."""
    total, here = 0.0, q
    for point in route:
        total += math.dist(here, point)
        here = point
    return total


def route_step(q: tuple[float, float], g: tuple[float, float],
               route: tuple[tuple[float, float], ...], steps_without_progress: int,
               obstacles: ObstacleSet, moving: ObstacleSet, traffic: Traffic,
               params: PlannerParams) -> tuple[tuple[tuple[float, float], ...], str]:
    """(the route to follow, "" or why there is no way through) for this step.

    A route is sought once a third of the stall window has passed without progress while
    slow vessels (below `slow_contact_mps`) are in the picture; passed waypoints are dropped,
    and the route ends when the straight line to the goal is clear again.
    """
    slow = {c.contact_id for c in traffic.contacts
            if c.speed_mps < traffic.params.slow_contact_mps}
    outlines = list(obstacles.polygons)
    names = list(obstacles.names)
    for poly, name in zip(moving.polygons, moving.names, strict=True):
        if name in slow:
            outlines.append(poly)
            names.append(f"vessel {name}")
    clearance = params.d_rep_m  # outside the repulsive range of both sides of a gap ...
    while route and math.dist(q, route[0]) <= WAYPOINT_REACHED_M and len(route) > 1:
        route = route[1:]
    if route and len(route) == 1 and route[0] == g:
        route = ()
    if route or not slow or steps_without_progress < params.stall_window_steps // 3:
        return route, ""
    found = find_route(q, g, outlines, clearance)
    if found is None:  # ... or, failing that, a gap the field still lets us through
        clearance *= 0.5
        found = find_route(q, g, outlines, clearance)
    if found is None:
        closed = ", ".join(blocking(q, g, outlines, names, clearance)) or "the outlines"
        return (), (f"no way through to the goal: {closed} close every passage "
                    f"(with {clearance:g} m clearance); waiting for the vessels to move")
    return tuple(found) if found != [g] else (), ""

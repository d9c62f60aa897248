"""The own hull's size and where its GPS antenna sits, and hull-to-hull geometry.

The autopilot reports the GPS antenna's position, not the hull's centre; on a 2 m boat with
the antenna on the stern rail the bow is 1.5 m ahead of the reported point. Clearance and the
closest point of approach are therefore measured between outlines: the own hull (a rectangle
placed from the antenna fix and the heading), the obstacles' outlines and the contacts' hulls.
Pure functions in local ENU metres, headings ENU (0 east, counter-clockwise), no I/O.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import LineString, Polygon
from shapely.ops import nearest_points

from papf_companion.planning.obstacles import circle_polygon

DISC_VERTICES = 32
HORIZON_S = 3600.0
"""The default look-ahead of `hull_cpa`: an hour of constant velocities is already fiction."""


@dataclass(frozen=True)
class Hull:
    """The own hull: overall length and beam, and the GPS antenna's place on it.

    `antenna_forward_m` is ahead of the hull's centre (negative: aft of it),
    `antenna_starboard_m` to starboard of the centreline (negative: to port).
    """

    length_m: float = 2.0
    beam_m: float = 1.0
    antenna_forward_m: float = 0.0
    antenna_starboard_m: float = 0.0

    def __post_init__(self) -> None:
        for name in ("length_m", "beam_m", "antenna_forward_m", "antenna_starboard_m"):
            if not math.isfinite(getattr(self, name)):
                raise ValueError(f"hull {name} must be finite, got {getattr(self, name)!r}")
        if not (self.length_m > 0.0 and self.beam_m > 0.0):
            raise ValueError(f"hull length_m and beam_m must be > 0, got {self.length_m!r} "
                             f"and {self.beam_m!r}")
        if abs(self.antenna_forward_m) > self.length_m / 2 or (
                abs(self.antenna_starboard_m) > self.beam_m / 2):
            raise ValueError("the GPS antenna must be on the hull: |antenna_forward_m| <= "
                             "length_m / 2 and |antenna_starboard_m| <= beam_m / 2")


def hull_centre(x_m: float, y_m: float, heading_enu_rad: float, hull: Hull) -> tuple[float, float]:
    """The hull's centre from the antenna's position (x_m, y_m) and the heading."""
    c, s = math.cos(heading_enu_rad), math.sin(heading_enu_rad)
    # forward is (c, s); starboard is forward turned clockwise: (s, -c)
    f, r = hull.antenna_forward_m, hull.antenna_starboard_m
    return x_m - f * c - r * s, y_m - f * s + r * c


def rectangle_outline(cx_m: float, cy_m: float, heading_enu_rad: float, length_m: float,
                      beam_m: float) -> Polygon:
    """A hull-sized rectangle about its centre, its long axis along the heading."""
    c, s = math.cos(heading_enu_rad), math.sin(heading_enu_rad)
    hl, hb = length_m / 2, beam_m / 2
    corners = [(hl, hb), (-hl, hb), (-hl, -hb), (hl, -hb)]  # forward, port(+)/starboard(-)
    return Polygon([(cx_m + a * c - b * s, cy_m + a * s + b * c) for a, b in corners])


def own_outline(x_m: float, y_m: float, heading_enu_rad: float, hull: Hull) -> Polygon:
    """The own hull's outline from the antenna fix (x_m, y_m) and the heading."""
    cx, cy = hull_centre(x_m, y_m, heading_enu_rad, hull)
    return rectangle_outline(cx, cy, heading_enu_rad, hull.length_m, hull.beam_m)


def contact_outline(x_m: float, y_m: float, orientation_enu_rad: float | None,
                    length_m: float, beam_m: float) -> Polygon:
    """A contact's hull about its reported position; unknown orientation: the disc that
    holds the hull at any orientation (convex, as `hull_cpa` needs)."""
    if orientation_enu_rad is None:
        # circumscribed 32-gon: its sides, not only its corners, clear the half-diagonal
        radius = math.hypot(length_m, beam_m) / 2 / math.cos(math.pi / DISC_VERTICES)
        return circle_polygon(x_m, y_m, radius, vertices=DISC_VERTICES)
    return rectangle_outline(x_m, y_m, orientation_enu_rad, length_m, beam_m)


def hull_clearances_m(outline: Polygon, obstacles: Sequence[Polygon]) -> np.ndarray:
    """(N,) distance from the hull's outline to each obstacle outline (0: touching or over)."""
    if not len(obstacles):
        return np.zeros(0)
    return shapely.distance(np.asarray(list(obstacles), dtype=object), outline)


def _minkowski_difference(a: Polygon, b: Polygon) -> Polygon:
    """b + (-a): the convex set of offsets at which the two convex hulls touch or overlap."""
    pa = np.asarray(a.exterior.coords)[:-1]
    pb = np.asarray(b.exterior.coords)[:-1]
    diffs = (pb[:, None, :] - pa[None, :, :]).reshape(-1, 2)
    return shapely.multipoints(diffs).convex_hull


def hull_cpa(own: Polygon, own_v_mps: tuple[float, float], other: Polygon,
             other_v_mps: tuple[float, float], horizon_s: float = HORIZON_S
             ) -> tuple[float, float]:
    """(CPA m, TCPA s) between two hulls moving at constant velocities, hull to hull.

    Exact for convex outlines (the convex hull of each is used otherwise, which can only
    make the CPA smaller). The distance between the hulls at time t is the distance from
    -w t (w the relative velocity) to the Minkowski difference of the outlines, so the CPA over
    [0, horizon_s] is the distance from that segment to a convex polygon. TCPA is in
    [0, horizon_s]: 0 means they are closest now (opening, or the same velocity); when the
    hulls will touch, CPA is 0 and TCPA the time of first contact.
    """
    if not (math.isfinite(horizon_s) and horizon_s > 0.0):
        raise ValueError(f"horizon_s must be a finite number > 0, got {horizon_s!r}")
    for name, v in (("own_v_mps", own_v_mps), ("other_v_mps", other_v_mps)):
        if len(v) != 2 or not all(math.isfinite(float(c)) for c in v):
            raise ValueError(f"{name} must be a finite (vx, vy) pair, got {v!r}")
    m = _minkowski_difference(own.convex_hull, other.convex_hull)
    wx, wy = other_v_mps[0] - own_v_mps[0], other_v_mps[1] - own_v_mps[1]
    speed = math.hypot(wx, wy)
    origin = shapely.Point(0.0, 0.0)
    if speed == 0.0:
        return float(m.distance(origin)), 0.0
    path = LineString([(0.0, 0.0), (-wx * horizon_s, -wy * horizon_s)])
    if path.intersects(m):
        if m.intersects(origin):
            return 0.0, 0.0
        hit = path.intersection(m)
        first = min(math.hypot(x, y) for x, y in shapely.get_coordinates(hit))
        return 0.0, first / speed
    near, _ = nearest_points(path, m)
    return float(path.distance(m)), math.hypot(near.x, near.y) / speed

"""Footprint geometry of the moving obstacles: hull rectangles and their keep-out sweeps.

A contact's footprint is its length x beam hull along its heading, grown by the safety
margin; the predicted footprint is that swept along a keep-out vector. Plain geometry
(numpy corners, shapely polygons), built for all contacts in one vectorised call.
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from shapely.geometry import Polygon


def footprint_corners(
    x_m: float,
    y_m: float,
    orientation_enu_rad: float | None,
    length_m: float,
    beam_m: float,
    margin_m: float,
) -> np.ndarray:
    """(4, 2) corners, counter-clockwise, of the hull rectangle grown by the margin.

    The growth has mitred corners (the corners lie margin * sqrt 2 out): four vertices keep the
    per-step geometry cheap and err on the safe side. Unknown orientation: a square whose
    inscribed circle holds the hull at any orientation, grown by the margin.
    """
    return np.array(
        corner_points(x_m, y_m, orientation_enu_rad, length_m, beam_m, margin_m))


Corners = tuple[tuple[float, float], tuple[float, float], tuple[float, float],
                tuple[float, float]]


def corner_points(x_m: float, y_m: float, orientation_enu_rad: float | None, length_m: float,
                  beam_m: float, margin_m: float) -> Corners:
    """`footprint_corners` as plain tuples: a cycle puts every contact's in one array."""
    if orientation_enu_rad is None:
        half_l = half_b = 0.5 * math.hypot(length_m, beam_m) + margin_m
        c, s = 1.0, 0.0
    else:
        half_l, half_b = 0.5 * length_m + margin_m, 0.5 * beam_m + margin_m
        c, s = math.cos(orientation_enu_rad), math.sin(orientation_enu_rad)
    ax, ay = half_l * c, half_l * s  # along the hull
    bx, by = -half_b * s, half_b * c  # toward its port side
    return (
        (x_m - ax - bx, y_m - ay - by),
        (x_m + ax - bx, y_m + ay - by),
        (x_m + ax + bx, y_m + ay + by),
        (x_m - ax + bx, y_m - ay + by),
    )


def keep_out_polygons(corners: np.ndarray, extensions_xy_m: np.ndarray) -> list[Polygon]:
    """Each footprint swept along its extension vector: the convex hull of it and its copy.

    `corners` (N, 4, 2), `extensions_xy_m` (N, 2); one vectorised shapely call for all N.
    Each footprint's eight points go in as one line string: GEOS takes the hull of the same
    coordinates in the same order as from a multipoint (the same polygon, vertex for vertex),
    and one geometry per footprint is half the cost of building eight points.
    """
    swept = np.concatenate((corners, corners + extensions_xy_m[:, None, :]), axis=1)
    return list(shapely.convex_hull(shapely.linestrings(swept)))


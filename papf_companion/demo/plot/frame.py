"""What the track figure's map shows: the own ship's voyage and what came near it.

Never a vessel's whole route: traffic that spans kilometres would squeeze the voyage into a
strip. The frame gets a margin and a bounded aspect ratio.
"""

from __future__ import annotations

from collections.abc import Sequence

from shapely.geometry import LineString, Point, Polygon

NEAR_MIN_M = 100.0
"""An obstacle or vessel within this of the own track belongs in the frame..."""
NEAR_FRACTION = 0.2
"""...or within this fraction of the voyage's larger extent, when that is more."""
MARGIN_FRACTION = 0.08
MARGIN_MIN_M = 25.0
MIN_ASPECT = 0.6
"""Neither side of the frame is shorter than this fraction of the other."""


Bounds = tuple[float, float, float, float]


def frame_bounds(own_xy: Sequence[tuple[float, float]], goals: Sequence[dict[str, float]],
                 obstacles: Sequence[Polygon], vessel_points: Sequence[tuple[float, float]]
                 ) -> Bounds:
    """(x0, x1, y0, y1) framing the voyage: own track, goals, and what came near it."""
    pts = [*own_xy]
    for g in goals:
        r = g["acceptance_radius_m"]
        pts += [(g["x_m"] - r, g["y_m"] - r), (g["x_m"] + r, g["y_m"] + r)]
    if not pts:  # no voyage at all: show the chart
        for poly in obstacles:
            minx, miny, maxx, maxy = poly.bounds
            pts += [(minx, miny), (maxx, maxy)]
    if not pts:
        pts = [(-100.0, -100.0), (100.0, 100.0)]
    xs, ys = [p[0] for p in pts], [p[1] for p in pts]
    span = max(max(xs) - min(xs), max(ys) - min(ys), 1.0)
    near_m = max(NEAR_MIN_M, NEAR_FRACTION * span)
    track = LineString(own_xy) if len(own_xy) > 1 else Point(own_xy[0]) if own_xy else None
    if track is not None:
        for poly in obstacles:
            if track.distance(poly) <= near_m:
                minx, miny, maxx, maxy = poly.bounds
                xs += [minx, maxx]
                ys += [miny, maxy]
        for x, y in vessel_points:
            if track.distance(Point(x, y)) <= near_m:
                xs.append(x)
                ys.append(y)
    x0, x1, y0, y1 = min(xs), max(xs), min(ys), max(ys)
    margin = max(MARGIN_MIN_M, MARGIN_FRACTION * max(x1 - x0, y1 - y0))
    x0, x1, y0, y1 = x0 - margin, x1 + margin, y0 - margin, y1 + margin
    w, h = x1 - x0, y1 - y0
    if w < MIN_ASPECT * h:
        grow = 0.5 * (MIN_ASPECT * h - w)
        x0, x1 = x0 - grow, x1 + grow
    elif h < MIN_ASPECT * w:
        grow = 0.5 * (MIN_ASPECT * w - h)
        y0, y1 = y0 - grow, y1 + grow
    return x0, x1, y0, y1


def inside(x: float, y: float, b: Bounds) -> bool:
    """Whether a point is on the map (tracks are clipped by it, labels only go inside)."""
    return b[0] <= x <= b[1] and b[2] <= y <= b[3]

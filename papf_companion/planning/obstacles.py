"""Obstacles as shapely polygons, with the per-step geometry queries the fields need.

Everything the planner asks of an obstacle at a vehicle position `q` is answered here, for all
obstacles at once: the closest point of the outline (shapely, vectorised), whether `q` is inside
(shapely), and the two tangent bearings of the outline seen from `q` (numpy over the vertices).
Circles become regular polygons (64 vertices by default: distance error < 0.13 % of the radius)
so there is one code path for every outline, concave ones included.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import MultiPolygon, Polygon
from shapely.geometry.base import BaseGeometry

from papf_companion.planning.angles import wrap_pi_array

# Entries kept by `ObstacleSet.first_within` before its memo starts afresh.
_WITHIN_MEMO_SIZE = 64
_UNKNOWN = object()  # memo miss marker (None is a valid answer)


_last_point: list[tuple[float, float, shapely.Point]] = []


def _point(x_m: float, y_m: float) -> shapely.Point:
    """A shapely point at (x_m, y_m), the last one kept: a planner step queries its static,
    moving and predicted sets from the same position, and a point costs more to build than
    to look up. (Geometries are immutable, so sharing one changes nothing; a zero coordinate
    is never looked up, as 0.0 == -0.0.)"""
    last = _last_point[-1] if _last_point else None
    if last is not None and last[0] == x_m and last[1] == y_m and x_m != 0.0 and y_m != 0.0:
        return last[2]
    point = shapely.points((x_m, y_m))
    _last_point[:] = [(x_m, y_m, point)]
    return point


def circle_polygon(x_m: float, y_m: float, radius_m: float, vertices: int = 64) -> Polygon:
    """A circle as a regular polygon; `vertices` must be a multiple of 4 (shapely quad_segs)."""
    if not radius_m > 0.0 or not math.isfinite(radius_m):
        raise ValueError(f"circle radius_m must be a finite number > 0, got {radius_m!r}")
    return shapely.Point(x_m, y_m).buffer(radius_m, quad_segs=max(1, vertices // 4))


@dataclass(frozen=True)
class ObstacleQuery:
    """Geometry of every obstacle seen from one position (arrays indexed by obstacle)."""

    closest_xy_m: np.ndarray  # (N, 2) closest point of each outline
    clearance_m: np.ndarray  # (N,) distance to that point (outline distance, also when inside)
    inside: np.ndarray  # (N,) bool: the position is inside or on the obstacle
    tangent_lo_rad: np.ndarray  # (N,) smaller tangent bearing (unwrapped, ENU)
    tangent_hi_rad: np.ndarray  # (N,) larger tangent bearing; hi - lo < 2 pi outside


class ObstacleSet:
    """An immutable set of polygonal obstacles with flattened vertex arrays for fast queries."""

    def __init__(self, polygons: Sequence[Polygon], names: Sequence[str] | None = None):
        polys = list(polygons)
        if names is None:
            names = [f"obstacle_{i}" for i in range(len(polys))]
        if len(names) != len(polys):
            raise ValueError("names and polygons differ in length")
        for name, poly in zip(names, polys, strict=True):
            if not isinstance(poly, Polygon):
                raise ValueError(f"obstacle {name!r} must be a non-empty polygon")
        # The checks and the ring extraction are vectorised: one shapely call for all the
        # polygons, not one per polygon.
        geoms = np.array(polys, dtype=object)
        if len(polys):
            empty = shapely.is_empty(geoms)
            valid = shapely.is_valid(geoms)
            if empty.any() or not valid.all():
                i = int(np.argmax(empty | ~valid))
                name, poly = names[i], polys[i]
                if empty[i]:
                    raise ValueError(f"obstacle {name!r} must be a non-empty polygon")
                reason = shapely.is_valid_reason(poly)
                raise ValueError(
                    f"obstacle {name!r} is not a valid polygon ({reason}); "
                    "list the vertices in order around the outline without self-crossing"
                )
        # Holes are filled: a lagoon is part of its island (a boat in it is inside the island),
        # so the outline is the exterior ring alone and the tangents and clearances agree.
        if len(polys):
            holed = shapely.get_num_interior_rings(geoms) > 0
            if holed.any():
                for i in np.flatnonzero(holed):
                    polys[i] = Polygon(polys[i].exterior)
                geoms = np.array(polys, dtype=object)
        self._index(polys, geoms, tuple(names))
        shapely.prepare(self._geoms)

    @classmethod
    def from_valid(cls, polygons: Sequence[Polygon], names: Sequence[str],
                   corners: np.ndarray | None = None) -> ObstacleSet:
        """A set of polygons that are valid and without holes by construction.

        For the moving-obstacle footprints, which the planner's caller builds anew every cycle
        from a few corners: the checks and the preparation (worth it for outlines queried at
        every step) would cost more than the one or two queries such a set ever gets.
        `corners` (N, K, 2), when given, are the polygons' exterior rings without the closing
        point (the array they were built from), so the vertices need not be read back. The
        queries answer exactly as on a set built by the checking constructor.
        """
        polys = list(polygons)
        if len(names) != len(polys):
            raise ValueError("names and polygons differ in length")
        self = cls.__new__(cls)
        self._index(polys, np.array(polys, dtype=object), tuple(names), corners)
        return self

    def _index(self, polys: list[Polygon], geoms: np.ndarray, names: tuple[str, ...],
               corners: np.ndarray | None = None) -> None:
        """The vertex arrays the queries read, from polygons already checked."""
        rings_g = shapely.get_exterior_ring(geoms) if len(polys) else np.zeros(0, dtype=object)
        self.names: tuple[str, ...] = names
        self.polygons: tuple[Polygon, ...] = tuple(polys)
        self._geoms = geoms
        self._rings = rings_g
        # Memo of `first_within`, keyed by (x, y, distance). The answer depends only on the
        # (immutable) outlines and the key, so caching it keeps every query a pure function;
        # a planner asks the same question about its goal at every step of a leg.
        self._within_memo: dict[tuple[float, float, float], int | None] = {}
        if corners is not None and len(polys):
            n, k = corners.shape[0], corners.shape[1]
            if n != len(polys) or corners.shape[2:] != (2,):
                raise ValueError(f"corners must be ({len(polys)}, K, 2), got {corners.shape}")
            self._vertices = np.array(corners, dtype=float).reshape(n * k, 2)  # our own copy
            self._counts = np.full(n, k, dtype=np.intp)
            self._starts = np.arange(0, n * k, k, dtype=np.intp)
            nxt = np.arange(1, n * k + 1)
            nxt[k - 1::k] -= k  # each ring's last vertex closes onto its first
            self._next = nxt
            self._vx = np.ascontiguousarray(self._vertices[:, 0])
            self._vy = np.ascontiguousarray(self._vertices[:, 1])
            return
        if len(polys):
            coords, ring_of = shapely.get_coordinates(rings_g, return_index=True)
            closed = np.bincount(ring_of, minlength=len(polys))  # points incl. the closing one
            keep = np.ones(len(coords), dtype=bool)
            keep[np.cumsum(closed) - 1] = False  # drop each ring's repeated first point
            self._vertices = coords[keep]
            counts = (closed - 1).astype(np.intp)
        else:
            self._vertices = np.zeros((0, 2))
            counts = np.zeros(0, dtype=np.intp)
        self._starts = (np.cumsum(counts) - counts).astype(np.intp)
        self._counts = counts
        # Index of the next vertex around each ring, for the closing edge of the winding sum.
        idx = np.arange(len(self._vertices))
        nxt = idx + 1
        if len(counts):
            ends = self._starts + counts - 1
            nxt[ends] = self._starts
        self._next = nxt
        # Contiguous vertex columns: the per-step bearing arithmetic reads them directly.
        self._vx = np.ascontiguousarray(self._vertices[:, 0])
        self._vy = np.ascontiguousarray(self._vertices[:, 1])

    @classmethod
    def from_geometries(
        cls, geometries: Iterable[BaseGeometry], names: Iterable[str] | None = None
    ) -> ObstacleSet:
        """Build from polygons or multipolygons (each part becomes its own obstacle)."""
        polys: list[Polygon] = []
        out_names: list[str] = []
        name_list = list(names) if names is not None else None
        for i, geom in enumerate(geometries):
            name = name_list[i] if name_list is not None else f"obstacle_{i}"
            if isinstance(geom, MultiPolygon):
                for j, part in enumerate(geom.geoms):
                    polys.append(part)
                    out_names.append(f"{name}[{j}]")
            else:
                polys.append(geom)  # type: ignore[arg-type]
                out_names.append(name)
        return cls(polys, out_names)

    def __len__(self) -> int:
        return len(self.polygons)

    def distances(self, x_m: float, y_m: float) -> np.ndarray:
        """(N,) distance from the point to each obstacle (0 inside)."""
        if not len(self):
            return np.zeros(0)
        return shapely.distance(self._geoms, shapely.points((x_m, y_m)))

    def first_within(self, x_m: float, y_m: float, distance_m: float) -> int | None:
        """Index of the first obstacle within `distance_m` of the point (inside counts), or None.

        Memoised per (point, distance): the planner checks its goal against the obstacles at
        every step, and the goal and the obstacles rarely change within a run. The memo is
        bounded (cleared when full) so a caller that moves its goal every step cannot grow it.
        """
        key = (x_m, y_m, distance_m)
        memo = self._within_memo
        found = memo.get(key, _UNKNOWN)  # one lookup: safe if another thread clears the memo
        if found is not _UNKNOWN:
            return found  # type: ignore[return-value]
        hits = np.flatnonzero(self.distances(x_m, y_m) <= distance_m)
        index = int(hits[0]) if hits.size else None
        if len(memo) >= _WITHIN_MEMO_SIZE:
            memo.clear()
        memo[key] = index
        return index

    def query(self, x_m: float, y_m: float) -> ObstacleQuery:
        """Closest points, clearances, inside flags and tangent bearings from (x_m, y_m)."""
        return ObstacleQuery(*self.query_arrays(x_m, y_m))

    def query_arrays(
        self, x_m: float, y_m: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """`query` as a tuple (closest, clearance, inside, lo, hi) in `ObstacleQuery` order.

        The planner calls this every step; a plain tuple spares it building the dataclass.
        """
        if not len(self):
            empty = np.zeros(0)
            return np.zeros((0, 2)), empty, empty.astype(bool), empty, empty
        lines = shapely.shortest_line(self._rings, _point(x_m, y_m))
        closest = shapely.get_coordinates(lines)[0::2]
        delta = closest - (x_m, y_m)
        clearance = np.hypot(delta[:, 0], delta[:, 1])
        inside = shapely.intersects_xy(self._geoms, x_m, y_m)
        lo, hi = self._tangents(x_m, y_m)
        return closest, clearance, inside, lo, hi

    def _tangents(self, x_m: float, y_m: float) -> tuple[np.ndarray, np.ndarray]:
        """Extreme bearings of each outline seen from the point.

        The bearing to each vertex is unwrapped along the ring (each edge, seen from outside,
        spans less than pi, so the wrapped step between neighbours is the true step). The min
        and max of the unwrapped bearings are the two tangent lines, which stays right for
        concave outlines that wrap more than pi around the viewer (inside a crescent's bay).
        """
        starts = self._starts
        bearings = np.arctan2(self._vy - y_m, self._vx - x_m)
        steps = wrap_pi_array(bearings.take(self._next) - bearings)
        # Unwrapped bearing of vertex k of ring r = bearing of the ring's first vertex s plus
        # the steps from s to k: first[r] + (before[k] - before[s]), with before[k] the sum of
        # all steps ahead of k (one cumsum over all rings). Rounding is monotonic, so the
        # minimum over k of that sum is the same sum taken at the minimum of before[k]: the
        # extremes come from a per-ring min/max of `before`, with no per-vertex re-basing.
        before = np.empty_like(steps)
        before[0] = 0.0
        np.add.accumulate(steps[:-1], out=before[1:])  # = cumsum, without its wrapper
        first = bearings.take(starts)
        offset = before.take(starts)
        lo = first + (np.minimum.reduceat(before, starts) - offset)
        hi = first + (np.maximum.reduceat(before, starts) - offset)
        return lo, hi

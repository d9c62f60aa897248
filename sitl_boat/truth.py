"""Ground truth: a state log at a fixed simulated rate, and hull collision / near-miss checks.

Tests judge the companion against this, never against what the companion reports. The tracker
is pure (records go to memory); :class:`TruthLogWriter` is the only part that touches files.

Geometry: the own ship is a rectangle length x beam centred on its true position and aligned
with its true heading; traffic vessels are rectangles of their AIS length and beam; static
obstacles are shapely polygons. Exact distances come from shapely, but only when a cheap lower
bound (bounding boxes and bounding circles) is within ``exact_within_m``; farther out the lower
bound itself feeds the running minimum. A minimum distance at or below ``exact_within_m`` is
therefore exact, and one above it is a lower bound (never an overestimate).
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

import numpy as np
import shapely
from shapely.geometry import Polygon

from sitl_boat.geodesy import LocalFrame
from sitl_boat.traffic import Vessel

CLEAR, NEAR, COLLIDED = 0, 1, 2


@dataclass(frozen=True, slots=True)
class Obstacle:
    """A static obstacle in local metres."""

    name: str
    polygon: Polygon


def hull_corners(x_east_m: float, y_north_m: float, heading_rad: float, length_m: float,
                 beam_m: float) -> list[tuple[float, float]]:
    """The four corners of the hull rectangle at a pose (heading is NED: 0 = north,
    clockwise)."""
    s, c = math.sin(heading_rad), math.cos(heading_rad)
    hl, hb = 0.5 * length_m, 0.5 * beam_m
    # forward unit vector (east, north) = (s, c); starboard = (c, -s)
    fx, fy = s * hl, c * hl
    sx, sy = c * hb, -s * hb
    return [
        (x_east_m + fx + sx, y_north_m + fy + sy),
        (x_east_m + fx - sx, y_north_m + fy - sy),
        (x_east_m - fx - sx, y_north_m - fy - sy),
        (x_east_m - fx + sx, y_north_m - fy + sy),
    ]


def hull_polygon(x_east_m: float, y_north_m: float, heading_rad: float, length_m: float,
                 beam_m: float) -> Polygon:
    """The hull rectangle at a pose (heading is NED: 0 = north, clockwise)."""
    return Polygon(hull_corners(x_east_m, y_north_m, heading_rad, length_m, beam_m))


@dataclass(frozen=True, slots=True)
class TruthConfig:
    """Truth settings (the scenario's ``truth`` section)."""

    rate_hz: float = 2.0
    """State records per simulated second."""
    near_miss_m: float = 5.0
    """Hull-to-hull distance at or below which an encounter is a near miss."""
    check_rate_hz: float = 10.0
    """Collision / near-miss checks per simulated second."""
    hysteresis_m: float = 0.5
    """An encounter re-arms only after the distance exceeds its threshold by this much."""
    exact_within_m: float = 50.0
    """Distances are computed exactly (shapely) only inside this coarse bound."""

    def __post_init__(self) -> None:
        if self.exact_within_m < self.near_miss_m + self.hysteresis_m:
            raise ValueError("TruthConfig.exact_within_m must be >= near_miss_m + hysteresis_m")


class _Target:
    """Per-obstacle / per-vessel encounter state."""

    __slots__ = ("key", "level", "min_distance_m")

    def __init__(self, key: str) -> None:
        self.key = key
        self.level = CLEAR
        self.min_distance_m = math.inf


class TruthTracker:
    """Pure ground-truth bookkeeping; call :meth:`update` every physics step."""

    def __init__(self, obstacles: Sequence[Obstacle], own_length_m: float, own_beam_m: float,
                 frame: LocalFrame, config: TruthConfig | None = None) -> None:
        self.config = config if config is not None else TruthConfig()
        self.obstacles = list(obstacles)
        self.frame = frame
        self.own_length_m = own_length_m
        self.own_beam_m = own_beam_m
        self._own_radius = 0.5 * math.hypot(own_length_m, own_beam_m)
        self._obstacle_bounds = [o.polygon.bounds for o in self.obstacles]
        self._obstacle_targets = [_Target(f"obstacle:{o.name}") for o in self.obstacles]
        self._vessel_targets: dict[int, _Target] = {}
        self.records: list[dict[str, Any]] = []
        """Every record (states and events) in time order since the last take_records()."""
        self.events: list[dict[str, Any]] = []
        """Every event since the start (never drained)."""
        self.collisions = 0
        self.near_misses = 0
        self._next_check_s = 0.0
        self._next_log_s = 0.0

    # --- the per-step entry point -------------------------------------------------------
    def update(self, time_s: float, own: Any, vessels: Sequence[Vessel]) -> None:
        """Run the checks and log a state record when they fall due.

        ``own`` is any object with x_east_m, y_north_m, heading_rad, speed_mps, course_rad,
        surge_mps and yaw_rate_radps (a BoatState).
        """
        cfg = self.config
        if time_s >= self._next_check_s - 1e-9:
            self._next_check_s = _next_tick(self._next_check_s, time_s, cfg.check_rate_hz)
            self.check(time_s, own.x_east_m, own.y_north_m, own.heading_rad, vessels)
        if cfg.rate_hz > 0.0 and time_s >= self._next_log_s - 1e-9:
            self._next_log_s = _next_tick(self._next_log_s, time_s, cfg.rate_hz)
            self.records.append(self.state_record(time_s, own, vessels))

    # --- detection ----------------------------------------------------------------------
    def check(self, time_s: float, x_east_m: float, y_north_m: float, heading_rad: float,
              vessels: Sequence[Vessel]) -> list[dict[str, Any]]:
        """Update minimum distances and encounter states; return the events this produced.

        The hulls of everything inside the coarse bound are built by one ``shapely.polygons``
        call: building shapely geometries one by one costs far more than measuring them.
        """
        new_events: list[dict[str, Any]] = []
        coarse = self.config.exact_within_m
        own_r = self._own_radius
        near: list[_Target] = []
        others: list[Polygon] = []
        rings: list[list[tuple[float, float]]] = []
        for target, (minx, miny, maxx, maxy), obstacle in zip(
                self._obstacle_targets, self._obstacle_bounds, self.obstacles, strict=True):
            dx = max(minx - x_east_m, 0.0, x_east_m - maxx)
            dy = max(miny - y_north_m, 0.0, y_north_m - maxy)
            lower = math.hypot(dx, dy) - own_r
            if lower > coarse:
                _far(target, lower)
                continue
            near.append(target)
            others.append(obstacle.polygon)
        for v in vessels:
            mmsi = v.spec.mmsi
            target = self._vessel_targets.get(mmsi)
            if target is None:
                target = self._vessel_targets[mmsi] = _Target(f"vessel:{mmsi}")
            vr = 0.5 * math.hypot(v.spec.length_m, v.spec.beam_m)
            lower = math.hypot(v.x_east_m - x_east_m, v.y_north_m - y_north_m) - own_r - vr
            if lower > coarse:
                _far(target, lower)
                continue
            near.append(target)
            rings.append(hull_corners(v.x_east_m, v.y_north_m, v.heading_rad, v.spec.length_m,
                                      v.spec.beam_m))
        if not near:
            return new_events
        own = hull_corners(x_east_m, y_north_m, heading_rad, self.own_length_m, self.own_beam_m)
        hulls = shapely.polygons(np.array([own, *rings])).tolist()
        hull = hulls[0]
        others.extend(hulls[1:])
        for target, other in zip(near, others, strict=True):
            self._judge(target, hull.distance(other), time_s, new_events)
        return new_events

    def _judge(self, target: _Target, distance_m: float, time_s: float,
               out: list[dict[str, Any]]) -> None:
        target.min_distance_m = min(target.min_distance_m, distance_m)
        cfg = self.config
        level = classify(distance_m, cfg.near_miss_m)
        if level > target.level:
            event = {"t_s": round(time_s, 6),
                     "event": "collision" if level == COLLIDED else "near_miss",
                     "with": target.key, "distance_m": round(distance_m, 3)}
            if level == COLLIDED:
                self.collisions += 1
            else:
                self.near_misses += 1
            self.events.append(event)
            self.records.append(event)
            out.append(event)
            target.level = level
        elif level < target.level:
            # Step down only once clear of the current level's threshold by the hysteresis.
            threshold = 0.0 if target.level == COLLIDED else cfg.near_miss_m
            if distance_m > threshold + cfg.hysteresis_m:
                target.level = level

    # --- records and summary ------------------------------------------------------------
    def state_record(self, time_s: float, own: Any, vessels: Sequence[Vessel]) -> dict[str, Any]:
        """One state line: the true own ship and every vessel."""
        frame = self.frame
        lat, lon = frame.lat_lon(own.x_east_m, own.y_north_m)
        rec_vessels = []
        for v in vessels:
            vlat, vlon = frame.lat_lon(v.x_east_m, v.y_north_m)
            rec_vessels.append({
                "mmsi": v.spec.mmsi, "x_m": round(v.x_east_m, 3), "y_m": round(v.y_north_m, 3),
                "lat_deg": round(vlat, 8), "lon_deg": round(vlon, 8),
                "heading_deg": round(math.degrees(v.heading_rad), 2),
                "speed_mps": round(v.speed_mps, 3),
            })
        return {
            "t_s": round(time_s, 6),
            "own": {
                "x_m": round(own.x_east_m, 3), "y_m": round(own.y_north_m, 3),
                "lat_deg": round(lat, 8), "lon_deg": round(lon, 8),
                "heading_deg": round(math.degrees(own.heading_rad), 2),
                "course_deg": round(math.degrees(own.course_rad), 2),
                "speed_mps": round(own.speed_mps, 3),
                "yaw_rate_degps": round(math.degrees(own.yaw_rate_radps), 2),
            },
            "vessels": rec_vessels,
        }

    def take_records(self) -> list[dict[str, Any]]:
        """Hand over the records gathered so far (for streaming to a log) and forget them."""
        out, self.records = self.records, []
        return out

    def min_distances_m(self) -> dict[str, float]:
        out = {t.key: t.min_distance_m for t in self._obstacle_targets}
        out.update({t.key: t.min_distance_m for t in self._vessel_targets.values()})
        return out

    def summary(self) -> dict[str, Any]:
        """Counts, events and the closest approach to every obstacle and vessel (metres)."""
        return {
            "collisions": self.collisions,
            "near_misses": self.near_misses,
            "near_miss_m": self.config.near_miss_m,
            "min_distance_m": {k: (None if math.isinf(d) else round(d, 3))
                               for k, d in self.min_distances_m().items()},
            "events": list(self.events),
        }


def _far(target: _Target, lower_bound_m: float) -> None:
    """Beyond the coarse bound: no encounter is possible, the bound feeds the minimum."""
    if lower_bound_m < target.min_distance_m:
        target.min_distance_m = lower_bound_m
    target.level = CLEAR


def classify(distance_m: float, near_miss_m: float) -> int:
    """CLEAR, NEAR or COLLIDED for a hull-to-hull distance."""
    if distance_m <= 0.0:
        return COLLIDED
    if distance_m <= near_miss_m:
        return NEAR
    return CLEAR


def _next_tick(previous_s: float, now_s: float, rate_hz: float) -> float:
    period = 1.0 / rate_hz
    nxt = previous_s + period
    return nxt if nxt > now_s else now_s + period


class TruthLogWriter:
    """Writes truth records as JSON lines; the only I/O in the truth machinery."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self._fh: IO[str] | None = self.path.open("w", encoding="utf-8")

    def write(self, records: Iterable[dict[str, Any]]) -> None:
        if self._fh is None:
            raise ValueError("truth log is closed")
        fh = self._fh
        for rec in records:
            fh.write(json.dumps(rec, separators=(",", ":")))
            fh.write("\n")
        fh.flush()

    def close(self) -> None:
        if self._fh is not None:
            self._fh.close()
            self._fh = None

    def __enter__(self) -> TruthLogWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

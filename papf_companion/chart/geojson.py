"""Obstacles from a GeoJSON chart (RFC 7946: WGS84, [lon, lat]), as QGIS, OpenCPN or OSM give.

Polygons and MultiPolygons are land or obstacles as drawn; LineStrings (coastlines, breakwaters,
piers) are buffered to `line_width_m` and Points (buoys, piles) to a disc of `point_radius_m`,
either per feature (`properties.width_m` / `properties.radius_m`) or from the options. All
features are projected at once into the local ENU frame (papf_companion.geodesy) and checked
(invalid geometry is repaired with shapely's make_valid and reported as a warning with its
feature index), clipped to the area of operation, simplified within `simplify_tolerance_m`
(every simplified outline or line lies within that distance of the drawn one: shapely's
Douglas-Peucker, topology preserved) and only then buffered, so buffered ends stay round.
A file that cannot be read as a chart is a ConfigError naming the feature and the field, since
guessing what a broken chart meant would put the boat on the rocks.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import shapely
from shapely.geometry import Polygon, shape
from shapely.geometry.base import BaseGeometry

from papf_companion.chart.model import Chart
from papf_companion.config.errors import ConfigError
from papf_companion.geodesy import LocalFrame
from papf_companion.planning.channel import Channel

LIMIT_M = 1e6
"""A feature more than 1000 km from the origin is a mistake (swapped lat/lon, wrong file)."""
POLYGON_TYPES = ("Polygon", "MultiPolygon")
LINE_TYPES = ("LineString", "MultiLineString")
POINT_TYPES = ("Point", "MultiPoint")
WGS84_CRS = ("urn:ogc:def:crs:OGC:1.3:CRS84", "urn:ogc:def:crs:OGC::CRS84", "EPSG:4326",
             "urn:ogc:def:crs:EPSG::4326")
BUFFER_QUAD_SEGMENTS = 8
"""Round caps and joins of buffered lines and points: chords sag at most 2 % of the radius."""
KIND_KEY, CHANNEL_KIND = "papf:kind", "channel"
"""A LineString feature with `"papf:kind": "channel"` is a narrow channel's centreline."""
MIN_AREA_M2 = 1e-3
"""Pieces smaller than this (slivers from repairs or clipping) are not obstacles."""
AREA_EDGE_POINTS = 32
"""Points per edge of the area of operation: its sides are meridians and parallels, which
are slightly curved in the local frame."""


@dataclass(frozen=True)
class Area:
    """The area of operation: a latitude/longitude box (degrees, WGS84)."""

    south_deg: float
    west_deg: float
    north_deg: float
    east_deg: float

    def __post_init__(self) -> None:
        if not (-90.0 <= self.south_deg < self.north_deg <= 90.0):
            raise ValueError(f"area: south_deg {self.south_deg!r} must be below north_deg "
                             f"{self.north_deg!r}, both in [-90, 90]")
        if not (-180.0 <= self.west_deg < self.east_deg <= 180.0):
            raise ValueError(f"area: west_deg {self.west_deg!r} must be below east_deg "
                             f"{self.east_deg!r}, both in [-180, 180]")

    def local_polygon(self, frame: LocalFrame) -> Polygon:
        """The box in the local frame, its edges densified."""
        t = np.linspace(0.0, 1.0, AREA_EDGE_POINTS, endpoint=False)
        s, w, n, e = self.south_deg, self.west_deg, self.north_deg, self.east_deg
        lat = np.concatenate([np.full_like(t, s), s + (n - s) * t, np.full_like(t, n),
                              n - (n - s) * t])
        lon = np.concatenate([w + (e - w) * t, np.full_like(t, e), e - (e - w) * t,
                              np.full_like(t, w)])
        x, y = frame.to_local_arrays(lat, lon)
        return Polygon(np.column_stack((x, y)))


@dataclass(frozen=True)
class GeoJsonOptions:
    """How lines and points become obstacles, and how the chart is trimmed."""

    line_width_m: float = 4.0
    """Full width of a buffered LineString (a pier, a breakwater) without `width_m`."""
    point_radius_m: float = 2.0
    """Radius of a buffered Point (a buoy, a pile) without `radius_m`."""
    simplify_tolerance_m: float = 0.5
    """Largest distance a simplified outline may lie from the drawn one; 0 keeps every vertex."""
    area: Area | None = None
    """Only what lies inside this box is kept (None: everything)."""

    def __post_init__(self) -> None:
        for name, low in (("line_width_m", 0.0), ("point_radius_m", 0.0),
                          ("simplify_tolerance_m", -1.0)):
            value = getattr(self, name)
            if not math.isfinite(value) or not value > low or value > 1e3:
                bound = ">= 0" if low < 0 else "> 0"
                raise ValueError(f"{name} must be a finite number {bound} and <= 1000, "
                                 f"got {value!r}")


@dataclass
class _Reader:
    file: str
    frame: LocalFrame
    options: GeoJsonOptions

    def fail(self, key: str, problem: str, fix: str) -> ConfigError:
        return ConfigError(self.file, key, problem, fix)

    def width(self, props: Mapping[str, Any], key: str, default: float, path: str) -> float:
        if key not in props:
            return default
        value = props[key]
        if isinstance(value, bool) or not isinstance(value, int | float) or not (
                math.isfinite(value) and 0.0 < value <= 1e3):
            raise self.fail(f"{path}.properties.{key}", f"must be a number in (0, 1000] m, "
                            f"got {value!r}", f"give {key} in metres, or leave it out for "
                            "the chart's default")
        return float(value)

    def geometry(self, index: int, feature: Any) -> tuple[str, BaseGeometry, float] | None:
        """(name, geometry in lon/lat, buffer radius or 0) of one feature, or None to skip."""
        path = f"features[{index}]"
        if not isinstance(feature, dict) or feature.get("type") != "Feature":
            raise self.fail(f"{path}.type", f"expected a GeoJSON Feature, got {_short(feature)}",
                            'give each feature `"type": "Feature"` with a geometry')
        props = feature.get("properties") or {}
        if not isinstance(props, dict):
            raise self.fail(f"{path}.properties", f"must be an object, got {_short(props)}",
                            "give properties as a JSON object or null")
        raw = feature.get("geometry")
        if raw is None:
            return None  # RFC 7946 allows unlocated features: nothing to avoid
        if props.get(KIND_KEY) == CHANNEL_KIND:
            return None  # a channel is water to keep to, not an obstacle
        kind = raw.get("type") if isinstance(raw, dict) else None
        known = POLYGON_TYPES + LINE_TYPES + POINT_TYPES
        if kind not in known:
            raise self.fail(f"{path}.geometry.type", f"unsupported geometry {kind!r}",
                            f"use one of {', '.join(known)} (split GeometryCollections)")
        try:
            geom = shape(raw)
        except (ValueError, TypeError, AttributeError, IndexError, KeyError,
                shapely.errors.GEOSException) as exc:
            raise self.fail(f"{path}.geometry.coordinates", f"is not a valid {kind} ({exc})",
                            "give coordinates as RFC 7946 [lon, lat] positions") from None
        if geom.is_empty:
            return None
        name = props.get("name")
        name = str(name).strip() if name is not None and str(name).strip() else f"feature {index}"
        radius = 0.0
        if kind in LINE_TYPES:
            radius = self.width(props, "width_m", self.options.line_width_m, path) / 2.0
        elif kind in POINT_TYPES:
            radius = self.width(props, "radius_m", self.options.point_radius_m, path)
        coords = shapely.get_coordinates(geom)
        bad = ~np.isfinite(coords).all(axis=1) | (np.abs(coords[:, 0]) > 180.0) | (
            np.abs(coords[:, 1]) > 90.0)
        if bad.any():
            lon, lat = coords[int(np.argmax(bad))]
            raise self.fail(f"{path}.geometry.coordinates",
                            f"position [{lon!r}, {lat!r}] is not [lon, lat] in degrees",
                            "GeoJSON is WGS84 [longitude, latitude]: reproject the chart to "
                            "EPSG:4326 or swap the axes")
        return name, geom, radius


def _short(value: Any) -> str:
    text = json.dumps(value) if not isinstance(value, str) else repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _features(data: Any, reader: _Reader) -> list[Any]:
    if not isinstance(data, dict):
        raise reader.fail("", f"is not a GeoJSON object, got {_short(data)}",
                          "export the chart as a GeoJSON FeatureCollection")
    crs = data.get("crs")
    if crs is not None:
        name = (crs.get("properties") or {}).get("name") if isinstance(crs, dict) else None
        if name not in WGS84_CRS:
            raise reader.fail("crs", f"names {_short(name)}, not WGS84 longitude/latitude",
                              "export the chart in EPSG:4326 (WGS84)")
    kind = data.get("type")
    if kind == "Feature":
        return [data]
    if kind != "FeatureCollection":
        raise reader.fail("type", f"expected FeatureCollection or Feature, got {_short(kind)}",
                          "export the chart as a GeoJSON FeatureCollection")
    features = data.get("features")
    if not isinstance(features, list):
        raise reader.fail("features", f"must be a list, got {_short(features)}",
                          "give the features as a JSON array")
    return features


def _parts(geom: BaseGeometry) -> list[Polygon]:
    """The polygons of a geometry (make_valid may give collections with lines and points)."""
    out: list[Polygon] = []
    for part in shapely.get_parts(geom):
        if isinstance(part, Polygon):
            if part.area >= MIN_AREA_M2:
                out.append(part)
        elif part.geom_type in ("MultiPolygon", "GeometryCollection"):
            out.extend(_parts(part))
    return out


def _project(geoms: np.ndarray, frame: LocalFrame) -> np.ndarray:
    """Every geometry from [lon, lat] to local [x_m, y_m], in one vectorised call."""
    def to_local(lonlat: np.ndarray) -> np.ndarray:
        x, y = frame.to_local_arrays(lonlat[:, 1], lonlat[:, 0])
        return np.column_stack((x, y))

    return shapely.transform(geoms, to_local)


def read_geojson(path: str | Path, frame: LocalFrame, options: GeoJsonOptions | None = None
                 ) -> tuple[list[str], list[Polygon], list[str]]:
    """(names, local polygons, warnings) of a GeoJSON chart; ConfigError on a bad file."""
    options = options or GeoJsonOptions()
    file = str(path)
    reader = _Reader(file, frame, options)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise reader.fail("", f"cannot be read ({exc})",
                          "give a readable UTF-8 GeoJSON file") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ConfigError(file, "", f"is not valid JSON: {exc.msg} at column {exc.colno}",
                          "export the chart again as GeoJSON", exc.lineno) from None
    rows = [(i, g) for i, f in enumerate(_features(data, reader))
            if (g := reader.geometry(i, f)) is not None]
    if not rows:
        return [], [], []
    geoms = _project(np.array([shapely.force_2d(g[1]) for _, g in rows], dtype=object), frame)
    far = shapely.distance(geoms, shapely.Point(0.0, 0.0)) > LIMIT_M
    if far.any():
        i = rows[int(np.argmax(far))][0]
        raise reader.fail(f"features[{i}].geometry", "lies more than 1000 km from the origin",
                          "check that positions are [longitude, latitude] and the origin is "
                          "in the charted area")
    warnings: list[str] = []
    invalid = ~shapely.is_valid(geoms)
    for k in np.flatnonzero(invalid):
        i, (name, _, _) = rows[k]
        warnings.append(f"features[{i}] ({name!r}): {shapely.is_valid_reason(geoms[k])}; "
                        "repaired with make_valid, check the outline")
    if invalid.any():
        geoms[invalid] = shapely.make_valid(geoms[invalid])
    if options.area is not None:
        box = options.area.local_polygon(frame)
        shapely.prepare(box)
        inside = shapely.intersects(box, geoms)
        partly = inside & ~shapely.contains(box, geoms)
        geoms[partly] = shapely.intersection(geoms[partly], box)
        geoms[~inside] = None
    if options.simplify_tolerance_m > 0.0:
        kept = ~shapely.is_missing(geoms)
        geoms[kept] = shapely.simplify(geoms[kept], options.simplify_tolerance_m,
                                       preserve_topology=True)
    # Lines and points are buffered after the simplification, so their rounded ends are exact.
    radii = np.array([g[2] for _, g in rows])
    buffered = (radii > 0.0) & ~shapely.is_missing(geoms)
    geoms[buffered] = shapely.buffer(geoms[buffered], radii[buffered],
                                     quad_segs=BUFFER_QUAD_SEGMENTS)
    broken = ~shapely.is_missing(geoms) & ~shapely.is_valid(geoms)  # rare: a simplified ring
    geoms[broken] = shapely.make_valid(geoms[broken])  # touching itself
    names: list[str] = []
    polygons: list[Polygon] = []
    seen: set[str] = set()
    for (i, (name, _, _)), geom in zip(rows, geoms, strict=True):
        if geom is None:
            continue
        parts = _parts(geom)
        if name in seen:
            name = f"{name} (feature {i})"
        seen.add(name)
        for j, part in enumerate(parts):
            if part.interiors:
                warnings.append(f"features[{i}] ({name!r}): {len(part.interiors)} hole(s) "
                                "filled; the planner treats an obstacle's holes as part of it")
                part = Polygon(part.exterior)
            names.append(name if len(parts) == 1 else f"{name}[{j}]")
            polygons.append(part)
    return names, polygons, warnings


def load_geojson_chart(path: str | Path, origin: tuple[float, float] | None,
                       options: GeoJsonOptions | None = None) -> Chart:
    """A GeoJSON chart in the local frame about `origin` (lat_deg, lon_deg).

    GeoJSON carries no origin, so the caller gives one (the service's `origin:`, the
    simulator's `home:`); without it this is a ConfigError that says so.
    """
    if origin is None:
        raise ConfigError(str(path), "origin", "a GeoJSON chart has no origin for local metres",
                          "add `origin: {lat_deg, lon_deg}` to the service config")
    frame = LocalFrame(origin[0], origin[1])
    names, polygons, warnings = read_geojson(path, frame, options)
    return Chart(origin[0], origin[1], tuple(names), tuple(polygons), source=str(path),
                 warnings=tuple(warnings), channels=read_geojson_channels(path, frame))


def read_geojson_channels(path: str | Path, frame: LocalFrame) -> tuple[Channel, ...]:
    """The channels of a GeoJSON chart: LineString features with `"papf:kind": "channel"`,
    `width_m` (required), and optional `lane_fraction` and `speed_mps` properties."""
    file = str(path)
    reader = _Reader(file, frame, GeoJsonOptions())
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        return ()  # read_geojson, called first, reports an unreadable file
    out: list[Channel] = []
    for i, feature in enumerate(_features(data, reader)):
        props = (feature.get("properties") or {}) if isinstance(feature, dict) else {}
        if not isinstance(props, dict) or props.get(KIND_KEY) != CHANNEL_KIND:
            continue
        path_i = f"features[{i}]"
        raw = feature.get("geometry")
        if not isinstance(raw, dict) or raw.get("type") != "LineString":
            raise reader.fail(f"{path_i}.geometry", "a channel must be a LineString (its "
                              "centreline)", "draw the channel's centreline as a line and "
                              "give its width in properties.width_m")
        if "width_m" not in props:
            raise reader.fail(f"{path_i}.properties.width_m", "is missing",
                              "give the channel's width in metres")
        width = reader.width(props, "width_m", 0.0, path_i)
        extra = {}
        for key, low, high in (("lane_fraction", 0.0, 0.49), ("speed_mps", 0.0, 100.0)):
            if key in props:
                value = props[key]
                if isinstance(value, bool) or not isinstance(value, int | float) or not (
                        math.isfinite(value) and low <= value <= high):
                    raise reader.fail(f"{path_i}.properties.{key}", f"must be a number in "
                                      f"[{low:g}, {high:g}], got {value!r}",
                                      f"give {key} or leave it out")
                extra[key] = float(value)
        try:
            lonlat = shapely.get_coordinates(shape(raw))
        except (ValueError, TypeError, AttributeError, IndexError, KeyError,
                shapely.errors.GEOSException) as exc:
            raise reader.fail(f"{path_i}.geometry.coordinates", f"is not a valid LineString "
                              f"({exc})", "give [lon, lat] positions") from None
        x, y = frame.to_local_arrays(lonlat[:, 1], lonlat[:, 0])
        name = str(props.get("name") or f"channel {i}")
        try:
            out.append(Channel(name, tuple(zip(x.tolist(), y.tolist(), strict=True)), width,
                               extra.get("lane_fraction"), extra.get("speed_mps")))
        except ValueError as exc:
            raise reader.fail(f"{path_i}.geometry", str(exc),
                              "draw a centreline that does not cross itself") from None
    return tuple(out)

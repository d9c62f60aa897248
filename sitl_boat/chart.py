"""The world's obstacles from a GeoJSON chart (RFC 7946: WGS84 [lon, lat]).

The scenario's `chart: {file, line_width_m, point_radius_m}` names the chart. The companion
reads the same section, so the simulator's truth and the companion's planning see the same
world. The simulator reads the file on its own (it shares no code with the companion) and
keeps the drawn outlines exactly: no simplification or clipping, which are the companion's
planning approximations, not the world. Polygons and MultiPolygons as drawn, LineStrings
buffered to a width and Points to a radius (per feature `width_m` / `radius_m` first).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import shapely
from shapely.geometry import Polygon, shape

from sitl_boat.geodesy import LocalFrame
from sitl_boat.truth import Obstacle

BUFFER_QUAD_SEGMENTS = 8


class ChartFileError(ValueError):
    """A chart file the simulator cannot use; `key` is the JSON path of the problem."""

    def __init__(self, key: str, problem: str) -> None:
        self.key, self.problem = key, problem
        super().__init__(f"{key}: {problem}" if key else problem)


def _radius(props: dict[str, Any], key: str, default: float, path: str) -> float:
    value = props.get(key, default)
    if isinstance(value, bool) or not isinstance(value, int | float) or not 0 < value <= 1e3:
        raise ChartFileError(f"{path}.properties.{key}", f"must be a number in (0, 1000] m, "
                             f"got {value!r}")
    return float(value)


def _local(geom: Any, frame: LocalFrame) -> Any:
    def convert(lonlat: np.ndarray) -> np.ndarray:
        return np.array([frame.to_local_xy(float(lat), float(lon)) for lon, lat in lonlat])

    return shapely.transform(geom, convert)


def read_chart(path: str | Path, frame: LocalFrame, line_width_m: float,
               point_radius_m: float) -> tuple[Obstacle, ...]:
    """The chart's obstacles in local metres about `frame`'s home."""
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ChartFileError("", f"cannot read it as GeoJSON ({exc})") from None
    if not isinstance(data, dict):
        raise ChartFileError("", "is not a GeoJSON object")
    features = [data] if data.get("type") == "Feature" else data.get("features")
    if not isinstance(features, list):
        raise ChartFileError("features", "a FeatureCollection needs a list of features")
    out: list[Obstacle] = []
    names: set[str] = set()
    for i, feature in enumerate(features):
        path_i = f"features[{i}]"
        if not isinstance(feature, dict):
            raise ChartFileError(path_i, "is not a GeoJSON Feature")
        props = feature.get("properties") or {}
        raw = feature.get("geometry")
        if raw is None or (isinstance(props, dict) and props.get("papf:kind") == "channel"):
            continue  # unlocated, or a channel's centreline (water for the companion's rule 9)
        try:
            geom = shapely.force_2d(shape(raw))
        except Exception as exc:  # shapely raises many kinds on malformed coordinates
            raise ChartFileError(f"{path_i}.geometry", f"is not valid GeoJSON ({exc})") from None
        kind = geom.geom_type
        if kind not in ("Polygon", "MultiPolygon", "LineString", "MultiLineString", "Point",
                        "MultiPoint"):
            raise ChartFileError(f"{path_i}.geometry.type", f"unsupported geometry {kind}")
        geom = _local(geom, frame)
        if "Line" in kind:
            geom = geom.buffer(_radius(props, "width_m", line_width_m, path_i) / 2,
                               quad_segs=BUFFER_QUAD_SEGMENTS)
        elif "Point" in kind:
            geom = geom.buffer(_radius(props, "radius_m", point_radius_m, path_i),
                               quad_segs=BUFFER_QUAD_SEGMENTS)
        if not geom.is_valid:
            geom = shapely.make_valid(geom)
        parts = [p for p in shapely.get_parts(geom) if isinstance(p, Polygon) and p.area > 0]
        name = str(props.get("name") or f"feature {i}")
        if name in names:
            name = f"{name} (feature {i})"
        names.add(name)
        for j, part in enumerate(parts):
            out.append(Obstacle(name=name if len(parts) == 1 else f"{name}[{j}]",
                                polygon=Polygon(part.exterior)))
    return tuple(out)

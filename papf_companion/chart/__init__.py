"""The chart: static obstacles from YAML or GeoJSON, in local ENU metres, and their index.

`load_chart` reads either format (by the file's suffix); `ChartIndex` answers "which
obstacles are in range of this position" so a chart of thousands of features costs the
planner no more than the few near the boat.
"""

from __future__ import annotations

from pathlib import Path

from papf_companion.chart.geojson import Area, GeoJsonOptions, load_geojson_chart, read_geojson
from papf_companion.chart.index import ChartIndex, planner_range_m
from papf_companion.chart.model import MARGIN_QUAD_SEGMENTS, Chart
from papf_companion.chart.yamlchart import (
    LIMIT_M,
    MAX_NAME_CHARS,
    MAX_RADIUS_M,
    SHAPE_KEYS,
    load_yaml_chart,
    parse_obstacles,
)

GEOJSON_SUFFIXES = (".geojson", ".json")


def is_geojson(path: str | Path) -> bool:
    return Path(path).suffix.lower() in GEOJSON_SUFFIXES


def load_chart(path: str | Path, *, origin: tuple[float, float] | None = None,
               options: GeoJsonOptions | None = None) -> Chart:
    """A chart from a YAML chart / scenario file, or from GeoJSON about `origin`.

    A YAML file carries its own origin (`home:` or `origin:`); `origin` is for GeoJSON only.
    """
    if is_geojson(path):
        return load_geojson_chart(path, origin, options)
    return load_yaml_chart(path, options)


__all__ = [
    "GEOJSON_SUFFIXES",
    "LIMIT_M",
    "MARGIN_QUAD_SEGMENTS",
    "MAX_NAME_CHARS",
    "MAX_RADIUS_M",
    "SHAPE_KEYS",
    "Area",
    "Chart",
    "ChartIndex",
    "GeoJsonOptions",
    "is_geojson",
    "load_chart",
    "load_geojson_chart",
    "load_yaml_chart",
    "parse_obstacles",
    "planner_range_m",
    "read_geojson",
]

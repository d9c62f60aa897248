"""The static obstacles: the `chart` section (a chart file and/or inline obstacles).

Everything ends in the service's local frame; a chart file with another origin is carried
over through WGS84, so a chart and a config written about different homes still agree.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from shapely.geometry import Polygon

from papf_companion.chart.geojson import Area, GeoJsonOptions
from papf_companion.config.yamlio import Section


@dataclass(frozen=True)
class ChartConfig:
    """Static obstacles, already in the service's local frame (metres about `origin`)."""

    names: tuple[str, ...] = ()
    polygons: tuple[Polygon, ...] = ()
    margin_m: float = 2.0
    """Static safety margin: outlines are grown by this before planning."""
    source: str = ""
    line_width_m: float = 4.0
    """GeoJSON: full width of a LineString feature without its own `width_m`."""
    point_radius_m: float = 2.0
    """GeoJSON: radius of a Point feature without its own `radius_m`."""
    simplify_tolerance_m: float = 0.5
    """GeoJSON: simplified outlines stay within this of the drawn ones (<= margin_m)."""
    area: Area | None = None
    """GeoJSON: the area of operation; None keeps everything."""
    query_range_m: float | None = None
    """Obstacles within this of the boat are planned on (None: planner_range_m(planner))."""
    warnings: tuple[str, ...] = ()
    """What the chart reader repaired (invalid outlines, filled holes)."""
    channels: tuple[Any, ...] = ()
    """Narrow channels (planning.channel.Channel) from the chart and `chart.channels`."""


def parse_chart(sec: Section | None, origin: tuple[float, float] | None, base: Path,
           file: str, lines: Mapping[str, int]) -> tuple[ChartConfig, tuple[float, float] | None]:
    """Obstacles from `chart.file` and/or inline `chart.obstacles`, in our local frame.

    The frame's origin is `origin:` when given, else the chart file's own origin (its
    `home:`). Obstacles of a chart file with another origin are carried over through WGS84.
    """
    from papf_companion.chart import is_geojson, load_chart, parse_obstacles
    from papf_companion.geodesy import LocalFrame

    if sec is None:
        return ChartConfig(), origin
    margin = sec.number("margin_m", ChartConfig.margin_m, min_value=0.0, max_value=1e3)
    options = geojson_options(sec, margin)
    d = ChartConfig()
    query_range = (sec.number("query_range_m", min_value=1.0, max_value=1e5)
                   if sec.has("query_range_m") else d.query_range_m)
    names: list[str] = []
    polygons: list[Polygon] = []
    sources: list[str] = []
    warnings: tuple[str, ...] = ()
    channels: list[Any] = []
    if sec.has("file"):
        rel = sec.text("file")
        path = (base / rel) if not Path(rel).is_absolute() else Path(rel)
        if not path.is_file():
            sec.fail("file", f"no such file {str(path)!r}", "give a path relative to this file")
        if is_geojson(path) and origin is None:
            sec.fail("file", "is a GeoJSON chart, which has no origin for local metres",
                     "add `origin: {lat_deg, lon_deg}` at the top level")
        chart = load_chart(path, origin=origin, options=options)
        warnings = chart.warnings
        sources.append(str(path))
        if origin is None:
            origin = (chart.origin_lat_deg, chart.origin_lon_deg)
        same = math.isclose(origin[0], chart.origin_lat_deg, abs_tol=1e-9) and math.isclose(
            origin[1], chart.origin_lon_deg, abs_tol=1e-9)
        ours = LocalFrame(*origin)
        theirs = chart.frame()
        for name, poly in zip(chart.names, chart.polygons, strict=True):
            if not same:
                ring = [ours.to_local(*theirs.to_geodetic(x, y)) for x, y in poly.exterior.coords]
                poly = Polygon(ring)
            names.append(name)
            polygons.append(poly)
        for ch in chart.channels:
            if not same:
                ch = dataclasses.replace(ch, centreline=tuple(
                    ours.to_local(*theirs.to_geodetic(x, y)) for x, y in ch.centreline))
            channels.append(ch)
    if sec.has("obstacles"):
        if origin is None:
            sec.fail("obstacles", "needs an origin for its local coordinates",
                     "add `origin: {lat_deg, lon_deg}` at the top level or a `chart.file`")
        raw = sec.raw("obstacles")
        for name, poly in parse_obstacles(raw, sec.key_path("obstacles"), file, lines,
                                          LocalFrame(*origin)):
            names.append(name)
            polygons.append(poly)
    if sec.has("channels"):
        from papf_companion.chart.yamlchart import parse_channels

        if origin is None:
            sec.fail("channels", "needs an origin for its local coordinates",
                     "add `origin: {lat_deg, lon_deg}` at the top level or a `chart.file`")
        channels += parse_channels(sec.raw("channels"), sec.key_path("channels"), file, lines,
                                   LocalFrame(*origin))
    twice = sorted({c.name for c in channels if [d.name for d in channels].count(c.name) > 1})
    if twice:
        sec.fail("channels", f"channel name {twice[0]!r} appears twice",
                 "give every channel a unique name")
    dupes = sorted({n for n in names if names.count(n) > 1})
    if dupes:
        sec.fail("obstacles", f"obstacle name {dupes[0]!r} appears twice",
                 "give every obstacle a unique name")
    sec.done()
    return ChartConfig(tuple(names), tuple(polygons), margin, ", ".join(sources),
                       options.line_width_m, options.point_radius_m,
                       options.simplify_tolerance_m, options.area, query_range,
                       warnings, tuple(channels)), origin


def geojson_options(sec: Section, margin_m: float) -> GeoJsonOptions:
    """How a GeoJSON chart is read: buffer widths, simplification and the area."""
    d = ChartConfig()
    tolerance = sec.number("simplify_tolerance_m", min(d.simplify_tolerance_m, margin_m),
                           min_value=0.0, max_value=100.0)
    if tolerance > margin_m:
        sec.fail("simplify_tolerance_m", f"{tolerance:g} m exceeds margin_m {margin_m:g} m: a "
                 "simplified outline could cut into the real one by more than the margin",
                 "keep simplify_tolerance_m <= margin_m")
    area = None
    asec = sec.section("area", required=False)
    if asec is not None:
        values = (asec.number("south_deg", min_value=-90.0, max_value=90.0),
                  asec.number("west_deg", min_value=-180.0, max_value=180.0),
                  asec.number("north_deg", min_value=-90.0, max_value=90.0),
                  asec.number("east_deg", min_value=-180.0, max_value=180.0))
        try:
            area = Area(*values)
        except ValueError as exc:
            asec.fail("", str(exc), "give the box's south < north and west < east edges")
        asec.done()
    return GeoJsonOptions(
        line_width_m=sec.number("line_width_m", d.line_width_m, min_value=0.0,
                                min_exclusive=True, max_value=1e3),
        point_radius_m=sec.number("point_radius_m", d.point_radius_m, min_value=0.0,
                                  min_exclusive=True, max_value=1e3),
        simplify_tolerance_m=tolerance,
        area=area,
    )

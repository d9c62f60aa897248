"""Static obstacles (the chart) from YAML, in the simulator's scenario `obstacles:` format.

One file can drive the simulator, the service and the log analyser: `load_chart` reads the
origin (`home:` as the simulator writes it, or `origin:`) and the `obstacles:` list, and ignores
every other top-level section (traffic, environment, ...) since those belong to the simulator,
except `chart:`, which links a GeoJSON chart both the simulator and the service read.
Each obstacle is `{name, circle | polygon | circle_ll | polygon_ll}`; lat/lon shapes are brought
into the local frame about the origin, circles become 64-gons (`circle_polygon`, the same
outline the simulator uses), and every mistake is a ConfigError naming file, key path and line.
"""

from __future__ import annotations

import dataclasses
import math
import re
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any, TypeVar

from shapely.geometry import Polygon
from shapely.validation import explain_validity

from papf_companion.chart.geojson import GeoJsonOptions, read_geojson, read_geojson_channels
from papf_companion.chart.model import Chart
from papf_companion.config.errors import ConfigError
from papf_companion.config.yamlio import Section, load_yaml
from papf_companion.geodesy import LocalFrame
from papf_companion.planning.channel import Channel
from papf_companion.planning.obstacles import circle_polygon

LIMIT_M = 1e6
"""Local coordinates beyond 1000 km of the origin are a units mistake."""
MAX_RADIUS_M = 1e4
MAX_NAME_CHARS = 64
SHAPE_KEYS = ("circle", "polygon", "circle_ll", "polygon_ll")
CHANNEL_KEYS = ("name", "centreline", "centreline_ll", "width_m", "lane_fraction", "speed_mps")
_T = TypeVar("_T")


def _nearest_line(lines: Mapping[str, int], path: str) -> int | None:
    """The line of `path`, else of its closest ancestor (a missing key has no line)."""
    probe = path
    while probe:
        if probe in lines:
            return lines[probe]
        parent = re.sub(r"(\.[^.\[\]]+|\[\d+\])$", "", probe)
        if parent == probe:
            break
        probe = parent
    return lines.get(probe)


def _number(value: Any) -> float | None:
    if isinstance(value, bool) or not isinstance(value, int | float):
        return None
    return float(value)


def _points(
    sec: Section, key: str, lat_lon: bool, frame: LocalFrame, least: int = 3
) -> list[tuple[float, float]]:
    point_shape = "[lat_deg, lon_deg]" if lat_lon else "[x_m, y_m]"
    shape = f"[{point_shape}, ...]"
    raw = sec.raw(key)
    if not isinstance(raw, list) or len(raw) < least:
        got = f"{len(raw)} point(s)" if isinstance(raw, list) else repr(raw)
        sec.fail(key, f"needs at least {least} points, got {got}", f"write {shape}")
    limits = ((-90.0, 90.0), (-180.0, 180.0)) if lat_lon else ((-LIMIT_M, LIMIT_M),) * 2
    names = ("lat_deg", "lon_deg") if lat_lon else ("x_m", "y_m")
    out = []
    for i, point in enumerate(raw):
        path = f"{sec.key_path(key)}[{i}]"
        if not isinstance(point, list) or len(point) != 2:
            raise ConfigError(
                sec.file, path, f"expected a point {point_shape}, got {point!r}",
                f"write {point_shape}", _nearest_line(sec.lines, path),
            )
        values = []
        for value, name, (low, high) in zip(point, names, limits, strict=True):
            number = _number(value)
            if number is None or not math.isfinite(number) or not low <= number <= high:
                raise ConfigError(
                    sec.file, path, f"{name} {value!r} is not a finite number in "
                    f"[{low:g}, {high:g}]", f"write {point_shape} with finite numbers",
                    _nearest_line(sec.lines, path),
                )
            values.append(number)
        out.append(frame.to_local(values[0], values[1]) if lat_lon else (values[0], values[1]))
    return out


def _only(sec: Section, allowed: tuple[str, ...]) -> None:
    """Unknown keys first: a typo must be named before it looks like a missing key."""
    unknown = [k for k in sec.data if k not in allowed]
    if unknown:
        sec.fail(unknown[0], "unknown key", "known keys here: " + ", ".join(allowed))


def _circle(sec: Section, key: str, frame: LocalFrame) -> Polygon:
    shp = sec.section(key)
    assert shp is not None
    _only(shp, ("x_m", "y_m", "radius_m") if key == "circle" else
          ("lat_deg", "lon_deg", "radius_m"))
    if key == "circle":
        x = shp.number("x_m", min_value=-LIMIT_M, max_value=LIMIT_M)
        y = shp.number("y_m", min_value=-LIMIT_M, max_value=LIMIT_M)
    else:
        x, y = frame.to_local(
            shp.number("lat_deg", min_value=-90.0, max_value=90.0),
            shp.number("lon_deg", min_value=-180.0, max_value=180.0),
        )
    radius = shp.number("radius_m", min_value=0.0, min_exclusive=True, max_value=MAX_RADIUS_M)
    shp.done()
    return circle_polygon(x, y, radius)


def _obstacle(
    sec: Section, seen: dict[str, str], frame: LocalFrame
) -> tuple[str, Polygon]:
    _only(sec, ("name", *SHAPE_KEYS))
    if not sec.has("name"):
        sec.fail("", "has no name", "add `name: <unique text>` to every obstacle")
    name = sec.text("name")
    if not name.strip() or len(name) > MAX_NAME_CHARS:
        sec.fail("name", f"{name!r} must be 1 to {MAX_NAME_CHARS} characters",
                 "give a short unique name")
    if name in seen:
        sec.fail("name", f"duplicate obstacle name {name!r} (first at {seen[name]})",
                 "give every obstacle its own name")
    seen[name] = sec.path
    shapes = [k for k in SHAPE_KEYS if sec.has(k)]
    if len(shapes) != 1:
        got = "none" if not shapes else " and ".join(shapes)
        sec.fail("", f"needs exactly one shape key of {', '.join(SHAPE_KEYS)}, got {got}",
                 "give one shape per obstacle")
    kind = shapes[0]
    if kind in ("circle", "circle_ll"):
        poly = _circle(sec, kind, frame)
    else:
        poly = Polygon(_points(sec, kind, kind == "polygon_ll", frame))
        if not poly.is_valid or poly.area <= 0.0:
            sec.fail(kind, f"is not a valid polygon ({explain_validity(poly)})",
                     "list the vertices in order around the outline, without self-crossing")
    sec.done()
    return name, poly


def _parse_items(
    items: Any, key: str, file: str, lines: Mapping[str, int], what: str, fix: str,
    parse_one: Callable[[Section, dict[str, str]], _T],
) -> list[_T]:
    """Each item of a YAML list (at key path `key`) through `parse_one`, sharing `seen` names.

    An error from deep inside an item that has no line (a missing key) gets the line of its
    nearest ancestor, so every mistake still points into the file.
    """
    if items is None:
        return []
    if not isinstance(items, list):
        raise ConfigError(file, key, f"must be a list of {what}, got {items!r}", fix,
                          _nearest_line(lines, key))
    seen: dict[str, str] = {}
    out = []
    for i, item in enumerate(items):
        path = f"{key}[{i}]"
        try:
            out.append(parse_one(Section(item, path, file, lines), seen))
        except ConfigError as exc:
            if exc.line is not None:
                raise
            raise ConfigError(exc.file, exc.key, exc.problem, exc.fix,
                              _nearest_line(lines, exc.key)) from None
    return out


def parse_obstacles(
    items: Any, key: str, file: str, lines: Mapping[str, int], frame: LocalFrame
) -> list[tuple[str, Polygon]]:
    """Validate an `obstacles:` list (at key path `key`) into named local polygons."""
    return _parse_items(items, key, file, lines, "obstacles",
                        "write each obstacle as a `- name: ...` list item",
                        lambda sec, seen: _obstacle(sec, seen, frame))


def _channel(sec: Section, seen: dict[str, str], frame: LocalFrame) -> Channel:
    _only(sec, CHANNEL_KEYS)
    if not sec.has("name"):
        sec.fail("", "has no name", "add `name: <unique text>` to every channel")
    name = sec.text("name")
    if not name.strip() or len(name) > MAX_NAME_CHARS or name in seen:
        sec.fail("name", f"{name!r} must be 1 to {MAX_NAME_CHARS} characters and unique",
                 "give every channel its own short name")
    seen[name] = sec.path
    keys = [k for k in ("centreline", "centreline_ll") if sec.has(k)]
    if len(keys) != 1:
        sec.fail("", "needs exactly one of centreline ([[x_m, y_m], ...]) or centreline_ll "
                 "([[lat_deg, lon_deg], ...])", "give the channel's centreline once")
    points = _points(sec, keys[0], keys[0] == "centreline_ll", frame, least=2)
    width = sec.number("width_m", min_value=0.0, min_exclusive=True, max_value=1e4)
    lane = (sec.number("lane_fraction", min_value=0.0, max_value=0.49)
            if sec.has("lane_fraction") else None)
    speed = (sec.number("speed_mps", min_value=0.0, min_exclusive=True, max_value=100.0)
             if sec.has("speed_mps") else None)
    sec.done()
    try:
        return Channel(name, tuple(points), width, lane, speed)
    except ValueError as exc:
        sec.fail(keys[0], str(exc), "give a centreline that does not cross itself")
    raise AssertionError  # unreachable: fail raises


def parse_channels(
    items: Any, key: str, file: str, lines: Mapping[str, int], frame: LocalFrame
) -> list[Channel]:
    """Validate a `channels:` list (rule 9: centreline + width, water not obstacles)."""
    return _parse_items(items, key, file, lines, "channels",
                        "write each channel as a `- name: ...` list item with centreline "
                        "and width_m", lambda sec, seen: _channel(sec, seen, frame))


def _origin(top: Section) -> tuple[float, float, float]:
    keys = [k for k in ("home", "origin") if top.has(k)]
    if not keys:
        top.fail("", "has no origin for its local coordinates",
                 "add `origin: {lat_deg: .., lon_deg: ..}` (or the simulator's `home:`)")
    if len(keys) == 2:
        top.fail("origin", "contradicts `home:`: the local frame needs one origin",
                 "keep either `home:` or `origin:`")
    sec = top.section(keys[0])
    assert sec is not None
    lat = sec.number("lat_deg", min_value=-90.0, max_value=90.0)
    lon = sec.number("lon_deg", min_value=-180.0, max_value=180.0)
    alt = sec.number("alt_m", 0.0, min_value=-500.0, max_value=9000.0)
    # The simulator's home also carries its start heading; it means nothing to a chart.
    sec.done(known=("heading_deg",) if keys[0] == "home" else ())
    return lat, lon, alt


def _linked_geojson(top: Section, base: Path, frame: LocalFrame, options: GeoJsonOptions | None
                    ) -> tuple[list[str], list[Polygon], list[str], list[Channel]]:
    """The obstacles of the GeoJSON chart a `chart: {file, line_width_m, point_radius_m}`
    section names (the simulator reads the same section, so both see the same world)."""
    sec = top.section("chart", required=False)
    if sec is None:
        return [], [], [], []
    opts = options or GeoJsonOptions()
    rel = sec.text("file")
    path = Path(rel) if Path(rel).is_absolute() else base / rel
    if not path.is_file():
        sec.fail("file", f"no such file {str(path)!r}",
                 "give the GeoJSON chart's path relative to this file")
    opts = dataclasses.replace(
        opts,
        line_width_m=sec.number("line_width_m", opts.line_width_m, min_value=0.0,
                                min_exclusive=True, max_value=1e3),
        point_radius_m=sec.number("point_radius_m", opts.point_radius_m, min_value=0.0,
                                  min_exclusive=True, max_value=1e3),
    )
    sec.done()
    names, polygons, warnings = read_geojson(path, frame, opts)
    return names, polygons, warnings, list(read_geojson_channels(path, frame))


def load_yaml_chart(path: str | Path, options: GeoJsonOptions | None = None) -> Chart:
    """Read a chart (or simulator scenario) file; every problem is a ConfigError.

    `options` apply to the GeoJSON chart a `chart:` section links (its own widths win).
    """
    file = str(path)
    data, lines = load_yaml(path)
    top = Section(data, "", file, lines)
    lat, lon, alt = _origin(top)
    try:
        frame = LocalFrame(lat, lon, alt)
    except ValueError as exc:  # unreachable after the range checks; kept for a clear message
        raise ConfigError(file, "origin", str(exc), "fix the origin") from None
    items = parse_obstacles(top.raw("obstacles"), "obstacles", file, lines, frame)
    channels = parse_channels(top.raw("channels"), "channels", file, lines, frame)
    names = [n for n, _ in items]
    polygons = [p for _, p in items]
    more_names, more_polygons, warnings, more_channels = _linked_geojson(
        top, Path(path).resolve().parent, frame, options)
    clash = set(names) & set(more_names)
    if clash:
        top.fail("chart.file", f"obstacle name {sorted(clash)[0]!r} is both in `obstacles:` "
                 "and in the GeoJSON chart", "rename one of them")
    return Chart(
        origin_lat_deg=lat,
        origin_lon_deg=lon,
        names=tuple(names + more_names),
        polygons=tuple(polygons + more_polygons),
        origin_alt_m=alt,
        source=file,
        warnings=tuple(warnings),
        channels=tuple(channels + more_channels),
    )

"""The YAML scenario file, validated once at load into frozen dataclasses.

Every mistake in a file is a :class:`ScenarioError` whose message names the file and line, the
key path (``traffic[1].speed_mps``), the bad value, what is allowed and how to fix it, so a user
never has to read this module to correct a scenario. Degrees appear only here, at the YAML edge;
everything handed on is in radians and metres (local ENU about ``home``).

See docs/sitl_boat_world.md for the file format, key by key.
"""

from __future__ import annotations

import difflib
import functools
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

import yaml
from shapely.geometry import Point, Polygon
from shapely.validation import explain_validity

from sitl_boat.chart import ChartFileError, read_chart
from sitl_boat.dynamics import BoatParams
from sitl_boat.environment import EnvironmentParams
from sitl_boat.geodesy import LocalFrame
from sitl_boat.traffic import VesselSpec
from sitl_boat.truth import Obstacle, TruthConfig

CIRCLE_QUAD_SEGMENTS = 16  # a circle becomes a 64-gon (inscribed; radius error 0.12 %)
_PARAM_NAME = re.compile(r"^[A-Z][A-Z0-9_]{0,15}$")


class ScenarioError(ValueError):
    """A scenario file (or dict) that cannot be used; the message says what to change."""


@dataclass(frozen=True, slots=True)
class Home:
    lat_deg: float
    lon_deg: float
    alt_m: float = 0.0
    heading_deg: float = 0.0


@dataclass(frozen=True, slots=True)
class Start:
    """Initial own-ship pose in local metres (lat/lon in the file is converted at load)."""

    x_m: float = 0.0
    y_m: float = 0.0
    heading_rad: float = 0.0
    speed_mps: float = 0.0


@dataclass(frozen=True, slots=True)
class SensorParams:
    """GPS receiver behaviour other than its noise (noise lives in EnvironmentParams)."""

    gps_lock_time_s: float = 10.0
    """Simulated seconds from start until the GPS reports a 3-D fix (ArduRover's SITL: ~10)."""
    gps_rate_hz: float = 5.0
    """How often a new GPS / compass sample is drawn."""


@dataclass(frozen=True, slots=True)
class Scenario:
    name: str
    home: Home
    start: Start
    obstacles: tuple[Obstacle, ...] = ()
    traffic: tuple[VesselSpec, ...] = ()
    environment: EnvironmentParams = field(default_factory=EnvironmentParams)
    sensors: SensorParams = field(default_factory=SensorParams)
    boat: BoatParams = field(default_factory=BoatParams)
    params: Mapping[str, float] = field(default_factory=lambda: MappingProxyType({}))
    """Autopilot parameter overrides (e.g. WP_SPEED), passed through unvalidated by name."""
    truth: TruthConfig = field(default_factory=TruthConfig)
    nmea_out: str | None = None
    """`udp:HOST:PORT`: also send the traffic's AIS reports there as NMEA AIVDM."""
    source: str = "<default>"
    """The file it came from."""

    @property
    def seed(self) -> int:
        return self.environment.seed

    @property
    def frame(self) -> LocalFrame:
        """The local frame about home (built once per home point: its fit takes ~3 ms)."""
        return _frame_for(self.home.lat_deg, self.home.lon_deg, self.home.alt_m)


@functools.lru_cache(maxsize=32)
def _frame_for(lat_deg: float, lon_deg: float, alt_m: float) -> LocalFrame:
    return LocalFrame(lat_deg, lon_deg, alt_m)


DEFAULT_HOME = Home(lat_deg=50.7800, lon_deg=-1.2000, alt_m=0.0, heading_deg=0.0)
"""Open water in the Solent between Cowes and Portsmouth."""


def default_scenario() -> Scenario:
    """Open water, no obstacles, no traffic, calm, default boat."""
    return Scenario(name="default", home=DEFAULT_HOME,
                    start=Start(heading_rad=math.radians(DEFAULT_HOME.heading_deg)))


# --------------------------------------------------------------------------------------------
# YAML with line numbers
# --------------------------------------------------------------------------------------------

def _load_yaml(text: str, source: str) -> tuple[Any, dict[str, int]]:
    """Parse YAML, returning the data and the 1-based line of every key path."""
    loader = yaml.SafeLoader(text)
    lines: dict[str, int] = {}
    try:
        node = loader.get_single_node()
        if node is None:
            return {}, lines

        def build(n: yaml.Node, path: str) -> Any:
            lines[path] = n.start_mark.line + 1
            if isinstance(n, yaml.MappingNode):
                out: dict[Any, Any] = {}
                for k_node, v_node in n.value:
                    key = loader.construct_object(k_node, deep=True)
                    child = f"{path}.{key}" if path else str(key)
                    if key in out:
                        raise ScenarioError(
                            f"{source}:{k_node.start_mark.line + 1}: {child}: duplicate key. "
                            f"Fix: keep one '{key}' entry.")
                    lines[child] = k_node.start_mark.line + 1
                    out[key] = build(v_node, child)
                return out
            if isinstance(n, yaml.SequenceNode):
                return [build(item, f"{path}[{i}]") for i, item in enumerate(n.value)]
            return loader.construct_object(n, deep=True)

        return build(node, ""), lines
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = f"{source}:{mark.line + 1}:{mark.column + 1}" if mark else source
        raise ScenarioError(f"{where}: YAML syntax error: {exc.problem or exc}. "
                            f"Fix: correct the YAML at that line (indentation, a missing ':' "
                            f"or an unclosed bracket are the usual causes).") from None
    except yaml.YAMLError as exc:
        raise ScenarioError(f"{source}: YAML error: {exc}") from None
    finally:
        loader.dispose()


# --------------------------------------------------------------------------------------------
# Validation helpers
# --------------------------------------------------------------------------------------------

class _Checker:
    """Reads values out of the parsed YAML, failing with a precise message."""

    def __init__(self, source: str, lines: Mapping[str, int]) -> None:
        self.source = source
        self.lines = lines

    def fail(self, path: str, problem: str, fix: str) -> ScenarioError:
        line = self.lines.get(path)
        probe = path
        while line is None and probe:
            parent = re.sub(r"(\.[^.\[\]]+|\[\d+\])$", "", probe)
            if parent == probe:  # a top-level key with no line: nothing left to strip
                break
            probe = parent
            line = self.lines.get(probe)
        where = f"{self.source}:{line}" if line is not None else self.source
        return ScenarioError(f"{where}: {path}: {problem}. Fix: {fix}")

    def mapping(self, value: Any, path: str, allowed: Mapping[str, str]) -> dict[str, Any]:
        """A mapping whose keys are all in ``allowed`` (key -> description for the fix)."""
        if value is None:
            return {}
        if not isinstance(value, dict):
            raise self.fail(path, f"expected a mapping of keys, got {value!r}",
                            f"write '{path}:' followed by indented 'key: value' lines")
        for key in value:
            if not isinstance(key, str) or key not in allowed:
                child = f"{path}.{key}" if path else str(key)
                close = difflib.get_close_matches(str(key), list(allowed), n=1)
                hint = f"did you mean '{close[0]}'? " if close else ""
                raise self.fail(child, f"unknown key {key!r}",
                                f"{hint}allowed keys here: {', '.join(allowed)}")
        return value

    def number(self, data: Mapping[str, Any], key: str, path: str, *, lo: float, hi: float,
               unit: str, default: float | None = None, lo_open: bool = False,
               hi_open: bool = False) -> float:
        p = _join(path, key)
        if key not in data:
            if default is None:
                parent = path or "the top level"
                raise self.fail(p, "required key is missing",
                                f"add '{key}: <number in {unit}>' under '{parent}'")
            return default
        value = data[key]
        allowed = (f"{lo} {'<' if lo_open else '<='} {key} {'<' if hi_open else '<='} {hi} "
                   f"({unit})")
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.fail(p, f"expected a number, got {value!r}", f"use a number: {allowed}")
        value = float(value)
        if not math.isfinite(value):
            raise self.fail(p, f"got {value!r}, which is not a finite number",
                            f"use a finite number: {allowed}")
        bad_lo = value <= lo if lo_open else value < lo
        bad_hi = value >= hi if hi_open else value > hi
        if bad_lo or bad_hi:
            raise self.fail(p, f"{value!r} is out of range; allowed {allowed}",
                            "set a value within that range")
        return value

    def integer(self, data: Mapping[str, Any], key: str, path: str, *, lo: int, hi: int,
                default: int | None = None, what: str = "an integer") -> int:
        p = _join(path, key)
        if key not in data:
            if default is None:
                raise self.fail(p, "required key is missing", f"add '{key}: <{what}>'")
            return default
        value = data[key]
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.fail(p, f"expected {what}, got {value!r}",
                            f"use a whole number {lo} <= {key} <= {hi}")
        if not lo <= value <= hi:
            raise self.fail(p, f"{value!r} is out of range; allowed {lo} <= {key} <= {hi}",
                            "set a value within that range")
        return value

    def boolean(self, data: Mapping[str, Any], key: str, path: str, default: bool) -> bool:
        if key not in data:
            return default
        value = data[key]
        if not isinstance(value, bool):
            raise self.fail(_join(path, key), f"expected true or false, got {value!r}",
                            "write true or false")
        return value

    def string(self, data: Mapping[str, Any], key: str, path: str, *, max_len: int,
               default: str | None = None) -> str:
        p = _join(path, key)
        if key not in data:
            if default is None:
                raise self.fail(p, "required key is missing", f"add '{key}: <text>'")
            return default
        value = data[key]
        if not isinstance(value, str) or not value.strip():
            raise self.fail(p, f"expected non-empty text, got {value!r}",
                            "write the text, quoted if it looks like a number")
        if len(value) > max_len:
            raise self.fail(p, f"{value!r} is {len(value)} characters; at most {max_len} allowed",
                            f"shorten it to {max_len} characters")
        return value

    def points(self, value: Any, path: str, *, min_points: int, lat_lon: bool
               ) -> list[tuple[float, float]]:
        """A list of [a, b] pairs (x_m, y_m or lat_deg, lon_deg)."""
        shape = "[[lat_deg, lon_deg], ...]" if lat_lon else "[[x_m, y_m], ...]"
        if not isinstance(value, list) or len(value) < min_points:
            raise self.fail(path, f"expected a list of at least {min_points} points, got "
                            f"{value!r}", f"write {shape}")
        out = []
        for i, pt in enumerate(value):
            p = f"{path}[{i}]"
            out.append(self.pair(pt, p, lat_lon=lat_lon))
        return out

    def pair(self, pt: Any, p: str, *, lat_lon: bool) -> tuple[float, float]:
        shape = "[lat_deg, lon_deg]" if lat_lon else "[x_m, y_m]"
        if not isinstance(pt, list) or len(pt) != 2:
            raise self.fail(p, f"expected a point {shape}, got {pt!r}", f"write {shape}")
        names = ("lat_deg", "lon_deg") if lat_lon else ("x_m", "y_m")
        limits = ((-90.0, 90.0), (-180.0, 180.0)) if lat_lon else ((-1e6, 1e6), (-1e6, 1e6))
        vals = []
        for j in range(2):
            vals.append(self.number({names[j]: pt[j]}, names[j], f"{p}", lo=limits[j][0],
                                    hi=limits[j][1], unit="degrees" if lat_lon else "m"))
        return vals[0], vals[1]


def _join(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


def _exactly_one(chk: _Checker, data: Mapping[str, Any], path: str, keys: tuple[str, ...]) -> str:
    present = [k for k in keys if k in data]
    if len(present) != 1:
        got = "none of them" if not present else " and ".join(present)
        raise chk.fail(path, f"needs exactly one of {', '.join(keys)}, got {got}",
                       f"give one of {', '.join(keys)}")
    return present[0]


# --------------------------------------------------------------------------------------------
# Sections
# --------------------------------------------------------------------------------------------

_TOP_KEYS = {
    "name": "scenario name", "description": "free text", "home": "home point",
    "start": "own-ship start", "obstacles": "static obstacles", "traffic": "AIS vessels",
    "environment": "current, wind, noise", "sensors": "GPS lock and rate",
    "boat": "BoatParams overrides", "params": "autopilot parameters", "truth": "truth log",
    "task": "the companion's goals (read by papf-companion demo; the simulator ignores it)",
    "chart": "a GeoJSON chart of further obstacles",
    "channels": "narrow channels for the companion's rule 9 (the simulator ignores them)",
    "nmea_out": "udp:HOST:PORT for the traffic as NMEA AIVDM",
}


def _chart(chk: _Checker, raw: Any, frame: LocalFrame, source: str) -> tuple[Obstacle, ...]:
    """The obstacles of the GeoJSON chart `chart: {file, line_width_m, point_radius_m}`."""
    if raw is None:
        return ()
    d = chk.mapping(raw, "chart", {"file": "GeoJSON path, relative to this file",
                                   "line_width_m": "", "point_radius_m": ""})
    rel = chk.string(d, "file", "chart", max_len=4096)
    path = Path(rel) if Path(rel).is_absolute() or source.startswith("<") else (
        Path(source).resolve().parent / rel)
    if not path.is_file():
        raise chk.fail("chart.file", f"no such file {str(path)!r}",
                       "give the GeoJSON chart's path relative to the scenario file")
    try:
        return read_chart(
            path, frame,
            chk.number(d, "line_width_m", "chart", lo=0.0, lo_open=True, hi=1e3, unit="m",
                       default=4.0),
            chk.number(d, "point_radius_m", "chart", lo=0.0, lo_open=True, hi=1e3, unit="m",
                       default=2.0))
    except ChartFileError as exc:
        raise chk.fail("chart.file", f"{path}: {exc}",
                       "fix the chart (RFC 7946 GeoJSON, [lon, lat] in WGS84)") from None


def _home(chk: _Checker, raw: Any) -> Home:
    if raw is None:
        raise chk.fail("home", "required section is missing",
                       "add 'home: {lat_deg: .., lon_deg: .., alt_m: 0, heading_deg: 0}'")
    d = chk.mapping(raw, "home", {"lat_deg": "", "lon_deg": "", "alt_m": "", "heading_deg": ""})
    return Home(
        lat_deg=chk.number(d, "lat_deg", "home", lo=-89.0, hi=89.0, unit="degrees north"),
        lon_deg=chk.number(d, "lon_deg", "home", lo=-180.0, hi=180.0, unit="degrees east"),
        alt_m=chk.number(d, "alt_m", "home", lo=-500.0, hi=9000.0, unit="m above WGS84",
                         default=0.0),
        heading_deg=chk.number(d, "heading_deg", "home", lo=0.0, hi=360.0, hi_open=True,
                               unit="degrees, compass", default=0.0),
    )


def _start(chk: _Checker, raw: Any, home: Home, frame: LocalFrame) -> Start:
    d = chk.mapping(raw, "start", {"x_m": "", "y_m": "", "lat_deg": "", "lon_deg": "",
                                   "heading_deg": "", "speed_mps": ""})
    has_xy = "x_m" in d or "y_m" in d
    has_ll = "lat_deg" in d or "lon_deg" in d
    if has_xy and has_ll:
        raise chk.fail("start", "gives both x_m/y_m and lat_deg/lon_deg",
                       "give the start either in local metres or in lat/lon, not both")
    if has_ll:
        lat = chk.number(d, "lat_deg", "start", lo=-90.0, hi=90.0, unit="degrees north")
        lon = chk.number(d, "lon_deg", "start", lo=-180.0, hi=180.0, unit="degrees east")
        x, y = frame.to_local_xy(lat, lon)
    else:
        x = chk.number(d, "x_m", "start", lo=-1e5, hi=1e5, unit="m east of home", default=0.0)
        y = chk.number(d, "y_m", "start", lo=-1e5, hi=1e5, unit="m north of home", default=0.0)
    hdg = chk.number(d, "heading_deg", "start", lo=0.0, hi=360.0, hi_open=True,
                     unit="degrees, compass", default=home.heading_deg)
    speed = chk.number(d, "speed_mps", "start", lo=0.0, hi=20.0, unit="m/s", default=0.0)
    return Start(x_m=x, y_m=y, heading_rad=math.radians(hdg), speed_mps=speed)


def _obstacles(chk: _Checker, raw: Any, frame: LocalFrame) -> tuple[Obstacle, ...]:
    if raw is None:
        return ()
    if not isinstance(raw, list):
        raise chk.fail("obstacles", f"expected a list, got {raw!r}",
                       "write each obstacle as a '- name: ..' list item")
    out: list[Obstacle] = []
    names: set[str] = set()
    keys = {"name": "", "circle": "", "polygon": "", "circle_ll": "", "polygon_ll": ""}
    for i, item in enumerate(raw):
        path = f"obstacles[{i}]"
        d = chk.mapping(item, path, keys)
        name = chk.string(d, "name", path, max_len=64)
        if name in names:
            raise chk.fail(f"{path}.name", f"duplicate obstacle name {name!r}",
                           "give every obstacle its own name")
        names.add(name)
        kind = _exactly_one(chk, d, path, ("circle", "polygon", "circle_ll", "polygon_ll"))
        kp = f"{path}.{kind}"
        if kind in ("circle", "circle_ll"):
            if kind == "circle":
                c = chk.mapping(d[kind], kp, {"x_m": "", "y_m": "", "radius_m": ""})
                cx = chk.number(c, "x_m", kp, lo=-1e5, hi=1e5, unit="m east of home")
                cy = chk.number(c, "y_m", kp, lo=-1e5, hi=1e5, unit="m north of home")
            else:
                c = chk.mapping(d[kind], kp, {"lat_deg": "", "lon_deg": "", "radius_m": ""})
                lat = chk.number(c, "lat_deg", kp, lo=-90.0, hi=90.0, unit="degrees north")
                lon = chk.number(c, "lon_deg", kp, lo=-180.0, hi=180.0, unit="degrees east")
                cx, cy = frame.to_local_xy(lat, lon)
            r = chk.number(c, "radius_m", kp, lo=0.0, lo_open=True, hi=1e4, unit="m")
            poly = Point(cx, cy).buffer(r, quad_segs=CIRCLE_QUAD_SEGMENTS)
        else:
            pts = chk.points(d[kind], kp, min_points=3, lat_lon=kind == "polygon_ll")
            if kind == "polygon_ll":
                pts = [frame.to_local_xy(la, lo) for la, lo in pts]
            poly = Polygon(pts)
            if not poly.is_valid or poly.area <= 0.0:
                raise chk.fail(kp, f"is not a valid polygon ({explain_validity(poly)})",
                               "list the vertices in order around the outline, without "
                               "self-crossings or repeated points")
        out.append(Obstacle(name=name, polygon=poly))
    return tuple(out)


def _unique(chk: _Checker, obstacles: tuple[Obstacle, ...]) -> tuple[Obstacle, ...]:
    seen: set[str] = set()
    for o in obstacles:
        if o.name in seen:
            raise chk.fail("chart.file", f"obstacle name {o.name!r} is both in 'obstacles:' "
                           "and in the chart", "rename one of them")
        seen.add(o.name)
    return obstacles


_VESSEL_KEYS = {
    "mmsi": "", "name": "", "callsign": "", "length_m": "", "beam_m": "", "start_time_s": "",
    "speed_mps": "", "route": "", "route_ll": "", "loop": "", "start_xy_m": "", "start_ll": "",
    "course_deg": "", "nav_status": "", "ship_type": "", "turn_rate_max_degps": "",
}


def _traffic(chk: _Checker, raw: Any, frame: LocalFrame) -> tuple[VesselSpec, ...]:
    if raw is None:
        return ()
    if not isinstance(raw, list):
        raise chk.fail("traffic", f"expected a list, got {raw!r}",
                       "write each vessel as a '- mmsi: ..' list item")
    out: list[VesselSpec] = []
    seen: set[int] = set()
    for i, item in enumerate(raw):
        path = f"traffic[{i}]"
        d = chk.mapping(item, path, _VESSEL_KEYS)
        mmsi = chk.integer(d, "mmsi", path, lo=1, hi=999_999_999, what="a 9-digit MMSI")
        if mmsi in seen:
            raise chk.fail(f"{path}.mmsi", f"duplicate MMSI {mmsi}", "give each vessel its own")
        seen.add(mmsi)
        kind = _exactly_one(chk, d, path, ("route", "route_ll", "start_xy_m", "start_ll"))
        route = None
        start_xy = (0.0, 0.0)
        course = 0.0
        if kind in ("route", "route_ll"):
            pts = chk.points(d[kind], f"{path}.{kind}", min_points=2,
                             lat_lon=kind == "route_ll")
            if kind == "route_ll":
                pts = [frame.to_local_xy(la, lo) for la, lo in pts]
            route = tuple(pts)
            if "course_deg" in d:
                raise chk.fail(f"{path}.course_deg", "a route vessel steers by its waypoints",
                               "remove course_deg, or replace the route by start_xy_m")
        else:
            if kind == "start_xy_m":
                start_xy = chk.pair(d[kind], f"{path}.{kind}", lat_lon=False)
            else:
                la, lo = chk.pair(d[kind], f"{path}.{kind}", lat_lon=True)
                start_xy = frame.to_local_xy(la, lo)
            course = math.radians(chk.number(d, "course_deg", path, lo=0.0, hi=360.0,
                                             hi_open=True, unit="degrees, compass"))
            if "loop" in d:
                raise chk.fail(f"{path}.loop", "only a route can loop",
                               "remove loop, or give a route")
        nav = d.get("nav_status")
        out.append(VesselSpec(
            mmsi=mmsi,
            name=chk.string(d, "name", path, max_len=20),
            callsign=chk.string(d, "callsign", path, max_len=7, default="") if "callsign" in d
            else "",
            length_m=chk.number(d, "length_m", path, lo=0.0, lo_open=True, hi=500.0, unit="m"),
            beam_m=chk.number(d, "beam_m", path, lo=0.0, lo_open=True, hi=80.0, unit="m"),
            speed_mps=chk.number(d, "speed_mps", path, lo=0.0, hi=30.0, unit="m/s"),
            start_time_s=chk.number(d, "start_time_s", path, lo=0.0, hi=1e6, unit="s",
                                    default=0.0),
            route_xy_m=route,
            loop=chk.boolean(d, "loop", path, default=False),
            start_xy_m=start_xy,
            course_rad=course,
            nav_status=None if nav is None else chk.integer(d, "nav_status", path, lo=0, hi=15,
                                                            what="an AIS status code 0-15"),
            ship_type=chk.integer(d, "ship_type", path, lo=0, hi=255, default=0,
                                  what="an AIS ship type 0-255"),
            turn_rate_max_radps=math.radians(chk.number(
                d, "turn_rate_max_degps", path, lo=0.0, lo_open=True, hi=60.0,
                unit="degrees/s", default=5.0)),
        ))
    return tuple(out)


def _environment(chk: _Checker, raw: Any) -> EnvironmentParams:
    p = "environment"
    d = chk.mapping(raw, p, {
        "current_east_mps": "", "current_north_mps": "", "current_variation_mps": "",
        "current_variation_period_s": "", "wind": "", "gps_noise_std_m": "",
        "gps_walk_std_mps": "", "gps_walk_max_m": "", "gps_vel_noise_std_mps": "",
        "compass_noise_std_deg": "", "seed": ""})
    wind = chk.mapping(d.get("wind"), f"{p}.wind", {"speed_mps": "", "from_deg": ""})
    dflt = EnvironmentParams()
    env = EnvironmentParams(
        current_east_mps=chk.number(d, "current_east_mps", p, lo=-5.0, hi=5.0, unit="m/s",
                                    default=0.0),
        current_north_mps=chk.number(d, "current_north_mps", p, lo=-5.0, hi=5.0, unit="m/s",
                                     default=0.0),
        current_variation_mps=chk.number(d, "current_variation_mps", p, lo=0.0, hi=5.0,
                                         unit="m/s", default=0.0),
        current_variation_period_s=chk.number(d, "current_variation_period_s", p, lo=1.0,
                                              hi=1e6, unit="s",
                                              default=dflt.current_variation_period_s),
        wind_speed_mps=chk.number(wind, "speed_mps", f"{p}.wind", lo=0.0, hi=60.0, unit="m/s",
                                  default=0.0),
        wind_from_deg=chk.number(wind, "from_deg", f"{p}.wind", lo=0.0, hi=360.0, hi_open=True,
                                 unit="degrees, compass, direction the wind blows from",
                                 default=0.0),
        gps_pos_noise_std_m=chk.number(d, "gps_noise_std_m", p, lo=0.0, hi=50.0, unit="m",
                                       default=dflt.gps_pos_noise_std_m),
        gps_pos_walk_std_mps=chk.number(d, "gps_walk_std_mps", p, lo=0.0, hi=5.0,
                                        unit="m/sqrt(s)", default=dflt.gps_pos_walk_std_mps),
        gps_pos_walk_max_m=chk.number(d, "gps_walk_max_m", p, lo=0.0, hi=100.0, unit="m",
                                      default=dflt.gps_pos_walk_max_m),
        gps_vel_noise_std_mps=chk.number(d, "gps_vel_noise_std_mps", p, lo=0.0, hi=5.0,
                                         unit="m/s", default=dflt.gps_vel_noise_std_mps),
        compass_noise_std_deg=chk.number(d, "compass_noise_std_deg", p, lo=0.0, hi=30.0,
                                         unit="degrees", default=dflt.compass_noise_std_deg),
        seed=chk.integer(d, "seed", p, lo=0, hi=2**63 - 1, default=0, what="a seed >= 0"),
    )
    return env


def _sensors(chk: _Checker, raw: Any) -> SensorParams:
    p = "sensors"
    d = chk.mapping(raw, p, {"gps_lock_time_s": "", "gps_rate_hz": ""})
    dflt = SensorParams()
    return SensorParams(
        gps_lock_time_s=chk.number(d, "gps_lock_time_s", p, lo=0.0, hi=3600.0, unit="s",
                                   default=dflt.gps_lock_time_s),
        gps_rate_hz=chk.number(d, "gps_rate_hz", p, lo=0.0, lo_open=True, hi=50.0, unit="Hz",
                               default=dflt.gps_rate_hz),
    )


# YAML key -> (BoatParams field, lo, hi, unit, to_si)
_BOAT_KEYS: dict[str, tuple[str, float, float, str, float]] = {
    "top_speed_mps": ("top_speed_mps", 0.1, 20.0, "m/s", 1.0),
    "max_accel_mps2": ("max_accel_mps2", 0.01, 5.0, "m/s^2", 1.0),
    "linear_drag_fraction": ("linear_drag_fraction", 0.0, 1.0, "fraction", 1.0),
    "reverse_thrust_ratio": ("reverse_thrust_ratio", 0.0, 1.0, "fraction", 1.0),
    "max_turn_rate_degps": ("max_turn_rate_radps", 1.0, 180.0, "degrees/s", math.pi / 180.0),
    "yaw_time_constant_s": ("yaw_time_constant_s", 0.05, 20.0, "s", 1.0),
    "steer_full_speed_mps": ("steer_full_speed_mps", 0.05, 20.0, "m/s", 1.0),
    "sway_drift_coeff_s": ("sway_drift_coeff_s", 0.0, 2.0, "s", 1.0),
    "sway_time_constant_s": ("sway_time_constant_s", 0.05, 20.0, "s", 1.0),
    "wind_drift_coeff": ("wind_drift_coeff", 0.0, 0.2, "fraction of wind speed", 1.0),
    "length_m": ("length_m", 0.2, 50.0, "m", 1.0),
    "beam_m": ("beam_m", 0.1, 20.0, "m", 1.0),
}


def _boat(chk: _Checker, raw: Any) -> BoatParams:
    d = chk.mapping(raw, "boat", dict.fromkeys(_BOAT_KEYS, ""))
    kwargs = {}
    for key, (fld, lo, hi, unit, to_si) in _BOAT_KEYS.items():
        if key in d:
            kwargs[fld] = chk.number(d, key, "boat", lo=lo, hi=hi, unit=unit) * to_si
    return BoatParams(**kwargs)


def _params(chk: _Checker, raw: Any) -> Mapping[str, float]:
    if raw is None:
        return MappingProxyType({})
    if not isinstance(raw, dict):
        raise chk.fail("params", f"expected a mapping NAME: value, got {raw!r}",
                       "write e.g. 'params: {WP_SPEED: 2.0}'")
    out: dict[str, float] = {}
    for key in raw:
        if not isinstance(key, str) or not _PARAM_NAME.match(key):
            raise chk.fail(f"params.{key}", f"{key!r} is not a parameter name",
                           "use the autopilot's upper-case name of at most 16 characters, "
                           "e.g. WP_SPEED")
        out[key] = chk.number(raw, key, "params", lo=-1e7, hi=1e7, unit="parameter units")
    return MappingProxyType(out)


def _truth(chk: _Checker, raw: Any) -> TruthConfig:
    d = chk.mapping(raw, "truth", {"rate_hz": "", "near_miss_m": "", "check_rate_hz": ""})
    dflt = TruthConfig()
    near = chk.number(d, "near_miss_m", "truth", lo=0.0, hi=1000.0, unit="m",
                      default=dflt.near_miss_m)
    return TruthConfig(
        rate_hz=chk.number(d, "rate_hz", "truth", lo=0.0, lo_open=True, hi=100.0, unit="Hz",
                           default=dflt.rate_hz),
        near_miss_m=near,
        check_rate_hz=chk.number(d, "check_rate_hz", "truth", lo=0.0, lo_open=True, hi=100.0,
                                 unit="Hz", default=dflt.check_rate_hz),
        exact_within_m=max(dflt.exact_within_m, near + dflt.hysteresis_m + 10.0),
    )


# --------------------------------------------------------------------------------------------
# Entry points
# --------------------------------------------------------------------------------------------

def _nmea_out(chk: _Checker, raw: Any) -> str | None:
    if raw is None:
        return None
    from sitl_boat.link import EndpointError, parse_endpoint

    try:
        ep = parse_endpoint(str(raw)) if isinstance(raw, str) else None
    except EndpointError as exc:
        raise chk.fail("nmea_out", str(exc), "write e.g. 'nmea_out: udp:127.0.0.1:10110'") \
            from None
    if ep is None or ep.kind != "udp":
        raise chk.fail("nmea_out", f"expected udp:HOST:PORT, got {raw!r}",
                       "write e.g. 'nmea_out: udp:127.0.0.1:10110'")
    return str(raw)


def scenario_from_dict(data: Any, source: str = "<dict>",
                       lines: Mapping[str, int] | None = None) -> Scenario:
    """Validate already-parsed scenario data (what the YAML file holds)."""
    chk = _Checker(source, lines or {})
    d = chk.mapping(data, "", _TOP_KEYS)
    home = _home(chk, d.get("home"))
    frame = _frame_for(home.lat_deg, home.lon_deg, home.alt_m)
    env = _environment(chk, d.get("environment"))
    try:
        boat = _boat(chk, d.get("boat"))
    except ValueError as exc:
        if isinstance(exc, ScenarioError):
            raise
        raise chk.fail("boat", str(exc), "adjust the boat parameters") from None
    return Scenario(
        name=chk.string(d, "name", "", max_len=100, default=Path(source).stem),
        home=home,
        start=_start(chk, d.get("start"), home, frame),
        obstacles=_unique(chk, _obstacles(chk, d.get("obstacles"), frame)
                          + _chart(chk, d.get("chart"), frame, source)),
        traffic=_traffic(chk, d.get("traffic"), frame),
        environment=env,
        sensors=_sensors(chk, d.get("sensors")),
        boat=boat,
        params=_params(chk, d.get("params")),
        truth=_truth(chk, d.get("truth")),
        nmea_out=_nmea_out(chk, d.get("nmea_out")),
        source=source,
    )


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario YAML file."""
    p = Path(path)
    source = str(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise ScenarioError(f"{source}: cannot read the scenario file ({exc.strerror}). "
                            f"Fix: check the path.") from None
    data, lines = _load_yaml(text, source)
    return scenario_from_dict(data, source, lines)

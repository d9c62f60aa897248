"""The scenario's things in the water: static obstacles (circles and polygons, in local metres
or lat/lon, plus those of a GeoJSON chart) and the AIS traffic vessels with their routes.

Kept apart from sitl_boat.scenario because these are the sections that place shapes and
tracks in the local frame; everything handed on is in local ENU metres and radians.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from shapely.geometry import Point, Polygon
from shapely.validation import explain_validity

from sitl_boat.chart import ChartFileError, read_chart
from sitl_boat.geodesy import LocalFrame
from sitl_boat.scenario_check import Checker, exactly_one
from sitl_boat.traffic import VesselSpec
from sitl_boat.truth import Obstacle

CIRCLE_QUAD_SEGMENTS = 16  # a circle becomes a 64-gon (inscribed; radius error 0.12 %)


def read_chart_obstacles(chk: Checker, raw: Any, frame: LocalFrame, source: str
                         ) -> tuple[Obstacle, ...]:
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


def read_obstacles(chk: Checker, raw: Any, frame: LocalFrame) -> tuple[Obstacle, ...]:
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
        kind = exactly_one(chk, d, path, ("circle", "polygon", "circle_ll", "polygon_ll"))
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


def unique_names(chk: Checker, obstacles: tuple[Obstacle, ...]) -> tuple[Obstacle, ...]:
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


def read_traffic(chk: Checker, raw: Any, frame: LocalFrame) -> tuple[VesselSpec, ...]:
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
        kind = exactly_one(chk, d, path, ("route", "route_ll", "start_xy_m", "start_ll"))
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

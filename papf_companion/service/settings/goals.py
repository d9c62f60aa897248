"""Where the boat goes: the `goals` section and the local frame's `origin`.

A file without a `goals` section is an error, not an empty list: a half-written file must not
pass as "no waypoints".
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from papf_companion.config.errors import ConfigError
from papf_companion.config.yamlio import Section

GOAL_SOURCES = ("config", "mission")


LIMIT_M = 1e6


@dataclass(frozen=True)
class Waypoint:
    """A goal in the file: lat/lon, or local metres about the origin."""

    acceptance_radius_m: float
    lat_deg: float | None = None
    lon_deg: float | None = None
    x_m: float | None = None
    y_m: float | None = None

    @property
    def is_local(self) -> bool:
        return self.x_m is not None


@dataclass(frozen=True)
class GoalsConfig:
    source: str = "config"
    acceptance_radius_m: float = 5.0
    waypoints: tuple[Waypoint, ...] = ()


def parse_waypoint(path: str, item: Any, file: str, lines: Mapping[str, int],
              default_radius_m: float) -> Waypoint:
    sec = Section(item, path, file, lines)
    radius = sec.number("acceptance_radius_m", default_radius_m, min_value=0.0,
                        min_exclusive=True, max_value=1e4)
    has_ll = sec.has("lat_deg") or sec.has("lon_deg")
    has_xy = sec.has("x_m") or sec.has("y_m")
    if has_ll == has_xy:
        sec.fail("", "needs either lat_deg + lon_deg or x_m + y_m",
                 "give a waypoint in WGS84 degrees or in local metres, not both")
    if has_ll:
        wp = Waypoint(radius,
                      lat_deg=sec.number("lat_deg", min_value=-90.0, max_value=90.0),
                      lon_deg=sec.number("lon_deg", min_value=-180.0, max_value=180.0))
    else:
        wp = Waypoint(radius,
                      x_m=sec.number("x_m", min_value=-LIMIT_M, max_value=LIMIT_M),
                      y_m=sec.number("y_m", min_value=-LIMIT_M, max_value=LIMIT_M))
    sec.done()
    return wp


def parse_goals(sec: Section | None, file: str, lines: Mapping[str, int]) -> GoalsConfig:
    if sec is None:  # a half-truncated file passed as "0 waypoints": say what is missing
        raise ConfigError(file, "goals", "no goal source: the file has no `goals` section",
                          "add `goals: {waypoints: [...]}` or `goals: {source: mission}`")
    source = sec.text("source", "config", GOAL_SOURCES)
    radius = sec.number("acceptance_radius_m", 5.0, min_value=0.0, min_exclusive=True,
                        max_value=1e4)
    items = sec.items("waypoints", required=source == "config")
    if source == "config" and not items:
        sec.fail("waypoints", "is empty", "add at least one waypoint, or use `source: mission`")
    if source == "mission" and items:
        sec.fail("waypoints", "is given with `source: mission`",
                 "remove the waypoints or use `source: config`")
    wps = tuple(parse_waypoint(p, it, file, lines, radius) for p, it in items)
    sec.done()
    return GoalsConfig(source, radius, wps)


def parse_origin(sec: Section | None) -> tuple[float, float] | None:
    if sec is None:
        return None
    out = (sec.number("lat_deg", min_value=-89.0, max_value=89.0),
           sec.number("lon_deg", min_value=-180.0, max_value=180.0))
    sec.done()
    return out


def waypoint_local(wp: Waypoint, frame: Any) -> tuple[float, float]:
    """A waypoint in local ENU metres."""
    if wp.is_local:
        return float(wp.x_m), float(wp.y_m)  # type: ignore[arg-type]
    return frame.to_local(wp.lat_deg, wp.lon_deg)

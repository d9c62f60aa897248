"""Planner scenario files (config/scenarios/*.yaml): start, goal(s), obstacles, parameters.

Angles are degrees in the file and radians inside; every other unit is in the key's name.
See docs/reproduction.md for the key list.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import Any

import shapely
from shapely.geometry import Polygon

from papf_companion.config.errors import ConfigError
from papf_companion.config.yamlio import Section, load_yaml
from papf_companion.planning import Goal, ObstacleSet, OwnShip, PlannerParams, Variant
from papf_companion.planning.obstacles import circle_polygon

LIMIT_M = 1e6  # coordinates beyond 1000 km of the origin are a units mistake

# YAML key -> (PlannerParams field, factor to SI); degrees keys are converted to radians.
_PARAM_KEYS: dict[str, tuple[str, float]] = {
    f.name: (f.name, 1.0)
    for f in fields(PlannerParams)
    if not f.name.endswith("_rad") and not f.name.endswith("_radps") and f.name != "dt_s"
}
_PARAM_KEYS |= {
    "turn_rate_max_degps": ("turn_rate_max_radps", math.pi / 180.0),
    "va_theta1_deg": ("va_theta1_rad", math.pi / 180.0),
    "va_theta2_deg": ("va_theta2_rad", math.pi / 180.0),
}
_BOOL_KEYS = {"angle_limit", "velocity_adjustment", "predictive"}


@dataclass(frozen=True)
class PlannerScenario:
    name: str
    description: str
    start: OwnShip
    goals: tuple[Goal, ...]
    obstacles: ObstacleSet
    params: PlannerParams
    max_steps: int
    source: str = ""


def _polygon(sec: Section, key: str) -> Polygon:
    pts = sec.raw(key)
    path = sec.key_path(key)
    if not isinstance(pts, list) or len(pts) < 3:
        sec.fail(key, "must be a list of at least 3 [x_m, y_m] points")
    coords = []
    for i, p in enumerate(pts):
        if (
            not isinstance(p, list)
            or len(p) != 2
            or not all(isinstance(v, int | float) and not isinstance(v, bool) for v in p)
            or not all(math.isfinite(v) and abs(v) <= LIMIT_M for v in p)
        ):
            raise ConfigError(
                sec.file,
                f"{path}[{i}]",
                f"bad point {p!r}",
                f"give [x_m, y_m] with finite numbers within {LIMIT_M:g} m",
                sec.lines.get(f"{path}[{i}]"),
            )
        coords.append((float(p[0]), float(p[1])))
    poly = Polygon(coords)
    if not poly.is_valid or poly.area <= 0.0:
        sec.fail(
            key,
            f"is not a valid polygon ({shapely.is_valid_reason(poly)})",
            "list the vertices in order around the outline without self-crossing",
        )
    return poly


def _obstacle(path: str, item: Any, file: str, lines: dict[str, int]) -> tuple[str, Polygon]:
    sec = Section(item, path, file, lines)
    name = sec.text("name", default=path)
    shapes = [k for k in ("circle", "polygon", "crescent") if sec.has(k)]
    if len(shapes) != 1:
        sec.fail(
            "", "needs exactly one of circle, polygon, crescent", "give one shape per obstacle"
        )
    kind = shapes[0]
    if kind == "polygon":
        poly = _polygon(sec, "polygon")
    else:
        shp = sec.section(kind)
        assert shp is not None
        x = shp.number("x_m", min_value=-LIMIT_M, max_value=LIMIT_M)
        y = shp.number("y_m", min_value=-LIMIT_M, max_value=LIMIT_M)
        if kind == "circle":
            poly = circle_polygon(
                x, y, shp.number("radius_m", min_value=0.0, min_exclusive=True, max_value=LIMIT_M)
            )
        else:
            # A crescent: the outer disc minus a disc shifted toward the opening.
            r_out = shp.number(
                "outer_radius_m", min_value=0.0, min_exclusive=True, max_value=LIMIT_M
            )
            r_in = shp.number("inner_radius_m", min_value=0.0, min_exclusive=True, max_value=r_out)
            offset = shp.number(
                "inner_offset_m", min_value=0.0, min_exclusive=True, max_value=2 * r_out
            )
            opening = math.radians(shp.number("opening_deg", 180.0, min_value=-360, max_value=360))
            inner = circle_polygon(
                x + offset * math.cos(opening), y + offset * math.sin(opening), r_in
            )
            shape = circle_polygon(x, y, r_out).difference(inner)
            if not isinstance(shape, Polygon) or shape.is_empty:
                shp.fail(
                    "",
                    "these radii and offset do not leave one crescent",
                    "make inner_radius_m + inner_offset_m > outer_radius_m and "
                    "inner_offset_m < outer_radius_m + inner_radius_m",
                )
            poly = shape
        shp.done()
    sec.done()
    return name, poly


def _goal(path: str, item: Any, file: str, lines: dict[str, int]) -> Goal:
    sec = Section(item, path, file, lines)
    goal = Goal(
        sec.number("x_m", min_value=-LIMIT_M, max_value=LIMIT_M),
        sec.number("y_m", min_value=-LIMIT_M, max_value=LIMIT_M),
        sec.number("acceptance_radius_m", 5.0, min_value=0.0, min_exclusive=True, max_value=1e4),
    )
    sec.done()
    return goal


def _params(sec: Section | None, dt_s: float, variant: Variant | None) -> PlannerParams:
    values: dict[str, Any] = {"dt_s": dt_s}
    if sec is not None:
        for key in list(sec.data):
            if key in _BOOL_KEYS:
                values[key] = sec.boolean(key)
            elif key in _PARAM_KEYS:
                target, factor = _PARAM_KEYS[key]
                values[target] = sec.number(key, min_value=0.0) * factor
        sec.done()
    try:
        params = PlannerParams(**values)
    except ValueError as exc:
        path = sec.path if sec is not None else "planner"
        raise ConfigError(
            sec.file if sec else "", path, str(exc), "see docs/reproduction.md"
        ) from exc
    return params.with_variant(variant) if variant is not None else params


def load_planner_scenario(path: str | Path) -> PlannerScenario:
    """Read and validate a planner scenario; every problem is a ConfigError naming the key."""
    file = str(path)
    data, lines = load_yaml(path)
    top = Section(data, "", file, lines)
    name = top.text("name", default=Path(path).stem)
    description = top.text("description", default="")
    variant_text = top.text("variant", default="", choices=["", *[v.value for v in Variant]])
    dt_s = top.number("dt_s", 0.2, min_value=0.0, min_exclusive=True, max_value=10.0)
    max_steps = top.integer("max_steps", 5000, min_value=1, max_value=10_000_000)
    start_sec = top.section("start")
    assert start_sec is not None
    start = OwnShip(
        start_sec.number("x_m", min_value=-LIMIT_M, max_value=LIMIT_M),
        start_sec.number("y_m", min_value=-LIMIT_M, max_value=LIMIT_M),
        math.radians(start_sec.number("heading_deg", 0.0, min_value=-360, max_value=360)),
        start_sec.number("speed_mps", 0.0, min_value=0.0, max_value=50.0),
    )
    start_sec.done()
    if top.has("goal") == top.has("goals"):
        top.fail("goal", "give exactly one of `goal:` (a mapping) or `goals:` (a list)")
    if top.has("goal"):
        goals: tuple[Goal, ...] = (_goal(top.key_path("goal"), top.raw("goal"), file, lines),)
    else:
        goals = tuple(_goal(p, item, file, lines) for p, item in top.items("goals"))
        if not goals:
            top.fail("goals", "is empty", "list at least one goal")
    obstacle_items = [_obstacle(p, item, file, lines) for p, item in top.items("obstacles", False)]
    params = _params(
        top.section("planner", required=False),
        dt_s,
        Variant(variant_text) if variant_text else None,
    )
    top.done()
    names = [n for n, _ in obstacle_items]
    if len(set(names)) != len(names):
        top.fail("obstacles", "obstacle names must be unique", "rename the duplicates")
    obstacles = ObstacleSet([p for _, p in obstacle_items], names)
    return PlannerScenario(name, description, start, goals, obstacles, params, max_steps, file)


def with_variant(scenario: PlannerScenario, variant: Variant | str) -> PlannerScenario:
    return replace(scenario, params=scenario.params.with_variant(variant))

"""Planner scenario files (config/scenarios/*.yaml): start, goal(s), obstacles, parameters.

Angles are degrees in the file and radians inside; every other unit is in the key's name.
See docs/reproduction.md for the key list.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import shapely
from shapely.geometry import Polygon

from papf_companion.config.errors import ConfigError
from papf_companion.config.yamlio import Section, load_yaml
from papf_companion.planning import Goal, ObstacleSet, OwnShip, PlannerParams, Variant
from papf_companion.planning.obstacles import circle_polygon
from papf_companion.planning.params import MAX_REP_GOAL_EXPONENT

LIMIT_M = 1e6  # coordinates beyond 1000 km of the origin are a units mistake

DEG = math.pi / 180.0

# The `planner:` section, key by key: YAML key -> (PlannerParams field, factor to SI, allowed
# range, lower bound exclusive). Degrees in the file, radians inside.
PLANNER_KEYS: dict[str, tuple[str, float, float, float, bool]] = {
    "k_att": ("k_att", 1.0, 0.0, 1e6, True),
    "d_goal_parabolic_m": ("d_goal_parabolic_m", 1.0, 0.0, 1e5, True),
    "k_rep": ("k_rep", 1.0, 0.0, 1e9, False),
    "d_rep_m": ("d_rep_m", 1.0, 0.0, 1e4, True),
    "rep_goal_exponent": ("rep_goal_exponent", 1.0, 0.0, MAX_REP_GOAL_EXPONENT, False),
    "k_prd": ("k_prd", 1.0, 0.0, 1e9, False),
    "d_prd_m": ("d_prd_m", 1.0, 0.0, 1e5, True),
    "turn_rate_max_degps": ("turn_rate_max_radps", DEG, 0.0, 360.0, True),
    "va_theta1_deg": ("va_theta1_rad", DEG, 0.0, 180.0, False),
    "va_theta2_deg": ("va_theta2_rad", DEG, 0.0, 180.0, False),
    "cruise_speed_mps": ("cruise_speed_mps", 1.0, 0.0, 100.0, True),
    "max_speed_mps": ("max_speed_mps", 1.0, 0.0, 100.0, True),
    "min_speed_mps": ("min_speed_mps", 1.0, 0.0, 100.0, True),
    "accel_mps2": ("accel_mps2", 1.0, 0.0, 50.0, True),
    "decel_mps2": ("decel_mps2", 1.0, 0.0, 50.0, True),
    "goal_clearance_m": ("goal_clearance_m", 1.0, 0.0, 1e4, False),
    "stall_window_s": ("stall_window_s", 1.0, 0.0, 1e6, True),
    "stall_progress_m": ("stall_progress_m", 1.0, 0.0, 1e4, True),
    "force_epsilon": ("force_epsilon", 1.0, 0.0, 1.0, True),
}
SWITCH_KEYS = ("angle_limit", "velocity_adjustment", "predictive")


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
            if not isinstance(shape, Polygon) or shape.is_empty or shape.interiors:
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


def planner_params(sec: Section | None, dt_s: float, variant: Variant | None) -> PlannerParams:
    """The `planner:` section (PLANNER_KEYS and the switches) as PlannerParams."""
    values: dict[str, Any] = {"dt_s": dt_s}
    if sec is None:
        params = PlannerParams(**values)
        return params.with_variant(variant) if variant is not None else params
    switches = [k for k in SWITCH_KEYS if sec.has(k)]
    if variant is not None and switches:
        sec.fail(
            switches[0],
            f"contradicts `variant: {variant.value}`",
            "give either the variant or the three switches, not both",
        )
    for key in switches:
        values[key] = sec.boolean(key)
    defaults = PlannerParams()
    for key, (target, factor, low, high, exclusive) in PLANNER_KEYS.items():
        default = getattr(defaults, target) / factor
        values[target] = (
            sec.number(key, default, min_value=low, max_value=high, min_exclusive=exclusive)
            * factor
        )
    sec.done(known=SWITCH_KEYS)
    theta1, theta2 = values["va_theta1_rad"], values["va_theta2_rad"]
    if theta1 > theta2:
        sec.fail(
            "va_theta1_deg",
            f"{theta1 / DEG:g} is above va_theta2_deg {theta2 / DEG:g}",
            "the accelerate band must lie inside the cornering band",
        )
    v_min, v_c, v_max = values["min_speed_mps"], values["cruise_speed_mps"], values["max_speed_mps"]
    if not v_min <= v_c <= v_max:
        sec.fail(
            "cruise_speed_mps",
            f"needs min_speed_mps <= cruise_speed_mps <= max_speed_mps, "
            f"got {v_min:g}, {v_c:g}, {v_max:g}",
            "reorder the three speeds",
        )
    params = PlannerParams(**values)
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
    params = planner_params(
        top.section("planner", required=False),
        dt_s,
        Variant(variant_text) if variant_text else None,
    )
    top.done(known=("goal", "goals"))
    names = [n for n, _ in obstacle_items]
    if len(set(names)) != len(names):
        top.fail("obstacles", "obstacle names must be unique", "rename the duplicates")
    obstacles = ObstacleSet([p for _, p in obstacle_items], names)
    return PlannerScenario(name, description, start, goals, obstacles, params, max_steps, file)

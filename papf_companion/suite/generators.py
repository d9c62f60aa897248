"""Scenario generators: encounters built on collision courses, and seeded random fields.

Both place each target vessel from a wanted closest point of approach: the own ship's nominal
track is a straight line from its start at its cruise speed, beginning ``under_way_s`` after
the simulation starts (boot, takeover and acceleration; measured, stated in the suite file), and
each vessel starts moving at that moment from the point that puts it ``cpa_m`` from the own
ship's centre ``tcpa_s`` later, the minimum of their relative motion. With ``cpa_m: 0`` the two
meet centre on centre: a collision if nobody acts.
"""

from __future__ import annotations

import math
import random
from collections.abc import Mapping
from typing import Any

from shapely.geometry import LineString, Point

from papf_companion.suite.spec import Fields, RunSpec

OWN_KEYS = ("start_xy_m", "course_deg", "speed_mps", "under_way_s")
TARGET_KEYS = ("name", "course_deg", "speed_mps", "cpa_m", "tcpa_s", "length_m", "beam_m")
ENCOUNTER_KEYS = ("own", "tcpa_s", "goal_beyond_m", "acceptance_radius_m", "vessel",
                  "mmsi_base", "cases")
CASE_KEYS = ("name", "situation", "targets", "scenario")
RANDOM_KEYS = ("prefix", "runs", "seed", "own", "goal_range_m", "acceptance_radius_m",
               "vessels", "islands", "mmsi_base", "situation")
RANDOM_VESSEL_KEYS = ("count", "speed_mps", "cpa_m", "tcpa_s", "length_m", "min_start_range_m")
ISLAND_KEYS = ("count", "radius_m", "clear_of_ends_m", "lateral_m")


def expand_generator(f: Fields, raw: Any, path: str) -> list[RunSpec]:
    if not isinstance(raw, dict) or len(raw) != 1:
        raise f.fail(path, f"expected one generator, got {raw!r}",
                     "write `- encounters: {..}` or `- random_traffic: {..}`")
    (kind, body), = raw.items()
    if kind == "encounters":
        return encounters(f, body, f"{path}.encounters")
    if kind == "random_traffic":
        return random_traffic(f, body, f"{path}.random_traffic")
    raise f.fail(f"{path}.{kind}", "unknown generator", "use encounters or random_traffic")


def _unit(course_deg: float) -> tuple[float, float]:
    c = math.radians(course_deg)
    return math.sin(c), math.cos(c)


def place_vessel(own_start: tuple[float, float], own_course_deg: float, own_speed_mps: float,
                 course_deg: float, speed_mps: float, tcpa_s: float, cpa_m: float,
                 side: float = 1.0) -> tuple[float, float]:
    """Where a vessel must start so its relative motion passes `cpa_m` from us at `tcpa_s`.

    `side` +1 / -1 picks which side of the relative motion the CPA lies on. Raises ValueError
    when the vessel's velocity equals ours (no relative motion: no CPA to place).
    """
    ox, oy = _unit(own_course_deg)
    tx, ty = _unit(course_deg)
    vox, voy = own_speed_mps * ox, own_speed_mps * oy
    vtx, vty = speed_mps * tx, speed_mps * ty
    rvx, rvy = vtx - vox, vty - voy
    rv = math.hypot(rvx, rvy)
    if rv < 1e-6:
        raise ValueError("the vessel moves exactly as the own ship: no closest approach")
    nx, ny = -rvy / rv * side, rvx / rv * side
    meet_x = own_start[0] + vox * tcpa_s + cpa_m * nx
    meet_y = own_start[1] + voy * tcpa_s + cpa_m * ny
    return meet_x - vtx * tcpa_s, meet_y - vty * tcpa_s


def _own(f: Fields, raw: Any, path: str) -> dict[str, Any]:
    d = f.mapping(raw, path, OWN_KEYS)
    start = d.get("start_xy_m", [0.0, 0.0])
    if (not isinstance(start, list) or len(start) != 2
            or any(isinstance(v, bool) or not isinstance(v, int | float) for v in start)):
        raise f.fail(f"{path}.start_xy_m", f"expected [x_m, y_m], got {start!r}",
                     "write [x_m, y_m] in local metres")
    return {"start": (float(start[0]), float(start[1])),
            "course_deg": f.number(d, "course_deg", path, 0.0, lo=0.0, hi=360.0, unit="deg"),
            "speed_mps": f.number(d, "speed_mps", path, 2.0, lo=0.1, hi=20.0, unit="m/s"),
            "under_way_s": f.number(d, "under_way_s", path, 0.0, lo=0.0, hi=600.0, unit="s")}


def _scenario(own: Mapping[str, Any], goal: tuple[float, float], radius_m: float,
              traffic: list[dict[str, Any]], obstacles: list[dict[str, Any]],
              seed: int | None = None) -> dict[str, Any]:
    scen: dict[str, Any] = {
        "start": {"x_m": round(own["start"][0], 3), "y_m": round(own["start"][1], 3),
                  "heading_deg": own["course_deg"] % 360.0},
        "traffic": traffic,
        "task": {"goals": [{"x_m": round(goal[0], 3), "y_m": round(goal[1], 3),
                            "acceptance_radius_m": radius_m}]},
    }
    if obstacles:
        scen["obstacles"] = obstacles
    if seed is not None:
        scen["environment"] = {"seed": seed}
    return scen


def _vessel(mmsi: int, name: str, xy: tuple[float, float], course_deg: float, speed_mps: float,
            length_m: float, beam_m: float, start_time_s: float) -> dict[str, Any]:
    return {"mmsi": mmsi, "name": name[:20], "length_m": length_m, "beam_m": beam_m,
            "speed_mps": speed_mps, "start_time_s": start_time_s,
            "start_xy_m": [round(xy[0], 3), round(xy[1], 3)],
            "course_deg": round(course_deg % 360.0, 6)}


def encounters(f: Fields, raw: Any, path: str) -> list[RunSpec]:
    """Cases of one to N target vessels, each given by its course and speed (and CPA)."""
    d = f.mapping(raw, path, ENCOUNTER_KEYS)
    own = _own(f, d.get("own"), f"{path}.own")
    tcpa = f.number(d, "tcpa_s", path, 150.0, lo=1.0, hi=1e4, unit="s")
    beyond = f.number(d, "goal_beyond_m", path, 300.0, lo=0.0, hi=1e5, unit="m")
    radius = f.number(d, "acceptance_radius_m", path, 10.0, lo=0.5, hi=1000.0, unit="m")
    vdef = f.mapping(d.get("vessel"), f"{path}.vessel", ("length_m", "beam_m"))
    length = f.number(vdef, "length_m", f"{path}.vessel", 10.0, lo=0.5, hi=500.0, unit="m")
    beam = f.number(vdef, "beam_m", f"{path}.vessel", length / 3.0, lo=0.2, hi=80.0, unit="m")
    mmsi_base = f.integer(d, "mmsi_base", path, 235200000, lo=1, hi=999_999_000)
    cases = d.get("cases")
    if not isinstance(cases, list) or not cases:
        raise f.fail(f"{path}.cases", "is missing or empty",
                     "list the cases: `- {name: .., targets: [{course_deg: ..}]}`")
    ux, uy = _unit(own["course_deg"])
    meet_along = own["speed_mps"] * tcpa
    goal = (own["start"][0] + ux * (meet_along + beyond),
            own["start"][1] + uy * (meet_along + beyond))
    out = []
    for i, case in enumerate(cases):
        p = f"{path}.cases[{i}]"
        c = f.mapping(case, p, CASE_KEYS)
        name = f.text(c, "name", p, None)
        targets = c.get("targets")
        if not isinstance(targets, list) or not targets:
            raise f.fail(f"{p}.targets", "is missing or empty",
                         "give at least one target: `[{course_deg: 180}]`")
        traffic = []
        for j, t in enumerate(targets):
            tp = f"{p}.targets[{j}]"
            td = f.mapping(t, tp, TARGET_KEYS)
            course = f.number(td, "course_deg", tp, None, lo=0.0, hi=360.0, unit="deg")
            speed = f.number(td, "speed_mps", tp, own["speed_mps"], lo=0.0, hi=30.0,
                             unit="m/s")
            try:
                xy = place_vessel(own["start"], own["course_deg"], own["speed_mps"], course,
                                  speed, f.number(td, "tcpa_s", tp, tcpa, lo=1.0, hi=1e4,
                                                  unit="s"),
                                  f.number(td, "cpa_m", tp, 0.0, lo=-1e4, hi=1e4, unit="m"))
            except ValueError as exc:
                raise f.fail(tp, str(exc), "give it another course or speed") from None
            traffic.append(_vessel(
                mmsi_base + 10 * i + j + 1, f.text(td, "name", tp, f"{name} T{j + 1}"), xy,
                course, speed, f.number(td, "length_m", tp, length, lo=0.5, hi=500.0, unit="m"),
                f.number(td, "beam_m", tp, beam, lo=0.2, hi=80.0, unit="m"),
                own["under_way_s"]))
        scen = _scenario(own, goal, radius, traffic, [])
        extra = c.get("scenario") or {}
        if not isinstance(extra, dict):
            raise f.fail(f"{p}.scenario", "expected a mapping", "give sitl-boat scenario keys")
        from papf_companion.suite.spec import deep_merge

        out.append(RunSpec(name, f.text(c, "situation", p, "encounter"),
                           deep_merge(scen, extra)))
    return out


def random_traffic(f: Fields, raw: Any, path: str) -> list[RunSpec]:
    """Seeded fields of N vessels at random courses, speeds and CPAs, with random islands."""
    d = f.mapping(raw, path, RANDOM_KEYS)
    own = _own(f, d.get("own"), f"{path}.own")
    runs = f.integer(d, "runs", path, 10, lo=1, hi=100000)
    seed = f.integer(d, "seed", path, 0, lo=0, hi=2**31)
    prefix = f.text(d, "prefix", path, "random")
    goal_range = f.number(d, "goal_range_m", path, 700.0, lo=50.0, hi=1e5, unit="m")
    radius = f.number(d, "acceptance_radius_m", path, 10.0, lo=0.5, hi=1000.0, unit="m")
    mmsi_base = f.integer(d, "mmsi_base", path, 235300000, lo=1, hi=999_000_000)
    vp = f"{path}.vessels"
    v = f.mapping(d.get("vessels"), vp, RANDOM_VESSEL_KEYS)
    count = f.range_pair(v, "count", vp, (1.0, 3.0), lo=0.0, hi=20.0, unit="vessels")
    speed = f.range_pair(v, "speed_mps", vp, (0.5, 3.0), lo=0.0, hi=30.0, unit="m/s")
    cpa_r = f.range_pair(v, "cpa_m", vp, (0.0, 30.0), lo=0.0, hi=1e4, unit="m")
    tcpa_r = f.range_pair(v, "tcpa_s", vp, (80.0, 250.0), lo=1.0, hi=1e4, unit="s")
    length_r = f.range_pair(v, "length_m", vp, (6.0, 20.0), lo=0.5, hi=500.0, unit="m")
    min_range = f.number(v, "min_start_range_m", vp, 150.0, lo=0.0, hi=1e5, unit="m")
    ip = f"{path}.islands"
    isl = f.mapping(d.get("islands"), ip, ISLAND_KEYS)
    icount = f.range_pair(isl, "count", ip, (0.0, 0.0), lo=0.0, hi=20.0, unit="islands")
    iradius = f.range_pair(isl, "radius_m", ip, (15.0, 40.0), lo=1.0, hi=1e4, unit="m")
    clear_ends = f.number(isl, "clear_of_ends_m", ip, 80.0, lo=0.0, hi=1e5, unit="m")
    lateral = f.number(isl, "lateral_m", ip, 60.0, lo=0.0, hi=1e5, unit="m")
    ux, uy = _unit(own["course_deg"])
    sx, sy = own["start"]
    goal = (sx + ux * goal_range, sy + uy * goal_range)
    out = []
    for k in range(runs):
        rng = random.Random(f"{seed}:{k}")
        islands: list[tuple[float, float, float]] = []
        for _ in range(rng.randint(int(icount[0]), int(icount[1]))):
            for _attempt in range(200):
                r = rng.uniform(*iradius)
                along = rng.uniform(clear_ends + r, goal_range - clear_ends - r)
                off = rng.uniform(-lateral, lateral)
                cx, cy = sx + ux * along + uy * off, sy + uy * along - ux * off
                if all(math.hypot(cx - x, cy - y) > r + rr + 20.0 for x, y, rr in islands):
                    islands.append((cx, cy, r))
                    break
        shapes = [Point(x, y).buffer(r) for x, y, r in islands]
        traffic = []
        for j in range(rng.randint(int(count[0]), int(count[1]))):
            for _attempt in range(500):
                course = rng.uniform(0.0, 360.0)
                spd = rng.uniform(*speed)
                tc = rng.uniform(*tcpa_r)
                cp = rng.uniform(*cpa_r)
                length = rng.uniform(*length_r)
                try:
                    xy = place_vessel(own["start"], own["course_deg"], own["speed_mps"], course,
                                      spd, tc, cp, rng.choice((-1.0, 1.0)))
                except ValueError:
                    continue
                if math.hypot(xy[0] - sx, xy[1] - sy) < min_range:
                    continue
                tx, ty = _unit(course)
                track = LineString([xy, (xy[0] + tx * spd * 2 * tc, xy[1] + ty * spd * 2 * tc)])
                if any(track.distance(s) < length for s in shapes):
                    continue
                traffic.append(_vessel(mmsi_base + 100 * k + j + 1, f"{prefix} {k} T{j + 1}",
                                       xy, course, spd, round(length, 2),
                                       round(length / 3.0, 2), own["under_way_s"]))
                break
            else:
                raise f.fail(vp, f"run {k}: no vessel placement fits after 500 tries",
                             "widen the ranges or use fewer islands")
        obstacles = [{"name": f"island_{i + 1}", "circle": {"x_m": round(x, 2),
                      "y_m": round(y, 2), "radius_m": round(r, 2)}}
                     for i, (x, y, r) in enumerate(islands)]
        out.append(RunSpec(f"{prefix}-{k:03d}", f.text(d, "situation", path, "random field"),
                           _scenario(own, goal, radius, traffic, obstacles,
                                     seed=rng.randrange(2**31))))
    return out

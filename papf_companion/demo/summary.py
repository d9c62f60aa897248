"""The demo's `summary.json`: what happened, judged by the simulator's ground truth.

Collisions, distances and their times come from the truth log (own and vessel poses at the
simulator's truth rate) and the scenario's geometry, recomputed with the same hull rectangles as
`sitl_boat.truth`, so no distance relies on what the service believes. The service's event log
adds what the service did (failsafes, HOLD requests, keep-up figures) and the vehicle's tlog
what the autopilot said (its guided-timeout stops).
"""

from __future__ import annotations

import itertools
import json
import math
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from shapely.geometry import Point, Polygon
from shapely.ops import nearest_points

GUIDED_TIMEOUT_TEXT = re.compile(r"target not received last [0-9.]+secs, stopping")
"""The STATUSTEXT an ArduRover in GUIDED sends when heading/speed targets stop arriving."""
REASONS_FAILSAFES = 3
"""Failsafes named in the reasons (all of them are in failsafe_events)."""


@dataclass(frozen=True, slots=True)
class VesselHull:
    """A traffic vessel as the truth sees it: its AIS name and hull rectangle."""

    name: str
    length_m: float
    beam_m: float


@dataclass(frozen=True, slots=True)
class Geometry:
    """The shapes the truth is judged with: own hull, obstacle outlines, vessel hulls."""

    own_length_m: float
    own_beam_m: float
    obstacles: tuple[tuple[str, Polygon], ...]
    vessels: dict[int, VesselHull]
    state_rate_hz: float
    check_rate_hz: float
    exact_within_m: float

    @classmethod
    def from_scenario(cls, path: Path) -> Geometry:
        from sitl_boat.scenario import load_scenario

        scen = load_scenario(path)
        return cls(own_length_m=scen.boat.length_m, own_beam_m=scen.boat.beam_m,
                   obstacles=tuple((o.name, o.polygon) for o in scen.obstacles),
                   vessels={v.mmsi: VesselHull(v.name, v.length_m, v.beam_m)
                            for v in scen.traffic},
                   state_rate_hz=scen.truth.rate_hz, check_rate_hz=scen.truth.check_rate_hz,
                   exact_within_m=scen.truth.exact_within_m)

    def basis(self) -> str:
        """What every distance in the summary measures, in words."""
        return (f"metres between outlines: the own hull rectangle ({self.own_length_m:g} x "
                f"{self.own_beam_m:g} m at its true pose) to each obstacle's polygon outline and "
                f"to each vessel's hull rectangle (its AIS length x beam); 0 = touching. "
                f"min_clearance_m / min_vessel_distance_m are the simulator's "
                f"{self.check_rate_hz:g} Hz minima (exact at or below "
                f"{self.exact_within_m:g} m, a lower bound above); closest_approaches and the "
                f"*_t_s times are exact at the {self.state_rate_hz:g} Hz truth states; "
                f"final_goal_distance_m is hull centre to goal point")


@dataclass(frozen=True, slots=True)
class Approach:
    """The closest sampled approach to one obstacle or vessel, hull outline to outline."""

    key: str
    name: str
    t_s: float
    distance_m: float
    own_xy_m: tuple[float, float]
    other_xy_m: tuple[float, float]

    def as_dict(self) -> dict[str, Any]:
        return {"name": self.name, "t_s": round(self.t_s, 2),
                "distance_m": round(self.distance_m, 2),
                "own_xy_m": [round(v, 2) for v in self.own_xy_m],
                "other_xy_m": [round(v, 2) for v in self.other_xy_m]}


def hull(x_m: float, y_m: float, heading_deg: float, length_m: float, beam_m: float) -> Polygon:
    """A hull rectangle at a truth-log pose (compass heading in degrees)."""
    from sitl_boat.truth import hull_polygon

    return hull_polygon(x_m, y_m, math.radians(heading_deg), length_m, beam_m)


def closest_approaches(states: Sequence[dict[str, Any]], geo: Geometry) -> dict[str, Approach]:
    """For every obstacle (`obstacle:NAME`) and vessel (`vessel:MMSI`), its closest state."""
    best: dict[str, tuple[float, int, Polygon]] = {}
    for i, s in enumerate(states):
        own = s["own"]
        own_hull = hull(own["x_m"], own["y_m"], own.get("heading_deg", 0.0),
                        geo.own_length_m, geo.own_beam_m)
        for name, poly in geo.obstacles:
            _keep(best, f"obstacle:{name}", own_hull.distance(poly), i, poly)
        for v in s.get("vessels", []):
            spec = geo.vessels.get(v["mmsi"])
            other = Point(v["x_m"], v["y_m"]) if spec is None else hull(
                v["x_m"], v["y_m"], v.get("heading_deg", 0.0), spec.length_m, spec.beam_m)
            _keep(best, f"vessel:{v['mmsi']}", own_hull.distance(other), i, other)
    out: dict[str, Approach] = {}
    for key, (distance, i, other) in best.items():
        own = states[i]["own"]
        own_hull = hull(own["x_m"], own["y_m"], own.get("heading_deg", 0.0),
                        geo.own_length_m, geo.own_beam_m)
        a, b = nearest_points(own_hull, other)
        kind, ident = key.split(":", 1)
        name = ident
        if kind == "vessel" and int(ident) in geo.vessels:
            name = geo.vessels[int(ident)].name
        out[key] = Approach(key, name, float(states[i]["t_s"]), distance, (a.x, a.y), (b.x, b.y))
    return out


def _keep(best: dict[str, tuple[float, int, Polygon]], key: str, distance_m: float, index: int,
          other: Any) -> None:
    if key not in best or distance_m < best[key][0]:
        best[key] = (distance_m, index, other)


def position_at(states: Sequence[dict[str, Any]], t_s: float) -> tuple[float, float] | None:
    """The own ship's true position at a time, linearly between truth states."""
    if not states:
        return None
    prev = states[0]
    for s in states:
        if s["t_s"] >= t_s:
            span = s["t_s"] - prev["t_s"]
            f = 0.0 if span <= 0.0 else (t_s - prev["t_s"]) / span
            f = min(max(f, 0.0), 1.0)
            return (prev["own"]["x_m"] + f * (s["own"]["x_m"] - prev["own"]["x_m"]),
                    prev["own"]["y_m"] + f * (s["own"]["y_m"] - prev["own"]["y_m"]))
        prev = s
    return prev["own"]["x_m"], prev["own"]["y_m"]


def read_events(path: Path) -> list[dict[str, Any]]:
    """The service's event log; a line cut off by a crash is skipped, a missing file is empty."""
    if not path.exists():
        return []
    out = []
    for line in path.read_text(encoding="utf-8").splitlines():
        try:
            rec = json.loads(line)
        except json.JSONDecodeError:
            continue
        if isinstance(rec, dict) and "event" in rec:
            out.append(rec)
    return out


def guided_timeouts_from_tlog(path: Path) -> list[float] | None:
    """Simulated times of the vehicle's guided-timeout STATUSTEXTs; None without a tlog.

    The vehicle's own tlog is the ground truth of what it said. Its stamps are the simulator's
    epoch plus simulated time; the epoch is recovered from the vehicle's GLOBAL_POSITION_INT
    (stamp minus time_boot_ms), so the times line up with the truth log to within a physics
    step.
    """
    from papf_companion.analysis.errors import LogError
    from papf_companion.analysis.tlog import read_tlog

    try:
        scan = read_tlog(path, ("STATUSTEXT", "GLOBAL_POSITION_INT"))
    except LogError:
        return None
    epochs = [m._timestamp - m.time_boot_ms / 1000.0 for m in scan.of("GLOBAL_POSITION_INT")]
    epoch_s = min(epochs) if epochs else (scan.first_tlog_s or 0.0)
    return [round(m._timestamp - epoch_s, 3) for m in scan.of("STATUSTEXT")
            if GUIDED_TIMEOUT_TEXT.search(_text(m.text))]


def _text(raw: Any) -> str:
    if isinstance(raw, bytes):
        raw = raw.decode("ascii", "replace")
    return str(raw).rstrip("\x00")


def hold_requests(events: Iterable[dict[str, Any]]) -> list[dict[str, Any]]:
    """Every HOLD the service asked the vehicle for, with why."""
    return [{"t_s": e["t_s"], "reason": e.get("reason", "")} for e in events
            if e.get("event") == "request" and e.get("mode") == "HOLD"]


def keepup(events: Sequence[dict[str, Any]]) -> tuple[dict[str, Any] | None, int]:
    """The service's final keep-up figures (None when it wrote none) and its `behind` count."""
    final = None
    for e in events:
        if e.get("event") == "keepup":
            final = {k: v for k, v in e.items() if k not in ("event", "wall_time_s")}
    return final, sum(1 for e in events if e.get("event") == "behind")


def goals_local(cfg: Any) -> list[dict[str, float]]:
    """The service's goals in local metres (the frame the truth log uses)."""
    from papf_companion.geodesy import LocalFrame
    from papf_companion.service.config import waypoint_local

    frame = LocalFrame(*cfg.origin) if cfg.origin is not None else None
    out = []
    for wp in cfg.goals.waypoints:
        if not wp.is_local and frame is None:
            continue
        x, y = waypoint_local(wp, frame)
        out.append({"x_m": round(x, 3), "y_m": round(y, 3),
                    "acceptance_radius_m": wp.acceptance_radius_m})
    return out


def travelled_m(states: Sequence[dict[str, Any]]) -> float:
    return sum(math.hypot(b["own"]["x_m"] - a["own"]["x_m"], b["own"]["y_m"] - a["own"]["y_m"])
               for a, b in itertools.pairwise(states))


def summarize(status: Any, truth: dict[str, Any], states: Sequence[dict[str, Any]],
              geo: Geometry, goals: Sequence[dict[str, float]], events: Sequence[dict[str, Any]],
              guided_timeouts_t_s: Sequence[float] | None, *, scenario: str, max_sim_s: float,
              speedup: float | None, wall_s: float) -> dict[str, Any]:
    """The whole summary from already-read inputs (no I/O)."""
    mins = truth.get("min_distance_m", {})
    approaches = closest_approaches(states, geo)
    goal_index, goal_distance = _final_goal(status, states, goals)
    keep, behind = keepup(events)
    summary: dict[str, Any] = {
        "scenario": scenario,
        "goals_total": status.goals_total,
        "goals_reached": status.goals_reached,
        "finished": status.finished,
        "time_s": round(status.t_s, 2),
        "distance_m": round(travelled_m(states), 2),
        "collisions": int(truth.get("collisions", -1)),
        "near_misses": int(truth.get("near_misses", -1)),
        "near_miss_m": truth.get("near_miss_m"),
        "min_clearance_m": {k.split(":", 1)[1]: v for k, v in mins.items()
                            if k.startswith("obstacle:")},
        "min_vessel_distance_m": {k.split(":", 1)[1]: v for k, v in mins.items()
                                  if k.startswith("vessel:")},
        "failsafe_events": status.failsafe_events,
        "truth_events": truth.get("events", []),
        "speedup": speedup,
        "wall_s": round(wall_s, 2),
        "service_cycles": status.cycles,
        "distance_basis": geo.basis(),
        "min_clearance_t_s": {k.split(":", 1)[1]: round(a.t_s, 2)
                              for k, a in approaches.items() if k.startswith("obstacle:")},
        "min_vessel_distance_t_s": {k.split(":", 1)[1]: round(a.t_s, 2)
                                    for k, a in approaches.items() if k.startswith("vessel:")},
        "closest_approaches": {k: a.as_dict() for k, a in approaches.items()},
        "own_hull": {"length_m": geo.own_length_m, "beam_m": geo.own_beam_m},
        "vessels": {str(m): {"name": v.name, "length_m": v.length_m, "beam_m": v.beam_m}
                    for m, v in geo.vessels.items()},
        "goals": list(goals),
        "final_goal_index": goal_index,
        "final_goal_distance_m": None if goal_distance is None else round(goal_distance, 2),
        "max_sim_s": max_sim_s,
        "timed_out": (not status.finished) and status.t_s >= max_sim_s,
        "guided_timeouts": None if guided_timeouts_t_s is None else len(guided_timeouts_t_s),
        "guided_timeout_t_s": None if guided_timeouts_t_s is None else list(guided_timeouts_t_s),
        "hold_requests": hold_requests(events),
        "keepup": keep,
        "behind_events": behind,
    }
    summary["failure_reasons"] = failure_reasons(summary)
    summary["ok"] = not summary["failure_reasons"]
    return summary


def _final_goal(status: Any, states: Sequence[dict[str, Any]],
                goals: Sequence[dict[str, float]]) -> tuple[int | None, float | None]:
    """The goal being steered for at the end (the last one once all are reached), and the true
    distance from the final position to it."""
    if not goals:
        return None, None
    index = min(status.goals_reached, len(goals) - 1)
    if not states:
        return index, None
    own = states[-1]["own"]
    g = goals[index]
    return index, math.hypot(own["x_m"] - g["x_m"], own["y_m"] - g["y_m"])


def failure_reasons(summary: dict[str, Any]) -> list[str]:
    """Why a run failed, most serious first; empty when it succeeded.

    A run fails on a collision or a goal not reached. Failsafes, timeouts and falling behind are
    given as the likely causes of a goal not reached, not as failures of their own.
    """
    names = {m: v["name"] for m, v in summary.get("vessels", {}).items()}
    reasons = []
    for e in summary.get("truth_events", []):
        if e.get("event") == "collision":
            reasons.append(f"collision with {_target_name(e.get('with', ''), names)} "
                           f"at {e['t_s']:.0f} s")
    if summary["collisions"] < 0:
        reasons.append("no truth summary (the simulator did not finish its log)")
    if summary["goals_reached"] < summary["goals_total"]:
        d = summary.get("final_goal_distance_m")
        where = "" if d is None else f": final distance {d:.0f} m"
        reasons.append(f"goal not reached ({summary['goals_reached']}/{summary['goals_total']})"
                       f"{where}")
        if summary.get("timed_out"):
            reasons.append(f"timed out at --max-sim-s {summary['max_sim_s']:g} s")
        failsafes = summary.get("failsafe_events", [])
        for f in failsafes[:REASONS_FAILSAFES]:
            reasons.append(f"failsafe at {f['t_s']:.0f} s: {f['reason']}")
        if len(failsafes) > REASONS_FAILSAFES:
            reasons.append(f"{len(failsafes) - REASONS_FAILSAFES} more failsafes")
        n = summary.get("guided_timeouts") or 0
        if n:
            first = summary["guided_timeout_t_s"][0]
            reasons.append(f"vehicle stopped {n}x for lack of guided targets "
                           f"(first at {first:.0f} s)")
        if summary.get("behind_events"):
            reasons.append(f"service fell behind {summary['behind_events']}x")
    return reasons


def _target_name(key: str, vessel_names: dict[str, str]) -> str:
    kind, _, ident = key.partition(":")
    if kind == "vessel" and ident in vessel_names:
        return f"{vessel_names[ident]} ({ident})"
    return ident or key


def build_summary(status: Any, truth: dict[str, Any], states: Sequence[dict[str, Any]],
                  args: Any, wall_s: float, cfg: Any, out: Path) -> dict[str, Any]:
    """Read the run's logs in `out` and summarize them."""
    tlog = out / "vehicle.tlog"
    return summarize(status, truth, states, Geometry.from_scenario(args.scenario),
                     goals_local(cfg), read_events(out / "events.jsonl"),
                     guided_timeouts_from_tlog(tlog) if tlog.exists() else None,
                     scenario=str(args.scenario), max_sim_s=args.max_sim_s,
                     speedup=args.speedup, wall_s=wall_s)

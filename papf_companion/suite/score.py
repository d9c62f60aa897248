"""One run's scores, from the simulator's truth: a flat results row and its encounters.

Distances are hull to hull (the own hull rectangle to each vessel's AIS hull rectangle and each
obstacle's outline, as `demo.summary.closest_approaches` measures them at the truth states);
collisions and near misses are the simulator's own counts at its check rate, with the suite's
near-miss distance. A run is *ok* when every goal is reached with no collision and no near miss;
COLREGs verdicts are scored alongside, never folded into that.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from papf_companion.suite.colregs import ColregsThresholds, judge_encounter
from papf_companion.suite.passage import Passage

ROW_FIELDS = (
    "run", "situation", "params", "status", "ok", "reached", "goals", "collisions",
    "near_misses", "min_vessel_m", "min_vessel_t_s", "min_static_m", "time_s",
    "straight_time_s", "path_m", "straight_m", "path_ratio", "encounters", "colregs_pass",
    "colregs_fail", "first_action_t_s", "first_action_range_m", "vessel_cpa",
    "colregs_verdicts", "failure", "sim_s", "wall_s", "channel_starboard", "heading_reversals",
)
MAKING_WAY_MPS = 0.3
"""Below this the true heading of a drifting hull means nothing (no reversal counted)."""
REVERSAL_DEG = 15.0
ENCOUNTER_FIELDS = (
    "run", "situation_of_run", "mmsi", "name", "situation", "rule", "start_t_s",
    "start_range_m", "start_bearing_deg", "cpa_m", "cpa_t_s", "first_action",
    "first_action_t_s", "first_action_range_m", "max_starboard_deg", "max_port_deg",
    "side_at_cpa", "crossed_ahead", "reference", "verdict", "reasons",
)


def straight_m(start: tuple[float, float], goals: Sequence[Mapping[str, float]]) -> float:
    """The straight-line length start -> goal 1 -> goal 2 ..., each to its acceptance circle."""
    total, here = 0.0, start
    for g in goals:
        leg = math.hypot(g["x_m"] - here[0], g["y_m"] - here[1])
        total += max(leg - g.get("acceptance_radius_m", 0.0), 0.0)
        here = (g["x_m"], g["y_m"])
    return total


def channel_starboard(states: Sequence[Mapping[str, Any]], channels: Sequence[Any],
                      under_way_mps: float = 0.3) -> float | None:
    """The fraction of the truth states under way inside a channel (planning.channel.Channel)
    in which the own ship was on the starboard side of its centreline (rule 9), or None when
    it never was in one."""
    from papf_companion.planning.channel import lateral_offset_m

    inside = starboard = 0
    for s in states:
        own = s["own"]
        if own.get("speed_mps", 0.0) < under_way_mps:
            continue
        heading = math.radians(90.0 - own["heading_deg"])
        for ch in channels:
            lateral = lateral_offset_m(ch, own["x_m"], own["y_m"], heading)
            if lateral is not None:
                inside += 1
                starboard += lateral > 0.0
                break
    return round(starboard / inside, 3) if inside else None


def heading_reversals(states: Sequence[Mapping[str, Any]],
                      threshold_deg: float = REVERSAL_DEG) -> int:
    """Reversals of the true heading by more than `threshold_deg` while making way: after a
    turn one way, a swing back by more than it (chatter; the first turn is not one)."""
    count, direction, hi, lo, prev = 0, 0, math.nan, math.nan, math.nan
    for st in states:
        own = st["own"]
        if own["speed_mps"] < MAKING_WAY_MPS:
            continue
        compass = float(own["heading_deg"])
        h = 90.0 - compass if math.isnan(prev) else prev + math.remainder(
            (90.0 - compass) - prev, 360.0)  # ENU degrees, unwrapped
        prev = h
        if math.isnan(hi):
            hi = lo = h
            continue
        hi, lo = max(hi, h), min(lo, h)
        if direction >= 0 and hi - h > threshold_deg:
            count += direction > 0
            direction, lo = -1, h
        elif direction <= 0 and h - lo > threshold_deg:
            count += direction < 0
            direction, hi = 1, h
    return count


def score_run(name: str, situation: str, params: str, summary: Mapping[str, Any],
              states: Sequence[Mapping[str, Any]], cruise_mps: float,
              th: ColregsThresholds, wall_s: float, channels: Sequence[Any] = (),
              passage: Passage | None = None) -> tuple[dict[str, Any], list[dict]]:
    """The results row and the encounter rows of one finished run (`channels`: the charted
    channels, for the share of the time in them spent on the starboard side; `passage`: the
    run sailed without traffic, which the encounters' actions are measured from)."""
    approaches = summary.get("closest_approaches", {})
    vessels = {k: a for k, a in approaches.items() if k.startswith("vessel:")}
    statics = [a["distance_m"] for k, a in approaches.items() if k.startswith("obstacle:")]
    names = {int(m): v["name"] for m, v in summary.get("vessels", {}).items()}
    encounters = []
    for key, a in sorted(vessels.items()):
        mmsi = int(key.split(":", 1)[1])
        e = judge_encounter(states, mmsi, a["t_s"], a["distance_m"], th, passage)
        if e is not None:
            encounters.append({"run": name, "situation_of_run": situation, "name":
                               names.get(mmsi, str(mmsi)), **e,
                               "reasons": "; ".join(e["reasons"])})
    start = (states[0]["own"]["x_m"], states[0]["own"]["y_m"]) if states else (0.0, 0.0)
    straight = straight_m(start, summary.get("goals", []))
    path = float(summary.get("distance_m", 0.0))
    reached = summary["goals_reached"] == summary["goals_total"]
    collisions, near = int(summary["collisions"]), int(summary["near_misses"])
    ok = reached and collisions == 0 and near == 0
    closest = min(vessels.values(), key=lambda a: a["distance_m"], default=None)
    acted = [e for e in encounters if e["first_action_t_s"] is not None]
    first = min(acted, key=lambda e: e["first_action_t_s"], default=None)
    failure = list(summary.get("failure_reasons", []))
    if near and not failure:
        failure.append(f"{near} near miss(es) within {summary.get('near_miss_m')} m")
    row = {
        "run": name, "situation": situation, "params": params, "status": "ok" if ok else
        "failed", "ok": ok, "reached": reached,
        "goals": f"{summary['goals_reached']}/{summary['goals_total']}",
        "collisions": collisions, "near_misses": near,
        "min_vessel_m": None if closest is None else closest["distance_m"],
        "min_vessel_t_s": None if closest is None else closest["t_s"],
        "min_static_m": round(min(statics), 2) if statics else None,
        "time_s": summary["time_s"],
        "straight_time_s": round(straight / cruise_mps, 1),
        "path_m": round(path, 1), "straight_m": round(straight, 1),
        "path_ratio": round(path / straight, 3) if straight > 0 else None,
        "encounters": len(encounters),
        "colregs_pass": sum(e["verdict"] == "pass" for e in encounters),
        "colregs_fail": sum(e["verdict"] == "fail" for e in encounters),
        "first_action_t_s": None if first is None else first["first_action_t_s"],
        "first_action_range_m": None if first is None else first["first_action_range_m"],
        "vessel_cpa": "; ".join(f"{names.get(int(k.split(':')[1]), k)}: {a['distance_m']:.1f} m"
                                f" @ {a['t_s']:.0f} s" for k, a in sorted(vessels.items())),
        "colregs_verdicts": "; ".join(f"{e['name']}: {e['situation']} {e['verdict']}"
                                      for e in encounters),
        "failure": "; ".join(failure),
        "sim_s": summary["time_s"], "wall_s": round(wall_s, 2),
        "channel_starboard": channel_starboard(states, channels) if channels else None,
        "heading_reversals": heading_reversals(states),
    }
    return row, encounters


def error_row(name: str, situation: str, params: str, message: str,
              wall_s: float) -> dict[str, Any]:
    """The row of a run that could not be run or scored (counted as failed)."""
    row: dict[str, Any] = dict.fromkeys(ROW_FIELDS)
    row.update({"run": name, "situation": situation, "params": params, "status": "error",
                "ok": False, "reached": False, "failure": message, "wall_s": round(wall_s, 2),
                "encounters": 0, "colregs_pass": 0, "colregs_fail": 0})
    return row


def severity(row: Mapping[str, Any]) -> tuple:
    """Sort key, worst first: errors, collisions, near misses, goals missed, COLREGs breaches,
    then the smallest hull-to-hull distance to a vessel."""
    d = row.get("min_vessel_m")
    return (row["status"] != "error", -(row.get("collisions") or 0),
            -(row.get("near_misses") or 0), bool(row.get("reached")),
            -(row.get("colregs_fail") or 0), math.inf if d is None else d, row["run"])

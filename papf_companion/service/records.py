"""The event log's per-cycle `plan` record (docs/deploy.md lists its keys).

One is written every guidance cycle, so it is built with care for cost: `round` goes through a
decimal conversion (about 0.3 us a value, and a record has some fifty), so the values that
are exactly zero, most of the force terms on open water, skip it. The record is the same
either way: rounding zero gives the same zero, sign included.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from papf_companion.planning import PlannerOutput
from papf_companion.planning.encounters import Encounter


def _round_pair(v: tuple[float, float], digits: int) -> list[float]:
    x, y = v
    return [x if x == 0.0 else round(x, digits), y if y == 0.0 else round(y, digits)]


def plan_record(out: PlannerOutput, x_m: float, y_m: float,
                encounters: Sequence[Encounter]) -> dict[str, Any]:
    """The `plan` event's fields: the command, the headings, the force terms (ENU, summed
    over obstacles) and the encounters, at the estimate (x_m, y_m) planned from."""
    record = {
        "status": out.status.value,
        "reason": out.reason,
        "heading_deg": round(math.degrees(out.heading_enu_rad), 2),
        "speed_mps": round(out.speed_mps, 3),
        "heading_ideal_deg": round(math.degrees(out.heading_ideal_enu_rad), 2),
        "heading_desired_deg": round(math.degrees(out.heading_desired_enu_rad), 2),
        "goal_distance_m": round(out.goal_distance_m, 2),
        "min_clearance_m": round(out.min_clearance_m, 2),
        "nearest": out.nearest_obstacle,
        "x_m": round(x_m, 2),
        "y_m": round(y_m, 2),
        "forces": {k: _round_pair(v, 4) for k, v in vars(out.forces).items()
                   if isinstance(v, tuple)},
        "encounters": [{"id": e.contact_id, "situation": str(e.situation), "role": str(e.role),
                        "pass_side": str(e.pass_side), "cpa_m": round(e.cpa_m, 1),
                        "tcpa_s": round(e.tcpa_s, 1), "active": e.active}
                       for e in encounters],
    }
    ch = out.channel
    if ch.channel:  # rule 9 in force: where we are across it, and what it asked
        record["channel"] = {"name": ch.channel, "lateral_m": round(ch.lateral_m, 2),
                             "target_m": round(ch.lane_m, 2), "speed_cap_mps": ch.speed_cap_mps,
                             "margins_m": dict(ch.margins_m), "waiting": ch.waiting}
    return record

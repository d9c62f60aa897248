"""Live figures for the ground station's tuning graphs, as NAMED_VALUE_FLOAT at about 1 Hz.

MAVProxy (``graph NAMED_VALUE_FLOAT[PAPF_CPA].value``) and Mission Planner (Tuning, the
"MAV_PAPF_CPA" entries) plot these. Names are at most 10 characters (the field is char[10]):

- ``PAPF_CPA`` (m): closest predicted approach over the vessels in an active encounter;
- ``PAPF_TCPA`` (s): time to that closest approach (0 once it is past);
- ``PAPF_CLR`` (m): clearance to the nearest static obstacle of the chart;
- ``PAPF_GOAL`` (m): distance to the current goal;
- ``PAPF_STAT``: the planner status code (:data:`STATUS_CODES`).

-1 (no vessel in an encounter, no obstacle, no goal) means "nothing to show": a graph of a
value that simply stops coming holds its last value and misleads. Pure: time is an argument.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Final

NAMES: Final = ("PAPF_CPA", "PAPF_TCPA", "PAPF_CLR", "PAPF_GOAL", "PAPF_STAT")
NONE_VALUE: Final = -1.0
PERIOD_S: Final = 1.0

STATUS_CODES: Final = {
    "ok": 0,
    "reached": 1,
    "stalled": 2,
    "no_safe_command": 3,
    "inside_obstacle": 4,
    "failsafe": 5,
    "yielded": 6,
}
"""PAPF_STAT: the planner's Status values, then the service's own states; 9 for anything
else (a status added later)."""
OTHER_STATUS: Final = 9


@dataclass(frozen=True, slots=True)
class EncounterFigure:
    """What figures need of one encounter (planning.encounters.Encounter has these fields)."""

    cpa_m: float
    tcpa_s: float
    active: bool = True


@dataclass(frozen=True, slots=True)
class NamedValue:
    """One NAMED_VALUE_FLOAT: send as ``named_value_float(time_boot_ms, name, value)``."""

    name: str
    value: float


def _finite_or_none(value: float | None) -> float:
    return NONE_VALUE if value is None or not math.isfinite(value) else float(value)


def figures(encounters: Iterable[EncounterFigure], clearance_m: float | None,
            goal_distance_m: float | None, status: str) -> list[NamedValue]:
    """The five values for one moment, in :data:`NAMES` order."""
    active = [e for e in encounters if e.active and math.isfinite(e.cpa_m)]
    closest = min(active, key=lambda e: e.cpa_m, default=None)
    cpa = NONE_VALUE if closest is None else max(closest.cpa_m, 0.0)
    tcpa = NONE_VALUE if closest is None else max(_finite_or_none(closest.tcpa_s), 0.0)
    code = STATUS_CODES.get(str(status), OTHER_STATUS)
    return [NamedValue("PAPF_CPA", cpa), NamedValue("PAPF_TCPA", tcpa),
            NamedValue("PAPF_CLR", _finite_or_none(clearance_m)),
            NamedValue("PAPF_GOAL", _finite_or_none(goal_distance_m)),
            NamedValue("PAPF_STAT", float(code))]


class FigureClock:
    """Says when the next set is due: every ``period_s`` of the caller's time, never two
    in one period, no catching up after a pause."""

    def __init__(self, period_s: float = PERIOD_S) -> None:
        if not period_s > 0.0:
            raise ValueError("period_s must be > 0")
        self.period_s = period_s
        self._next_s: float | None = None

    def due(self, now_s: float) -> bool:
        if self._next_s is not None and now_s < self._next_s - 1e-9:
            return False
        nxt = (now_s if self._next_s is None else self._next_s) + self.period_s
        self._next_s = nxt if nxt > now_s else now_s + self.period_s
        return True

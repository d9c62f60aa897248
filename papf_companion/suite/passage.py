"""The passage plan an encounter is judged against: the same run sailed without traffic.

Rule 17 asks the stand-on vessel to keep its course and speed, and rule 16's action is a
departure from what the give-way vessel would otherwise have done. Where the chart makes the
boat alter for an island, a bank or a channel's lane, its heading at the start of an encounter
is not that course: the alteration for the island is part of the passage, not an action for
the vessel. So a run with charted features is sailed a second time, in lockstep, with no
traffic, and each state of the real run is compared with the passage at the nearest point of
its track. Pure: truth-log state records in, headings and speeds out.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np


class Passage:
    """The traffic-free track: heading (compass degrees) and speed at each true position."""

    def __init__(self, states: Sequence[Mapping[str, Any]]) -> None:
        own = [s["own"] for s in states]
        if not own:
            raise ValueError("a passage needs at least one truth state")
        self._xy_m = np.array([(o["x_m"], o["y_m"]) for o in own], dtype=float)
        self._heading_deg = [float(o["heading_deg"]) for o in own]
        self._speed_mps = [float(o["speed_mps"]) for o in own]

    def at(self, x_m: float, y_m: float) -> tuple[float, float]:
        """(heading_deg, speed_mps) the passage had at its point nearest to (x_m, y_m)."""
        d2 = ((self._xy_m - (x_m, y_m)) ** 2).sum(axis=1)
        i = int(np.argmin(d2))
        return self._heading_deg[i], self._speed_mps[i]


def passage_scenario(scenario: Mapping[str, Any]) -> dict[str, Any]:
    """The scenario with its traffic taken out (everything else, seed included, kept)."""
    return {**scenario, "traffic": []}


def needs_passage(scenario: Mapping[str, Any], channels: Sequence[Any]) -> bool:
    """A run with traffic and a chart to alter for; in open water the start heading is the
    course to the goal, and the passage would be a straight line."""
    return bool(scenario.get("traffic")) and bool(
        scenario.get("obstacles") or scenario.get("channels") or channels)

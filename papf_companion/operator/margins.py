"""Tells the operator when a charted channel cuts a vessel's safety margin, and when it is back.

In a narrow channel the planner trades speed first and then the margin it keeps round a
vessel (planning/lanes.py: never below `channels.min_vessel_margin_m`, never the chart's own).
That cut is a decision the operator must see as it happens, not only in the plan log: a line
when a vessel's margin is first cut (and again when it is cut by another metre or more), one
when the full margin is back.
"""

from __future__ import annotations

from collections.abc import Iterable

from papf_companion.operator.encounters import contact_number
from papf_companion.operator.intent import IntentEvent, MarginCut, MarginRestored

STEP_M = 1.0
"""A cut this much deeper than the one last told is told again."""


class MarginWatch:
    def __init__(self) -> None:
        self._told: dict[str, float] = {}
        """Vessels whose margin is cut: contact id -> the margin last told."""

    def update(self, margins_m: Iterable[tuple[str, float]]) -> list[IntentEvent]:
        """This plan's reduced margins ((vessel, margin) pairs) -> the events, in order."""
        events: list[IntentEvent] = []
        now = dict(margins_m)
        for cid, margin in now.items():
            told = self._told.get(cid)
            if told is None or margin <= told - STEP_M:
                events.append(MarginCut(contact_number(cid), float(margin)))
                self._told[cid] = margin
        for cid in [c for c in self._told if c not in now]:
            del self._told[cid]
            events.append(MarginRestored(contact_number(cid)))
        return events

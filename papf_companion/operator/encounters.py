"""Each cycle's encounters -> the intent events they imply (avoid start, side change, end).

The planner's encounters (planning.encounters.Encounter: contact_id, situation, pass_side, cpa_m,
active) are a state; the operator wants its changes. :class:`EncounterWatch` keeps the last
state per contact and returns :class:`~papf_companion.operator.intent.AvoidStart` when an
encounter becomes active, ``SideChange`` when its pass side changes while active and
``AvoidEnd`` when it stops being active or the contact is gone, with the nearest distance seen
while it was active when the caller passes distances. Pure: no clock, no I/O.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

from papf_companion.operator.intent import AvoidEnd, AvoidStart, IntentEvent, SideChange


@dataclass(frozen=True, slots=True)
class EncounterView:
    """What the watch needs of one encounter; ``distance_m`` the present range if known."""

    contact_id: str
    situation: str
    pass_side: str
    cpa_m: float
    active: bool
    distance_m: float | None = None


def contact_number(contact_id: str) -> int:
    """The MMSI of an AIS contact id ("235000001"); -1 for an id that is not a number."""
    return int(contact_id) if contact_id.isdigit() else -1


class EncounterWatch:
    def __init__(self) -> None:
        self._side: dict[str, str] = {}
        """Active encounters: contact id -> pass side."""
        self._closest: dict[str, float] = {}

    def update(self, encounters: Iterable[EncounterView]) -> list[IntentEvent]:
        """This cycle's encounters (all of them, active or not) -> the events, in order."""
        events: list[IntentEvent] = []
        active_now: set[str] = set()
        for enc in encounters:
            if not enc.active:
                continue
            cid = enc.contact_id
            active_now.add(cid)
            if enc.distance_m is not None and math.isfinite(enc.distance_m):
                self._closest[cid] = min(self._closest.get(cid, math.inf), enc.distance_m)
            side = str(enc.pass_side)
            old = self._side.get(cid)
            if old is None:
                events.append(AvoidStart(contact_number(cid), str(enc.situation), side,
                                         float(enc.cpa_m)))
            elif old != side:
                events.append(SideChange(contact_number(cid), old, side))
            self._side[cid] = side
        for cid in [c for c in self._side if c not in active_now]:
            del self._side[cid]
            closest = self._closest.pop(cid, None)
            events.append(AvoidEnd(contact_number(cid), closest))
        return events

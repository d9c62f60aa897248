"""The encounter watch turns the planner's per-cycle encounters into intent events."""

from __future__ import annotations

from papf_companion.operator.encounters import EncounterView, EncounterWatch
from papf_companion.operator.intent import AvoidEnd, AvoidStart, SideChange


def view(active: bool, side: str = "port", distance_m: float | None = None,
         cid: str = "235000001") -> EncounterView:
    return EncounterView(cid, "head_on", side, 42.0, active, distance_m)


def test_start_side_change_and_end_with_the_closest_distance() -> None:
    w = EncounterWatch()
    assert w.update([view(False)]) == []
    assert w.update([view(True, distance_m=300.0)]) == [
        AvoidStart(235000001, "head_on", "port", 42.0)]
    assert w.update([view(True, distance_m=120.0)]) == []
    assert w.update([view(True, "starboard", distance_m=60.0)]) == [
        SideChange(235000001, "port", "starboard")]
    assert w.update([view(True, "starboard", distance_m=75.0)]) == []
    assert w.update([view(False, "starboard", distance_m=90.0)]) == [AvoidEnd(235000001, 60.0)]
    assert w.update([view(False)]) == []


def test_a_contact_that_vanishes_ends_and_ids_that_are_not_numbers() -> None:
    w = EncounterWatch()
    w.update([view(True), view(True, cid="buoy-3")])
    events = w.update([])
    assert AvoidEnd(235000001, None) in events and AvoidEnd(-1, None) in events

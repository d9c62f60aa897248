"""The mission watch: a count change from MISSION_CURRENT, a same-count edit by re-download."""

from __future__ import annotations

from dataclasses import replace

import pytest

from papf_companion.mavlink.mission import MissionItem
from papf_companion.operator.mission_watch import MissionWatch, mission_checksum


def item(seq: int, lat: float, lon: float) -> MissionItem:
    return MissionItem(seq, 3, 16, lat, lon, 0.0, 0.0, 0.0, 0.0, 0.0, True)


MISSION = [item(0, 50.78, -1.2), item(1, 50.781, -1.2), item(2, 50.782, -1.199)]


def test_checksum_ignores_home_and_sees_a_moved_waypoint() -> None:
    moved_home = [replace(MISSION[0], lat_deg=50.7801), *MISSION[1:]]
    assert mission_checksum(moved_home) == mission_checksum(MISSION)
    dragged = [*MISSION[:2], replace(MISSION[2], lon_deg=-1.1989)]
    assert mission_checksum(dragged) != mission_checksum(MISSION)
    # the resolution the items travel in: a sub-degE7 difference is the same mission
    assert mission_checksum([*MISSION[:2], replace(MISSION[2], lat_deg=50.78200000001)]) == \
        mission_checksum(MISSION)


def test_a_count_change_is_reported_once_until_reloaded() -> None:
    w = MissionWatch()
    assert w.on_mission_current(5, 0.0) is None  # nothing loaded yet: nothing to compare
    w.loaded(MISSION, 0.0)
    assert w.on_mission_current(2, 1.0) is None
    change = w.on_mission_current(3, 2.0)
    assert change is not None and "3 items (was 2)" in change.reason
    assert w.on_mission_current(3, 3.0) is None  # already reported
    assert not w.recheck_due(100.0)  # a download is owed anyway
    w.loaded([*MISSION, item(3, 50.783, -1.2)], 4.0)
    assert w.on_mission_current(3, 5.0) is None


def test_same_count_edit_is_found_by_the_periodic_recheck() -> None:
    w = MissionWatch(recheck_s=30.0)
    w.loaded(MISSION, 0.0)
    assert not w.recheck_due(29.9) and w.recheck_due(30.0)
    assert w.compare(MISSION, 30.0) is None
    assert not w.recheck_due(59.0)
    dragged = [*MISSION[:2], replace(MISSION[2], lon_deg=-1.1989)]
    change = w.compare(dragged, 60.0)
    assert change is not None and change.reason == "mission items changed"
    assert w.compare(dragged, 90.0) is None  # the new one is the loaded one now


def test_recheck_can_be_off_and_is_checked() -> None:
    w = MissionWatch(recheck_s=None)
    w.loaded(MISSION, 0.0)
    assert not w.recheck_due(1e6)
    with pytest.raises(ValueError, match="recheck_s"):
        MissionWatch(recheck_s=0.0)

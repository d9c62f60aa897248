"""A mission edited in the ground station while a companion runs, as ArduRover shows it.

The ground station (joined to the lockstep, so it drives simulated time) uploads missions
mid-run; the companion, on its own connection, watches MISSION_CURRENT with
papf_companion.operator.mission_watch and downloads the mission itself. As on ArduRover, the
ground station hears "Flight plan received" and the companion does not; the companion sees a
count change in MISSION_CURRENT.total, and a same-count edit only by downloading again.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import pytest
from pymavlink import mavutil, mavwp
from support.mavclient import connect, wait_for

from papf_companion.mavlink.mission import MissionItem
from papf_companion.operator.mission_watch import MissionWatch

pytestmark = pytest.mark.sitl

GUARD_S = 60.0
"""Wall seconds a wait may take before the test counts as hung (never decides a result)."""


class Companion:
    """A passive client (system 1, component 191) read between the ground station's reads."""

    def __init__(self, port: int) -> None:
        self.m = mavutil.mavlink_connection(f"tcp:127.0.0.1:{port}", source_system=1,
                                            source_component=191, autoreconnect=False)
        self.texts: list[str] = []
        self.totals: list[int] = []

    def read(self) -> list[Any]:
        out = []
        while (msg := self.m.recv_match(blocking=False)) is not None:
            if msg.get_type() == "STATUSTEXT":
                self.texts.append(msg.text)
            elif msg.get_type() == "MISSION_CURRENT":
                self.totals.append(int(msg.total))
            out.append(msg)
        return out


def pump(gcs: mavutil.mavfile, comp: Companion, done: Callable[[list[Any]], bool]) -> None:
    """Read the ground station (simulated time runs) until ``done(companion's new messages)``."""
    end = time.monotonic() + GUARD_S
    while time.monotonic() < end:
        gcs.recv_match(blocking=True, timeout=0.05)
        if done(comp.read()):
            return
    raise AssertionError("hang: not done within the wall-clock guard")


def upload(gcs: mavutil.mavfile, home: tuple[float, float],
           offsets: list[tuple[float, float]]) -> list[str]:
    """Upload home + waypoints at ``offsets`` (degrees) from the ground station; its texts."""
    lat0, lon0 = home
    loader = mavwp.MAVWPLoader(target_system=1, target_component=1)
    for i, (dlat, dlon) in enumerate([(0.0, 0.0), *offsets]):
        loader.add(mavutil.mavlink.MAVLink_mission_item_int_message(
            1, 1, i, 6 if i else 0, 16, 0, 1, 0, 0, 0, 0, round((lat0 + dlat) * 1e7),
            round((lon0 + dlon) * 1e7), 0))
    gcs.waypoint_count_send(loader.count())
    texts: list[str] = []
    end = time.monotonic() + GUARD_S
    while time.monotonic() < end:
        msg = gcs.recv_match(type=["MISSION_REQUEST", "MISSION_REQUEST_INT", "MISSION_ACK",
                                   "STATUSTEXT"], blocking=True, timeout=0.5)
        if msg is None:
            continue
        if msg.get_type() == "STATUSTEXT":
            texts.append(msg.text)
            if msg.text == "Flight plan received":
                return texts
        elif msg.get_type() == "MISSION_ACK":
            assert msg.type == 0, msg
        else:
            gcs.mav.send(loader.wp(msg.seq))
    raise AssertionError(f"upload not finished: {texts}")


def first_of(gcs: mavutil.mavfile, comp: Companion, want: Callable[[Any], bool]) -> Any:
    """The first new companion message with ``want(msg)``, simulated time run by the gcs."""
    found: list[Any] = []

    def done(msgs: list[Any]) -> bool:
        found.extend(m for m in msgs if want(m))
        return bool(found)

    pump(gcs, comp, done)
    return found[0]


def download(gcs: mavutil.mavfile, comp: Companion) -> list[MissionItem]:
    """The companion downloads the mission (MISSION_REQUEST_INT)."""
    comp.m.waypoint_request_list_send()
    count = first_of(gcs, comp, lambda m: m.get_type() == "MISSION_COUNT").count
    items: list[MissionItem] = []
    for seq in range(count):
        comp.m.mav.mission_request_int_send(1, 1, seq)
        msg = first_of(gcs, comp, lambda m, s=seq: m.get_type() == "MISSION_ITEM_INT" and
                       m.seq == s)
        items.append(MissionItem.from_message(msg))
    comp.m.mav.mission_ack_send(1, 1, 0)
    return items


def changes_seen(gcs: mavutil.mavfile, comp: Companion, watch: MissionWatch,
                 now_s: float) -> Any:
    """Feed the companion's MISSION_CURRENT totals to the watch until it reports a change."""
    changes: list[Any] = []

    def done(_msgs: list[Any]) -> bool:
        changes.extend(c for t in comp.totals if (c := watch.on_mission_current(t, now_s)))
        comp.totals.clear()
        return bool(changes)

    pump(gcs, comp, done)
    return changes[0]


def test_mission_edits_mid_run_are_noticed_by_the_companion(sitl) -> None:
    gcs = connect(sitl.port, lockstep=True)
    comp = Companion(sitl.port)
    watch = MissionWatch(recheck_s=20.0)
    try:
        comp.m.mav.command_long_send(1, 1, 511, 0, 42, 500_000, 0, 0, 0, 0, 0)  # 2 Hz
        home_msg = wait_for(gcs, lambda h: True, "HOME_POSITION", GUARD_S)
        home = (home_msg.latitude * 1e-7, home_msg.longitude * 1e-7)
        assert "Flight plan received" in upload(gcs, home, [(0.001, 0.0), (0.001, 0.001)])
        first = download(gcs, comp)
        assert len(first) == 3
        watch.loaded(first, 0.0)
        comp.totals.clear()
        pump(gcs, comp, lambda _: len(comp.totals) >= 4)
        assert all(watch.on_mission_current(t, 1.0) is None for t in comp.totals)

        # a third waypoint added in the ground station: MISSION_CURRENT.total tells the companion
        assert "Flight plan received" in upload(gcs, home, [(0.001, 0.0), (0.001, 0.001),
                                                            (0.0, 0.001)])
        assert "3 items (was 2)" in changes_seen(gcs, comp, watch, 2.0).reason
        second = download(gcs, comp)
        assert len(second) == 4
        watch.loaded(second, 2.0)

        # a waypoint moved, the count kept: the stream cannot show it, the re-download does
        assert "Flight plan received" in upload(gcs, home, [(0.001, 0.0), (0.0015, 0.001),
                                                            (0.0, 0.001)])
        comp.totals.clear()
        pump(gcs, comp, lambda _: len(comp.totals) >= 4)
        assert all(watch.on_mission_current(t, 3.0) is None for t in comp.totals)
        assert watch.recheck_due(22.0)
        change = watch.compare(download(gcs, comp), 22.0)
        assert change is not None and change.reason == "mission items changed"
        # only the uploading link hears "Flight plan received", as on ArduRover
        assert "Flight plan received" not in comp.texts
    finally:
        comp.m.close()
        gcs.close()

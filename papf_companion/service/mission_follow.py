"""Following the autopilot's mission as it changes under us (goals.source: mission). Pure.

MISSION_CURRENT's total is watched (operator.mission_watch) and the mission is downloaded
again when it changes, and now and then to compare (an edit that keeps the count); each
finished download comes back to `downloaded`, which says what changed to the ground station.
"""

from __future__ import annotations

from typing import Any

from papf_companion.guidance.outputs import Outbox
from papf_companion.operator import intent as said
from papf_companion.operator.mission_watch import MissionWatch
from papf_companion.service.goal_setup import GoalSetup
from papf_companion.service.reporting import Reporter


class MissionFollow:
    """When to download the autopilot's mission again, and what to say about it."""

    def __init__(self, out: Outbox, setup: GoalSetup, report: Reporter) -> None:
        self.out = out
        self.setup = setup
        self.report = report
        self.watch = MissionWatch()
        """Notices a mission edited in the ground station (operator.mission_watch)."""
        self._recheck = False
        self._announced = False
        setup.on_downloaded = self.downloaded

    def on_mission_current(self, total: int, now: float) -> None:
        change = self.watch.on_mission_current(total, now)
        if change is not None and not self.setup.downloading:
            self._changed(change.reason, now)

    def tick(self, now: float) -> None:
        """The periodic re-check: download again to compare (not while a download runs)."""
        if not self.setup.downloading and self.watch.recheck_due(now):
            self._recheck = True
            self.setup.request_mission(now, "recheck")

    def _changed(self, reason: str, now: float) -> None:
        self.out.log(now, "mission", state="changed", reason=reason)
        self.report.tell(said.MissionChanged(), now)
        self._recheck = False
        self._announced = True
        self.setup.request_mission(now, "changed")

    def downloaded(self, items: list[Any], goals: int, now: float) -> None:
        """A download finished: the first, one after a change, or the periodic re-check."""
        if self._recheck:
            self._recheck = False
            change = self.watch.compare(items, now)
            if change is not None:
                self.out.log(now, "mission", state="changed", reason=change.reason)
                self.report.tell(said.MissionChanged(goals), now)
            return
        self.watch.loaded(items, now)
        if self._announced:
            self._announced = False
            self.report.tell(said.MissionChanged(goals), now)

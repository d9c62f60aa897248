"""A keep-clear episode as the service reports it: start, update and end. Pure.

`guidance.keep_clear.KeepClear` decides whether a HOLD with a vessel closing is kept clear of
first, and on what course: a planner HOLD, or the HOLD at the last goal (a second episode, with
its own bound); this module feeds it the planner step, logs the episode (`keep_clear`
records), and tells the operator when it starts. Steering on the course it
answers is the cycle's (GuidanceCycle), as for any other target.
"""

from __future__ import annotations

import math

from papf_companion.estimation.ownship import OwnShipEstimate
from papf_companion.guidance.keep_clear import KeepClear, KeepClearStep, short_cause
from papf_companion.guidance.outputs import Outbox
from papf_companion.guidance.steering import PlanStep
from papf_companion.operator import intent as said
from papf_companion.service.reporting import Reporter


class KeepClearEpisode:
    """The service's one keep-clear episode at a time (0 s `max_s`: hold at once).

    `at_goal`: the episode before the HOLD at the last goal (told as `GoalKeepingClear`), not
    before a planner HOLD (`KeepingClear`)."""

    def __init__(self, keep_clear: KeepClear, out: Outbox, report: Reporter, *,
                 at_goal: bool = False) -> None:
        self.keep_clear = keep_clear
        self.out = out
        self.report = report
        self.at_goal = at_goal
        self._contacts: tuple[str, ...] = ()

    @property
    def contacts(self) -> tuple[str, ...]:
        """The vessels kept clear of in the newest manoeuvring cycle (kept after its HOLD)."""
        return self._contacts

    def step(self, now: float, step: PlanStep, est: OwnShipEstimate, *,
             status: str | None = None, cause: str | None = None) -> KeepClearStep:
        """A planner HOLD (or, given `status` and `cause`, another HOLD about to be asked
        for: "reached", "last goal reached"): the answer of `KeepClear.step` (hold, or the
        course to steer), with the episode logged and, at its start, told."""
        out, kc = step.output, self.keep_clear
        status = out.status.value if status is None else status
        cause = out.reason if cause is None else cause
        was_active = kc.active
        x, y = (step.own.x_m, step.own.y_m) if step.own is not None else (est.x_m, est.y_m)
        k = kc.step(now, status, cause, x, y, est.heading_enu_rad,
                    est.speed_mps, step.traffic, step.chart)
        if k.hold:
            if was_active:
                self.out.log(now, "keep_clear", state="end", reason=k.reason,
                             kept_s=round(k.kept_s, 1))
            return k
        fields = {"reason": k.reason, "contacts": list(k.contacts),
                  "heading_deg": round(math.degrees(k.heading_enu_rad), 1),
                  "speed_mps": round(k.speed_mps, 2), "kept_s": round(k.kept_s, 1)}
        if k.started:
            self.out.log(now, "keep_clear", state="start", status=status, cause=cause,
                         **fields)
            self.out.notice(k.reason)
            self.report.intent(now, "keep_clear", k.reason, severity=4)
            nearest = k.contacts[0] if k.contacts else ""
            if step.traffic is not None:
                near = {c.contact_id: math.hypot(c.x_m - x, c.y_m - y)
                        for c in step.traffic.contacts if c.contact_id in k.contacts}
                nearest = min(near, key=near.__getitem__) if near else nearest
                self.report.tell(said.GoalKeepingClear(nearest) if self.at_goal else
                                 said.KeepingClear(short_cause(status), nearest,
                                                   near.get(nearest)), now)
        elif k.contacts != self._contacts:
            self.out.log(now, "keep_clear", state="update", **fields)
        self._contacts = k.contacts
        return k

    def end(self, now: float, why: str) -> None:
        """A keep-clear episode ends without a planner HOLD (the planner steers again, or a
        data or link failure holds at once)."""
        if self.keep_clear.active:
            self.keep_clear.reset()
            self._contacts = ()
            self.out.log(now, "keep_clear", state="end", reason=why)

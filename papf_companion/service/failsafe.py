"""What forbids steering, and what follows from it: failsafe episodes and our HOLD. Pure.

Each cycle asks `input_cause` first (the built-in input checks of `SafetyLayer.check_inputs`,
then each of `cause_checks` in order); the cycle then hands the cycle's cause (or '') to
`episode`, which is where a cause becomes a logged episode and a HOLD request. A failsafe HOLD
the vehicle has not answered is suspended while the link is down and withdrawn once its cause
has gone, so it is never delivered late.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from papf_companion.estimation.ownship import OwnShipEstimate
from papf_companion.guidance.commanding import Commander
from papf_companion.guidance.engagement import HOLD, EngagementPolicy
from papf_companion.guidance.outputs import Outbox
from papf_companion.guidance.safety import SafetyLayer
from papf_companion.mavlink.vehicle import VehicleLink
from papf_companion.operator import intent as said
from papf_companion.service.reporting import Reporter
from papf_companion.service.sensing import Sensing
from papf_companion.service.status import ServiceStatus
from papf_companion.service.vehicle_time import VehicleTime

CMD_DO_SET_MODE = 176


@dataclass(frozen=True, slots=True)
class CauseContext:
    """What a failsafe cause check sees each cycle (see Failsafe.cause_checks)."""

    now_s: float
    estimate: OwnShipEstimate
    sensing: Sensing
    """The contact tracker is `sensing.tracker` (tracks predicted with `.tracks(now_s)`)."""


CauseCheck = Callable[[CauseContext], str]
"""A failsafe cause beyond the built-in ones: returns '' or the reason not to steer."""


class Failsafe:
    """The failsafe causes, their episodes and the HOLD they ask for, for one vehicle."""

    def __init__(self, safety: SafetyLayer, link: VehicleLink, engagement: EngagementPolicy,
                 commander: Commander, sensing: Sensing, out: Outbox, status: ServiceStatus,
                 report: Reporter, *, hold_confirm_s: float) -> None:
        self.safety = safety
        self.link = link
        self.engagement = engagement
        self.commander = commander
        self.sensing = sensing
        self.out = out
        self.status = status
        self.report = report
        self.hold_confirm_s = hold_confirm_s
        self.cause_checks: list[CauseCheck] = []
        """Extra failsafe causes, asked in order after the built-in input checks."""
        self._failsafe_hold = ""
        """Our failsafe HOLD, until the vehicle answers it: "sent", or "owed" (the link went
        down with it unanswered: the first cycle with the link back decides)."""

    def input_cause(self, t: VehicleTime, est: OwnShipEstimate | None) -> str:
        """What forbids steering before planning: the built-in checks, then cause_checks."""
        cause = self.safety.check_inputs(
            self.status.link_up, est is not None and est.valid,
            est.position_age_s if est is not None else math.inf,
            est.reason if est is not None else "no position yet",
            silence_s=t.now_s - t.newest_s if t.newest_s is not None else 0.0)
        if cause or est is None:
            return cause
        for check in self.cause_checks:
            cause = check(CauseContext(t.now_s, est, self.sensing))
            if cause:
                return cause
        return ""

    def episode(self, now: float, cause: str, in_guided: bool) -> None:
        """A failsafe cause (or '' for none) this cycle: episodes logged, HOLD asked for."""
        verdict = self.safety.verdict(now, cause, self.status.link_up, in_guided)
        self.status.failsafe = verdict.cause
        if verdict.started:
            action = "hold" if verdict.request_hold else "stop commanding"
            self.status.failsafe_events.append({"t_s": round(now, 3), "reason": verdict.cause,
                                                "action": action})
            self.out.log(now, "failsafe", state="start", reason=verdict.cause, action=action,
                         latched=verdict.latched)
            self.report.intent(now, "failsafe", f"failsafe: {verdict.cause}", severity=4)
        elif verdict.changed:
            self.out.log(now, "failsafe", state="update", reason=verdict.cause)
        if verdict.cleared:
            self.out.log(now, "failsafe", state="clear")
            self.report.intent(now, "failsafe_clear", "failsafe cleared")
        if verdict.request_hold:
            self.request_hold(now, verdict.cause, failsafe=True)
        elif self._failsafe_hold:
            self._settle_failsafe_hold(now, verdict.cause, in_guided)
        if verdict.started:
            self.report.tell(said.FailsafeEnter(verdict.cause), now)
        if verdict.cleared:
            self.report.tell(said.FailsafeClear(), now)

    def request_hold(self, now: float, why: str, *, failsafe: bool = False) -> None:
        if self.commander.target is None or not self.link.connected:
            return
        if self.commander.shadow:
            # decided, not sent: the record says so (a shadow run moves nothing)
            self.out.log(now, "request", mode=HOLD, reason=why, sent=False, shadow=True)
            return
        self.engagement.note_request(HOLD, now)
        self.out.send_all(self.commander.request_hold(now, self.hold_confirm_s))
        self.out.log(now, "request", mode=HOLD, reason=why)
        self._failsafe_hold = "sent" if failsafe else ""

    def _hold_unanswered(self) -> bool:
        w = self.commander.hold
        return w is not None and not w.acked and not w.refused

    def suspend_hold(self, now: float) -> None:
        """The link went down with our failsafe HOLD unanswered: stop re-sending it into a
        dead link (a resend that gets through after the outage would be a HOLD whose cause
        may be gone); the first cycle with the link back withdraws it or asks again."""
        if self._failsafe_hold == "sent" and self._hold_unanswered():
            self.link.cancel_command(CMD_DO_SET_MODE)
            self._failsafe_hold = "owed"
            self.out.log(now, "request", mode=HOLD, state="suspended", reason="link lost")

    def _settle_failsafe_hold(self, now: float, cause: str, in_guided: bool) -> None:
        """A failsafe HOLD of ours still unanswered: withdrawn once its cause has cleared
        (never delivered late); asked for again when the link is back and a cause remains.
        One the vehicle acknowledged stands (under `wait` that is final)."""
        if not self._hold_unanswered():
            self._failsafe_hold = ""
            return
        if not cause:
            self.link.cancel_command(CMD_DO_SET_MODE)
            self.commander.hold = None
            self.engagement.withdraw_request(HOLD)
            self._failsafe_hold = ""
            self.out.log(now, "request", mode=HOLD, state="withdrawn",
                         reason="failsafe cleared")
        elif self._failsafe_hold == "owed" and self.status.link_up and in_guided:
            self.request_hold(now, cause, failsafe=True)

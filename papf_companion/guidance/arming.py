"""Arming under takeover: is the vehicle armable yet, what it said when it refused, and what
to do with the answer to an arm command (retry after a back-off, or hand over).

Pure; reports what changed into the outbox (`arming` events, a console line on giving up).
"""

from __future__ import annotations

from papf_companion.guidance.engagement import EngagementPolicy
from papf_companion.guidance.outputs import Outbox
from papf_companion.mavlink.vehicle import Readiness

READINESS_REPORT_WAIT_S = 5.0
"""Takeover: vehicle seconds after the link comes up to wait for EKF_STATUS_REPORT or the
SYS_STATUS pre-arm bit before asking an autopilot that reports neither."""
ARM_REFUSAL_PREFIXES = ("PreArm:", "Arm:")
"""ArduPilot's STATUSTEXT prefixes for a failed pre-arm check and for a refused arm."""


class ArmingWatch:
    def __init__(self, engagement: EngagementPolicy, out: Outbox) -> None:
        self.engagement = engagement
        self.out = out
        self.link_up_s: float | None = None
        """When the link last came up (vehicle time): the readiness wait runs from here."""
        self._reason: str | None = None
        self._refusals: set[str] = set()
        self.last_refusal = ""

    def vehicle_ready(self, readiness: Readiness, now_s: float) -> bool | None:
        """Whether the vehicle reports itself armable (takeover only; None: it reports
        nothing, so the arm command is the question). A change is logged (`arming`)."""
        if not self.engagement.taking_over:
            return True
        ready, reason = readiness.ready, readiness.reason
        if ready is None and (self.link_up_s is None
                              or now_s - self.link_up_s < READINESS_REPORT_WAIT_S):
            ready, reason = False, "waiting for the vehicle's first readiness report"
        if reason != self._reason:
            self._reason = reason
            state = {True: "ready", False: "not_ready", None: "unknown"}[ready]
            self.out.log(now_s, "arming", state=state, reason=reason)
        return ready

    def on_statustext(self, text: str, now_s: float) -> None:
        """A "PreArm: ..." or "Arm: ..." STATUSTEXT: while taking over, each text once
        (ArduPilot repeats failing pre-arm checks every 30 s)."""
        if not text.startswith(ARM_REFUSAL_PREFIXES):
            return
        self.last_refusal = text
        if self.engagement.taking_over and text not in self._refusals:
            self._refusals.add(text)
            self.out.log(now_s, "arming", state="refused", text=text)

    def on_result(self, accepted: bool, now_s: float) -> None:
        """The answer to an arm command: under takeover a refusal is retried after a
        back-off, and the last one allowed hands arming to the operator."""
        p = self.engagement
        if p.on_arm_result(accepted, now_s):
            last = self.last_refusal
            self.out.log(now_s, "arming", state="gave_up", attempts=p.arm_attempts,
                         last_refusal=last or None)
            self.out.notice(f"takeover: the vehicle refused to arm {p.arm_attempts} times"
                            f"{': ' + last if last else ''}; no more attempts: arm it and "
                            "select GUIDED in the ground station")
        elif not accepted and p.policy == "takeover":
            self.out.log(now_s, "arming", state="retry", attempt=p.arm_attempts,
                         attempts=p.retry.attempts,
                         retry_in_s=round(p.retry.backoff_s(p.arm_attempts), 3))

    def rebase(self, step_s: float) -> None:
        if self.link_up_s is not None:
            self.link_up_s += step_s

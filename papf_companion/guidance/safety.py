"""The safety layer: steer only on fresh data over a live link; otherwise stop and hold.

Each cycle it is told the link state, the own-ship estimate's validity and age, and the
planner's status, and answers whether the service may steer. A failsafe begins when a cause
appears and ends when it clears; each transition is reported once, with its reason, so the
event log shows every episode. HOLD is requested once per episode, only while the vehicle is in
GUIDED (a vehicle the operator is driving in another mode is never touched), and only when the
link can carry it.
"""

from __future__ import annotations

from dataclasses import dataclass

PLANNER_HOLD_STATUSES = ("stalled", "no_safe_command", "inside_obstacle")
SILENCE_GRACE_S = 1.0
"""Extra age allowed while the whole link is silent (see SafetyLayer.check_inputs)."""


@dataclass(frozen=True)
class SafetyVerdict:
    steer: bool
    cause: str = ""  # "" when healthy
    started: bool = False  # a failsafe episode began this cycle
    cleared: bool = False  # an episode ended this cycle
    request_hold: bool = False
    latched: bool = False  # the cause does not clear by itself (planner failure)
    changed: bool = False  # still failing, for another reason now (e.g. stale -> link lost)


class SafetyLayer:
    def __init__(self, hold_on_failsafe: bool = True, max_estimate_age_s: float = 1.0) -> None:
        self.hold_on_failsafe = hold_on_failsafe
        self.max_estimate_age_s = max_estimate_age_s
        self.cause = ""
        self.latched_cause = ""
        self.episodes: list[tuple[float, str]] = []
        self._hold_sent = False

    def check_inputs(self, link_up: bool, estimate_valid: bool, estimate_age_s: float,
                     estimate_reason: str, silence_s: float = 0.0) -> str:
        """The cause that forbids steering before planning, or ''.

        `silence_s`: how long nothing at all has arrived from the vehicle. A position is
        stale when it is older than the limit measured against the vehicle's newest message
        (positions stopped while the rest flows: a GPS fault), or older than the limit plus
        SILENCE_GRACE_S against the running clock (everything stopped). The grace keeps a
        simulator that pauses for a few wall milliseconds at a large speed-up from reading as
        a GPS fault, while a real boat still stops steering within 2 s of total silence and
        the link timeout follows.
        """
        if self.latched_cause:
            return self.latched_cause
        if not link_up:
            return "link lost"
        if not estimate_valid:
            return f"own-ship estimate invalid: {estimate_reason or 'no fix'}"
        age_vs_messages = estimate_age_s - max(0.0, silence_s)
        if (age_vs_messages > self.max_estimate_age_s
                or estimate_age_s > self.max_estimate_age_s + SILENCE_GRACE_S):
            return (f"own-ship position is {estimate_age_s:.1f} s old "
                    f"(limit {self.max_estimate_age_s:g} s)")
        return ""

    def planner_cause(self, status: str, reason: str) -> str:
        """A planner status that must stop the boat; latched until the operator acts."""
        if status in PLANNER_HOLD_STATUSES:
            self.latched_cause = f"planner {status}: {reason}"
            return self.latched_cause
        return ""

    def verdict(self, now_s: float, cause: str, link_up: bool, in_guided: bool) -> SafetyVerdict:
        started = bool(cause) and not self.cause
        cleared = not cause and bool(self.cause)
        changed = bool(cause) and bool(self.cause) and cause != self.cause
        if started:
            self.episodes.append((now_s, cause))
            self._hold_sent = False
        self.cause = cause
        request_hold = False
        if cause and self.hold_on_failsafe and link_up and in_guided and not self._hold_sent:
            request_hold = True
            self._hold_sent = True
        return SafetyVerdict(not cause, cause, started, cleared, request_hold,
                             latched=bool(cause) and cause == self.latched_cause,
                             changed=changed)

    def reset_latch(self) -> None:
        """The operator took control (a mode change of theirs): a new start may follow."""
        self.latched_cause = ""

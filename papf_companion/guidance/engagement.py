"""When the service may steer: the engagement policy, and who changed the mode.

`wait`: steer only while the operator has the vehicle in GUIDED and armed. `takeover`: set
GUIDED (and arm, if configured) once at the start, then behave as `wait`. Under both, a mode
change the service did not ask for is the operator's: steering stops at once and the service
never switches back by itself; it resumes only when the operator selects GUIDED again. The one
exception is the service's own failsafe HOLD: under `takeover`, once the cause has cleared and
no operator has touched the mode since, the service takes GUIDED back (that HOLD was its own
decision, not the operator's). This is what ArduPilot users expect of a companion: the ground
station always wins.
"""

from __future__ import annotations

from dataclasses import dataclass

GUIDED = "GUIDED"
HOLD = "HOLD"
BOOTING = "INITIALISING"
OWN_REQUEST_WINDOW_S = 10.0
"""A mode change within this long of our own request for that mode counts as ours."""


@dataclass(frozen=True)
class Engagement:
    steer: bool
    request_mode: str | None = None  # a mode to ask for now (takeover only)
    request_arm: bool = False
    reason: str = ""


class EngagementPolicy:
    """Pure: fed the vehicle's mode/armed state and our own requests, says whether to steer."""

    def __init__(self, policy: str, arm: bool = True) -> None:
        if policy not in ("wait", "takeover"):
            raise ValueError(f"engagement policy must be wait or takeover, got {policy!r}")
        self.policy = policy
        self.arm = arm
        self._requested: dict[str, float] = {}
        self._took_over = False
        self._operator_override = False
        self._own_hold = False
        self._pending_mode_s: float | None = None
        self._pending_arm_s: float | None = None
        self._ever_armed = False

    # --- what happened -------------------------------------------------------------------
    def note_request(self, mode: str, now_s: float) -> None:
        """We asked the vehicle for `mode` (so its change to it is ours)."""
        self._requested[mode] = now_s
        if mode == HOLD:
            self._own_hold = True

    def on_mode_changed(self, old: str | None, new: str, now_s: float) -> bool:
        """Returns True when the change was the operator's (not ours)."""
        asked = self._requested.get(new)
        ours = asked is not None and now_s - asked <= OWN_REQUEST_WINDOW_S
        if old is None or old == BOOTING:  # the starting state, and the end of the boot, are
            return False                  # the vehicle's own doing, nobody's decision
        if not ours:
            self._operator_override = True
            self._own_hold = False
        return not ours

    def on_armed_changed(self, armed: bool, now_s: float) -> bool:
        """Returns True when a disarm was the operator's (we never disarm): that is final
        until the operator arms and selects GUIDED again, and we never re-arm."""
        if armed:
            self._ever_armed = True
            return False
        if not self._ever_armed:
            return False  # the starting state, not a decision
        self._operator_override = True
        self._own_hold = False
        return True

    @property
    def operator_override(self) -> bool:
        return self._operator_override

    # --- what to do ----------------------------------------------------------------------
    def decide(self, mode: str | None, armed: bool | None, now_s: float,
               ready: bool, failsafe: bool) -> Engagement:
        """`ready`: a fresh estimate and goals exist; `failsafe`: the safety layer holds."""
        if mode is None or armed is None:
            return Engagement(False, reason="vehicle state unknown")
        if mode == GUIDED and armed:
            if failsafe:
                return Engagement(False, reason="failsafe")
            self._pending_mode_s = self._pending_arm_s = None
            return Engagement(True, reason="GUIDED and armed")
        if self.policy == "wait" or self._operator_override or failsafe or not ready:
            why = (f"waiting for the operator: mode {mode}, "
                   f"{'armed' if armed else 'disarmed'}")
            return Engagement(False, reason=why)
        if self._took_over and not self._own_hold:
            return Engagement(False, reason="already took over once")
        # takeover: ask (again every few seconds until it happens)
        request_mode = None
        request_arm = False
        if mode != GUIDED and (self._pending_mode_s is None or now_s - self._pending_mode_s > 3):
            request_mode, self._pending_mode_s = GUIDED, now_s
        if mode == GUIDED and not armed and self.arm and not self._ever_armed and (
                self._pending_arm_s is None or now_s - self._pending_arm_s > 3):
            request_arm, self._pending_arm_s = True, now_s
        if mode == GUIDED:
            self._took_over = True
            self._own_hold = False
        return Engagement(False, request_mode, request_arm, reason="taking over")

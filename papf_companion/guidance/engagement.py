"""When the service may steer: the engagement policy, and who changed the mode.

`wait`: steer only while the operator has the vehicle in GUIDED and armed. `takeover`: set
GUIDED (and arm, if configured) once at the start, then behave as `wait`. The takeover waits
until the vehicle reports itself armable (a boat's autopilot is often still booting when the
companion starts, and an arm refused then is no answer for later); an arm it refuses all the
same is retried with a doubling back-off a bounded number of times, then left to the operator:
a cause the vehicle's own reports do not show needs a person, and a boat that arms itself long
after start surprises everyone near it. Under both, a mode change the service did not ask for
is the operator's: steering stops at once and the service never switches back by itself; it
resumes only when the operator selects GUIDED again. The one exception is the service's own
failsafe HOLD: under `takeover`, once the cause has cleared and no operator has touched the
mode since, the service takes GUIDED back (that HOLD was its own decision, not the
operator's). This is what ArduPilot users expect of a companion: the ground station always
wins.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

GUIDED = "GUIDED"
HOLD = "HOLD"
BOOTING = "INITIALISING"
OWN_REQUEST_WINDOW_S = 10.0
"""A mode change within this long of our own request for that mode counts as ours."""
MODE_REQUEST_REPEAT_S = 3.0
"""Under takeover, GUIDED is asked for again after this long without the change."""


@dataclass(frozen=True)
class Engagement:
    steer: bool
    request_mode: str | None = None  # a mode to ask for now (takeover only)
    request_arm: bool = False
    reason: str = ""
    arm_attempt: int = 0
    """With request_arm: which attempt this is (1 = the first)."""


@dataclass(frozen=True)
class ArmRetry:
    """How often, and how patiently, takeover asks a vehicle that refuses to arm."""

    attempts: int = 5
    first_backoff_s: float = 2.0
    max_backoff_s: float = 30.0

    def backoff_s(self, attempts_made: int) -> float:
        """Vehicle seconds to wait after the `attempts_made`-th refusal."""
        return min(self.first_backoff_s * 2.0 ** max(0, attempts_made - 1), self.max_backoff_s)


class EngagementPolicy:
    """Pure: fed the vehicle's mode/armed state and our own requests, says whether to steer."""

    def __init__(self, policy: str, arm: bool = True, retry: ArmRetry | None = None) -> None:
        if policy not in ("wait", "takeover"):
            raise ValueError(f"engagement policy must be wait or takeover, got {policy!r}")
        self.policy = policy
        self.arm = arm
        self.retry = retry if retry is not None else ArmRetry()
        if self.retry.attempts < 1:
            raise ValueError(f"arm attempts must be >= 1, got {self.retry.attempts!r}")
        self.arm_attempts = 0
        """Arm commands sent under takeover (each refusal counts towards the limit)."""
        self._arm_in_flight = False
        self._arm_next_s = -math.inf
        self.gave_up = False
        """Takeover stopped asking the vehicle to arm (it refused `retry.attempts` times)."""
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

    def withdraw_request(self, mode: str) -> None:
        """A request of ours for `mode` was withdrawn before the vehicle acted on it (its
        cause cleared): a later change to it is no longer ours, and a HOLD withdrawn is
        not ours to take GUIDED back from."""
        self._requested.pop(mode, None)
        if mode == HOLD:
            self._own_hold = False

    def on_vehicle_restart(self, now_s: float) -> None:
        """The autopilot restarted: what we had asked of the old boot is void, and it comes
        up disarmed by nobody's decision. Under takeover the start-up procedure runs again
        (wait until armable, GUIDED, arm); an operator's earlier override still stands."""
        self._requested.clear()
        self._pending_mode_s = self._pending_arm_s = None
        self._arm_in_flight = False
        self._arm_next_s = -math.inf
        self.arm_attempts = 0
        self.gave_up = False
        self._took_over = False
        self._own_hold = False
        self._ever_armed = False

    def on_mode_changed(self, old: str | None, new: str, now_s: float) -> bool:
        """Returns True when the change was the operator's (not ours)."""
        asked = self._requested.get(new)
        ours = asked is not None and now_s - asked <= OWN_REQUEST_WINDOW_S
        if old is None or old == BOOTING or new == BOOTING:  # the starting state, the end of
            return False  # the boot and a restart are the vehicle's own doing, nobody's
        if not ours:
            self._operator_override = True
            self._own_hold = False
        if new == GUIDED:
            self._requested.pop(HOLD, None)  # a HOLD of ours is over once GUIDED is back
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

    def rebase(self, step_s: float) -> None:
        """The vehicle clock stepped (first sync, a reboot): move our times with it, or a
        step back would hold off every request for as long as the step."""
        self._requested = {mode: t + step_s for mode, t in self._requested.items()}
        if self._pending_mode_s is not None:
            self._pending_mode_s += step_s
        self._arm_next_s += step_s

    def on_arm_result(self, accepted: bool, now_s: float) -> bool:
        """Our arm command was answered (or timed out). Returns True when this refusal was
        the last one allowed: takeover gives up arming and waits for the operator."""
        if not self._arm_in_flight:
            return False
        self._arm_in_flight = False
        # accepted: the heartbeat should show armed soon; if it does not, ask again later
        self._arm_next_s = now_s + self.retry.backoff_s(self.arm_attempts)
        if accepted or self.arm_attempts < self.retry.attempts:
            return False
        self.gave_up = True
        return True

    def _hold_pending(self, now_s: float) -> bool:
        """We asked for HOLD lately and have not seen GUIDED come back since."""
        asked = self._requested.get(HOLD)
        return asked is not None and now_s - asked <= OWN_REQUEST_WINDOW_S

    @property
    def operator_override(self) -> bool:
        return self._operator_override

    @property
    def taking_over(self) -> bool:
        """Takeover still has GUIDED to select or the vehicle to arm."""
        return (self.policy == "takeover" and not self._operator_override and not self.gave_up
                and (not self._took_over or self._own_hold))

    # --- what to do ----------------------------------------------------------------------
    def decide(self, mode: str | None, armed: bool | None, now_s: float,
               ready: bool, failsafe: bool, vehicle_ready: bool | None = True) -> Engagement:
        """`ready`: a fresh estimate and goals exist; `failsafe`: the safety layer holds;
        `vehicle_ready`: the vehicle reports itself armable (None: it does not say, so
        takeover asks and goes by the answers)."""
        if mode is None or armed is None:
            return Engagement(False, reason="vehicle state unknown")
        if mode == GUIDED and armed:
            if failsafe:
                return Engagement(False, reason="failsafe")
            self._pending_mode_s = None
            if self.policy == "takeover":
                self._took_over = True
                if not self._hold_pending(now_s):
                    # not while a HOLD of ours is on its way: this GUIDED may be the last
                    # heartbeat before it, and that HOLD is ours to take GUIDED back from
                    self._own_hold = False
            return Engagement(True, reason="GUIDED and armed")
        if self.policy == "wait" or self._operator_override or failsafe or not ready:
            why = (f"waiting for the operator: mode {mode}, "
                   f"{'armed' if armed else 'disarmed'}")
            return Engagement(False, reason=why)
        if self._took_over and not self._own_hold:
            return Engagement(False, reason="already took over once")
        need_arm = not armed and self.arm and not self._ever_armed
        if need_arm and self.gave_up:
            return Engagement(False, reason=f"the vehicle refused to arm {self.arm_attempts} "
                                            "times: waiting for the operator")
        if vehicle_ready is False:
            return Engagement(False, reason="waiting for the vehicle to be armable")
        # takeover: ask for GUIDED (again every few seconds until it happens), then arm
        request_mode = None
        request_arm = False
        if mode != GUIDED and (self._pending_mode_s is None
                               or now_s - self._pending_mode_s > MODE_REQUEST_REPEAT_S):
            request_mode, self._pending_mode_s = GUIDED, now_s
        if mode == GUIDED and need_arm and not self._arm_in_flight \
                and now_s >= self._arm_next_s:
            request_arm = True
            self._arm_in_flight = True
            self.arm_attempts += 1
        if mode == GUIDED and not need_arm:
            # nothing left to do (arming is not ours): the takeover is complete
            self._took_over = True
            self._own_hold = False
        return Engagement(False, request_mode, request_arm, reason="taking over",
                          arm_attempt=self.arm_attempts if request_arm else 0)

"""One guidance cycle: estimate, may we steer, what forbids it, plan, command. Pure.

Run once per period by the core (GuidanceCore.cycle). The decisions are made by the typed
pieces it is given; this module only orders them and reports what they decided:

    Sensing.estimate -> input cause (SafetyLayer.check_inputs, then `cause_checks`)
    -> EngagementPolicy.decide (ArmingWatch: is the vehicle armable) -> requests
    -> keep-up gap cause -> Steering.step -> reached / planner cause -> Commander.steer

Failsafe episodes go through `safety()`, which is where a cause becomes a HOLD request.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from papf_companion.estimation.ownship import OwnShipEstimate
from papf_companion.guidance.arming import ArmingWatch
from papf_companion.guidance.commanding import Commander
from papf_companion.guidance.engagement import GUIDED, HOLD, Engagement, EngagementPolicy
from papf_companion.guidance.goals import GoalKeeper
from papf_companion.guidance.keep_clear import KeepClear, short_cause
from papf_companion.guidance.outputs import Intent, Outbox
from papf_companion.guidance.safety import PLANNER_HOLD_STATUSES, SafetyLayer
from papf_companion.guidance.steering import PlanStep, Steering
from papf_companion.mavlink.vehicle import VehicleLink
from papf_companion.operator import intent as said
from papf_companion.planning import PlannerOutput, Status
from papf_companion.service.keepup import Behind, KeepUp
from papf_companion.service.operator_view import OperatorView
from papf_companion.service.records import plan_record
from papf_companion.service.sensing import Sensing
from papf_companion.service.status import ServiceStatus
from papf_companion.service.vehicle_params import VehicleParams

CMD_DO_SET_MODE = 176
BEHIND_EVENTS_LOGGED = 20
"""`behind` events logged one by one; after that every 100th (all are counted)."""


@dataclass(frozen=True, slots=True)
class VehicleTime:
    """When an input happens, on the vehicle's clock (the shell's VehicleClock).

    `now_s`: vehicle time now; `newest_s`: the newest timestamp the vehicle sent (None before
    the first; samples without their own stamp are dated by it, and the silence since it
    ages the estimate); `lag_s`: how far the newest message's stamp lay behind the clock.
    """

    now_s: float
    newest_s: float | None = None
    lag_s: float = 0.0
    sample_s: float | None = None
    """The message's own time as the clock judged it (unwrapped), if it carried one."""
    sample_rejected: bool = False
    """The message's own time is off the vehicle's stream: its samples are not used."""


@dataclass(frozen=True, slots=True)
class CauseContext:
    """What a failsafe cause check sees each cycle (see GuidanceCycle.cause_checks)."""

    now_s: float
    estimate: OwnShipEstimate
    sensing: Sensing
    """The contact tracker is `sensing.tracker` (tracks predicted with `.tracks(now_s)`)."""


CauseCheck = Callable[[CauseContext], str]
"""A failsafe cause beyond the built-in ones: returns '' or the reason not to steer."""


@dataclass
class Pieces:
    """The typed pieces a cycle is made of (all owned by the core)."""

    link: VehicleLink
    sensing: Sensing
    engagement: EngagementPolicy
    arming: ArmingWatch
    safety: SafetyLayer
    params: VehicleParams
    keepup: KeepUp
    goals: GoalKeeper
    steering: Steering
    commander: Commander


class GuidanceCycle:
    def __init__(self, p: Pieces, out: Outbox, status: ServiceStatus, *,
                 at_last_goal_hold: bool, estimate_every_s: float,
                 hold_confirm_s: float, on_finished: Callable[[float], None],
                 keep_clear: KeepClear | None = None) -> None:
        self.p = p
        self.out = out
        self.status = status
        self.at_last_goal_hold = at_last_goal_hold
        self.estimate_every_s = estimate_every_s
        self.hold_confirm_s = hold_confirm_s
        self.on_finished = on_finished
        """Called at the vehicle time the last goal is reached (the core leaves if asked)."""
        self.keep_clear = keep_clear or KeepClear(0.0, 0.0, 0.0)
        """Before a planner HOLD with a vessel closing: keep clear first (0 s: hold at once)."""
        self.cause_checks: list[CauseCheck] = []
        """Extra failsafe causes, asked in order after the built-in input checks."""
        self.on_target: Callable[[float, float], None] | None = None
        """Told (heading_enu_rad, now_s) of each target sent (the override detector)."""
        self.has_steered = False
        """We have commanded this vehicle since the operator last took it (HOLD is ours to
        ask for only then)."""
        self._behind_count = 0
        self._last_estimate_log_s = -math.inf
        self.view: OperatorView | None = None
        """Where state changes become STATUSTEXT / NAMED_VALUE_FLOAT (set by the core)."""
        self._planned: Any = None
        self._encounters: Any = ()
        self._keep_clear_contacts: tuple[str, ...] = ()
        self._failsafe_hold = ""
        """Our failsafe HOLD, until the vehicle answers it: "sent", or "owed" (the link went
        down with it unanswered: the first cycle with the link back decides)."""

    def rebase(self, step_s: float) -> None:
        self._last_estimate_log_s += step_s

    def run(self, t: VehicleTime, link_up: bool, position_lag_s: float) -> None:
        p, st, now = self.p, self.status, t.now_s
        was_engaged = st.engaged
        st.cycles += 1
        st.t_s = now
        st.link_up = link_up
        st.mode = p.link.mode_name
        st.armed = p.link.armed
        est = p.sensing.estimate(now)
        p.sensing.expire(now)
        if est is not None:
            st.x_m, st.y_m, st.speed_mps = est.x_m, est.y_m, est.speed_mps
        sent_before = p.keepup.targets_sent
        self._planned, self._encounters = None, ()
        try:
            self._decide_and_steer(t, est, position_lag_s)
        finally:
            if p.keepup.targets_sent == sent_before:
                p.keepup.steering_stopped()
            if st.engaged != was_engaged:
                self.intent(now, "engaged" if st.engaged else "disengaged",
                            "guiding" if st.engaged else "not guiding")
                if st.engaged:
                    self.tell(said.Engaged(st.goal_index + 1, st.goals_total,
                                           "SHADOW" if p.commander.shadow else GUIDED), now)
            if self.view is not None:
                self.view.cycle(now, self._planned, self._encounters)
            # Logging waits until the target has gone: it is not on the latency path.
            self.out.flush_deferred()
            self._log_estimate(now, est)
            self.out.cycled = True

    def _input_cause(self, t: VehicleTime, est: OwnShipEstimate | None) -> str:
        """What forbids steering before planning: the built-in checks, then cause_checks."""
        cause = self.p.safety.check_inputs(
            self.status.link_up, est is not None and est.valid,
            est.position_age_s if est is not None else math.inf,
            est.reason if est is not None else "no position yet",
            silence_s=t.now_s - t.newest_s if t.newest_s is not None else 0.0)
        if cause or est is None:
            return cause
        for check in self.cause_checks:
            cause = check(CauseContext(t.now_s, est, self.p.sensing))
            if cause:
                return cause
        return ""

    def _decide_and_steer(self, t: VehicleTime, est: OwnShipEstimate | None,
                          position_lag_s: float) -> None:
        p, st, now = self.p, self.status, t.now_s
        cause = self._input_cause(t, est)
        in_guided = st.mode == GUIDED
        # HOLD is ours to ask for only while we are the ones steering this vehicle: a vehicle
        # found in GUIDED when we start, before we ever commanded it, is left alone.
        ours = in_guided and self.has_steered
        goal = p.goals.current
        wp_speed = p.params.wp_speed_mps(now)
        ready = not cause and goal is not None and wp_speed is not None
        vehicle_ready = (p.arming.vehicle_ready(p.link.readiness(), now)
                         if p.engagement.taking_over else True)
        decision = p.engagement.decide(st.mode, st.armed, now, ready,
                                       failsafe=bool(p.safety.cause),
                                       vehicle_ready=vehicle_ready)
        if p.commander.shadow:
            # Shadow: plan while armed, in whatever mode a person or the autopilot drives
            # (nothing is sent: Commander drops it), never ask for a mode or arm.
            decision = Engagement(st.mode is not None and bool(st.armed), reason="shadow")
        if p.commander.target is not None:
            if decision.request_mode:
                p.engagement.note_request(decision.request_mode, now)
                self.out.send_all(p.commander.request_mode(decision.request_mode, now))
                self.out.log(now, "request", mode=decision.request_mode,
                             reason=decision.reason)
            if decision.request_arm:
                self.out.send_all(p.commander.request_arm(now))
                self.out.log(now, "request", arm=True, reason=decision.reason,
                             attempt=decision.arm_attempt, attempts=p.engagement.retry.attempts)
        if not decision.steer or goal is None or st.finished or wp_speed is None:
            self._keep_clear_end(now, "steering stopped")
            st.engaged = False
            # A cause that appears while not steering is still an episode worth reporting,
            # but a vehicle outside GUIDED is the operator's: never ask it for HOLD.
            self.safety(now, cause if (in_guided and st.armed) else "", ours)
            p.steering.reset_reference()
            return
        if not cause:
            cause = p.keepup.gap_cause(now, p.params.guid_timeout_s())
        if cause:
            self._keep_clear_end(now, cause)  # data or link: no manoeuvre on it, hold now
            st.engaged = False
            self.safety(now, cause, ours)
            p.steering.reset_reference()
            return
        assert est is not None
        self._behind(p.keepup.cycle(max(est.position_age_s, position_lag_s)), now)
        contacts = p.sensing.contacts(now)
        st.contacts = len(contacts)
        step = p.steering.step(est, goal, contacts)
        out = step.output
        self._planned, self._encounters = out, step.encounters
        self.out.defer(now, "plan", **plan_record(out, est.x_m, est.y_m, step.encounters),
                       hull_clearance_m=_metres(step.hull_clearance_m))
        st.planner_status = out.status.value
        if out.status is Status.REACHED:
            self._keep_clear_end(now, "goal reached")
            self._goal_reached(now)
            return
        reason = out.reason
        if out.status.value in PLANNER_HOLD_STATUSES and not out.bad_input:
            kept = self._keep_clear(now, out, step, est, wp_speed, in_guided)
            if kept is None:
                return  # manoeuvring clear of a closing vessel this cycle
            reason = kept
        else:
            self._keep_clear_end(now, "the planner steers again")
        planner_cause = p.safety.planner_cause(out.status.value, reason)
        if planner_cause:
            st.engaged = False
            self.safety(now, planner_cause, ours or in_guided)
            return
        self.safety(now, "", in_guided)
        st.engaged = True
        self.has_steered = True
        self.out.send_all(p.commander.steer(out.heading_enu_rad, out.speed_mps, wp_speed, now))
        if self.on_target is not None and not p.commander.shadow:
            self.on_target(out.heading_enu_rad, now)
        self._behind(p.keepup.target_sent(now), now)

    def _keep_clear(self, now: float, out: PlannerOutput, step: PlanStep,
                    est: OwnShipEstimate, wp_speed: float, in_guided: bool) -> str | None:
        """A planner HOLD: with a vessel closing, steer clear of it (None); else the HOLD's
        reason (with what was done first, if anything)."""
        p, kc = self.p, self.keep_clear
        was_active = kc.active
        x, y = (step.own.x_m, step.own.y_m) if step.own is not None else (est.x_m, est.y_m)
        k = kc.step(now, out.status.value, out.reason, x, y, est.heading_enu_rad,
                    est.speed_mps, step.traffic, step.chart)
        if k.hold:
            if was_active:
                self.out.log(now, "keep_clear", state="end", reason=k.reason,
                             kept_s=round(k.kept_s, 1))
            return k.reason
        fields = {"reason": k.reason, "contacts": list(k.contacts),
                  "heading_deg": round(math.degrees(k.heading_enu_rad), 1),
                  "speed_mps": round(k.speed_mps, 2), "kept_s": round(k.kept_s, 1)}
        if k.started:
            self.out.log(now, "keep_clear", state="start", status=out.status.value,
                         cause=out.reason, **fields)
            self.out.notice(k.reason)
            self.intent(now, "keep_clear", k.reason, severity=4)
            nearest = k.contacts[0] if k.contacts else ""
            if step.traffic is not None:
                near = {c.contact_id: math.hypot(c.x_m - x, c.y_m - y)
                        for c in step.traffic.contacts if c.contact_id in k.contacts}
                nearest = min(near, key=near.__getitem__) if near else nearest
                self.tell(said.KeepingClear(short_cause(out.status.value), nearest,
                                            near.get(nearest)), now)
        elif k.contacts != self._keep_clear_contacts:
            self.out.log(now, "keep_clear", state="update", **fields)
        self._keep_clear_contacts = k.contacts
        self.safety(now, "", in_guided)
        self.status.engaged = True
        self.has_steered = True
        self.out.send_all(p.commander.steer(k.heading_enu_rad, k.speed_mps, wp_speed, now))
        p.steering.commanded(k.heading_enu_rad, k.speed_mps)
        if self.on_target is not None and not p.commander.shadow:
            self.on_target(k.heading_enu_rad, now)
        self._behind(p.keepup.target_sent(now), now)
        return None

    def _keep_clear_end(self, now: float, why: str) -> None:
        """A keep-clear episode ends without a planner HOLD (the planner steers again, or a
        data or link failure holds at once)."""
        if self.keep_clear.active:
            self.keep_clear.reset()
            self._keep_clear_contacts = ()
            self.out.log(now, "keep_clear", state="end", reason=why)

    def _goal_reached(self, now: float) -> None:
        queue = self.p.goals.queue
        assert queue is not None
        idx = queue.index
        nxt = queue.mark_reached(now)
        st = self.status
        st.goals_reached = len(queue.reached_at_s)
        st.goal_index = queue.index
        self.p.steering.reset_memory()
        self.out.log(now, "goal", index=idx, state="reached",
                     next=None if nxt is None else {"x_m": nxt.x_m, "y_m": nxt.y_m})
        self.intent(now, "goal_reached", f"goal {idx + 1} reached", value=float(idx))
        if nxt is None:
            st.finished = True
            st.engaged = False
            self.has_steered = False
            self.out.log(now, "finished", goals_reached=st.goals_reached)
            self.intent(now, "finished", f"all {st.goals_reached} goals reached")
            if self.at_last_goal_hold:
                self.request_hold(now, "last goal reached")
        self.tell(said.GoalReached(idx + 1, len(queue.goals)), now)
        if nxt is None:
            self.on_finished(now)

    def safety(self, now: float, cause: str, in_guided: bool) -> None:
        """A failsafe cause (or '' for none) this cycle: episodes logged, HOLD asked for."""
        verdict = self.p.safety.verdict(now, cause, self.status.link_up, in_guided)
        self.status.failsafe = verdict.cause
        if verdict.started:
            action = "hold" if verdict.request_hold else "stop commanding"
            self.status.failsafe_events.append({"t_s": round(now, 3), "reason": verdict.cause,
                                                "action": action})
            self.out.log(now, "failsafe", state="start", reason=verdict.cause, action=action,
                         latched=verdict.latched)
            self.intent(now, "failsafe", f"failsafe: {verdict.cause}", severity=4)
        elif verdict.changed:
            self.out.log(now, "failsafe", state="update", reason=verdict.cause)
        if verdict.cleared:
            self.out.log(now, "failsafe", state="clear")
            self.intent(now, "failsafe_clear", "failsafe cleared")
        if verdict.request_hold:
            self.request_hold(now, verdict.cause, failsafe=True)
        elif self._failsafe_hold:
            self._settle_failsafe_hold(now, verdict.cause, in_guided)
        if verdict.started:
            self.tell(said.FailsafeEnter(verdict.cause), now)
        if verdict.cleared:
            self.tell(said.FailsafeClear(), now)

    def request_hold(self, now: float, why: str, *, failsafe: bool = False) -> None:
        p = self.p
        if p.commander.target is None or not p.link.connected:
            return
        p.engagement.note_request(HOLD, now)
        self.out.send_all(p.commander.request_hold(now, self.hold_confirm_s))
        self.out.log(now, "request", mode=HOLD, reason=why)
        self._failsafe_hold = "sent" if failsafe else ""

    def _hold_unanswered(self) -> bool:
        w = self.p.commander.hold
        return w is not None and not w.acked and not w.refused

    def suspend_hold(self, now: float) -> None:
        """The link went down with our failsafe HOLD unanswered: stop re-sending it into a
        dead link (a resend that gets through after the outage would be a HOLD whose cause
        may be gone); the first cycle with the link back withdraws it or asks again."""
        if self._failsafe_hold == "sent" and self._hold_unanswered():
            self.p.link.cancel_command(CMD_DO_SET_MODE)
            self._failsafe_hold = "owed"
            self.out.log(now, "request", mode=HOLD, state="suspended", reason="link lost")

    def _settle_failsafe_hold(self, now: float, cause: str, in_guided: bool) -> None:
        """A failsafe HOLD of ours still unanswered: withdrawn once its cause has cleared
        (never delivered late); asked for again when the link is back and a cause remains.
        One the vehicle acknowledged stands (under `wait` that is final)."""
        if not self._hold_unanswered():
            self._failsafe_hold = ""
            return
        p = self.p
        if not cause:
            p.link.cancel_command(CMD_DO_SET_MODE)
            p.commander.hold = None
            p.engagement.withdraw_request(HOLD)
            self._failsafe_hold = ""
            self.out.log(now, "request", mode=HOLD, state="withdrawn",
                         reason="failsafe cleared")
        elif self._failsafe_hold == "owed" and self.status.link_up and in_guided:
            self.request_hold(now, cause, failsafe=True)

    def intent(self, now: float, kind: str, text: str, severity: int = 6,
               value: float | None = None) -> None:
        """Operator intent: the one place state changes become words for a person."""
        self.out.intent(Intent(now, kind, text, severity, value))

    def tell(self, event: said.IntentEvent, now: float) -> None:
        """A typed state change for the ground station (STATUSTEXT, rate-limited)."""
        if self.view is not None:
            self.view.event(event, now)

    def _behind(self, behind: Behind | None, now: float) -> None:
        """Log a keep-up figure past its limit (the first ones, then every 100th)."""
        if behind is None:
            return
        self._behind_count += 1
        n = self._behind_count
        self.tell(said.Behind(f"{behind.what.replace('_', ' ')} over {behind.limit_s:g} s"), now)
        if n <= BEHIND_EVENTS_LOGGED or n % 100 == 0:
            self.out.defer(now, "behind", what=behind.what, value_s=round(behind.value_s, 3),
                           limit_s=behind.limit_s, count=n)

    def _log_estimate(self, now: float, est: OwnShipEstimate | None) -> None:
        if est is None or now - self._last_estimate_log_s < self.estimate_every_s:
            return
        self._last_estimate_log_s = now
        frame = self.p.sensing.frame
        assert frame is not None
        lat, lon = frame.to_geodetic(est.x_m, est.y_m)
        self.out.log(now, "estimate", x_m=round(est.x_m, 3), y_m=round(est.y_m, 3),
                     lat_deg=round(lat, 8), lon_deg=round(lon, 8),
                     heading_deg=round(math.degrees(est.heading_enu_rad), 2),
                     speed_mps=round(est.speed_mps, 3), pos_std_m=round(est.pos_std_m, 3),
                     position_age_s=round(est.position_age_s, 3), valid=est.valid,
                     reason=est.reason)


def _metres(value: float | None) -> float | None:
    """A distance for a record: cm, and None for none or infinite (JSON has no inf)."""
    return None if value is None or value == float("inf") else round(value, 2)

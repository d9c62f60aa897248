"""One guidance cycle: estimate, may we steer, what forbids it, plan, command. Pure.

Run once per period by the core (GuidanceCore.cycle). The decisions are made by the typed
pieces it is given; this module only orders them and steers on what they decided:

    Sensing.estimate -> input cause (Failsafe.input_cause: SafetyLayer.check_inputs, then
    `cause_checks`) -> EngagementPolicy.decide (ArmingWatch: is the vehicle armable)
    -> requests -> keep-up gap cause -> Steering.step -> reached / planner cause
    (a planner HOLD with a vessel closing: KeepClearEpisode first) -> Commander.steer

The HOLD at the last goal is asked the same question: with a vessel closing the goal is
reached but not yet finished; the cycles that follow steer the second episode's course (the
planner still runs, on the last goal, for the picture) until it holds.

A cause becomes a failsafe episode and a HOLD request in `Failsafe.episode`
(service.failsafe); what is told and logged about it, in `Reporter` (service.reporting).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from papf_companion.estimation.ownship import OwnShipEstimate
from papf_companion.guidance.arming import ArmingWatch
from papf_companion.guidance.commanding import Commander
from papf_companion.guidance.engagement import GUIDED, Engagement, EngagementPolicy
from papf_companion.guidance.goals import GoalKeeper, GoalQueue
from papf_companion.guidance.keep_clear import KeepClearStep
from papf_companion.guidance.outputs import Outbox
from papf_companion.guidance.safety import PLANNER_HOLD_STATUSES, SafetyLayer
from papf_companion.guidance.steering import PlanStep, Steering
from papf_companion.mavlink.vehicle import VehicleLink
from papf_companion.operator import intent as said
from papf_companion.planning import Goal, Status
from papf_companion.service.failsafe import CauseCheck, Failsafe
from papf_companion.service.keep_clear_episode import KeepClearEpisode
from papf_companion.service.keepup import KeepUp
from papf_companion.service.records import plan_record
from papf_companion.service.reporting import Reporter
from papf_companion.service.sensing import Sensing
from papf_companion.service.status import ServiceStatus
from papf_companion.service.vehicle_params import VehicleParams
from papf_companion.service.vehicle_time import VehicleTime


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
    def __init__(self, p: Pieces, out: Outbox, status: ServiceStatus, report: Reporter,
                 failsafe: Failsafe, keep_clear: KeepClearEpisode,
                 goal_clear: KeepClearEpisode, *,
                 at_last_goal_hold: bool, on_finished: Callable[[float], None]) -> None:
        self.p = p
        self.out = out
        self.status = status
        self.report = report
        self.failsafe = failsafe
        self.keep_clear = keep_clear
        """Before a planner HOLD with a vessel closing: keep clear first (0 s: hold at once)."""
        self.goal_clear = goal_clear
        """Before the HOLD at the last goal with a vessel closing: the same, its own bound."""
        self._finishing: tuple[GoalQueue, Goal] | None = None
        """The last goal, reached, while keeping clear before its HOLD (and its queue)."""
        self.at_last_goal_hold = at_last_goal_hold
        self.on_finished = on_finished
        """Called at the vehicle time the voyage finishes: the last goal reached and any
        keep-clear before its HOLD done (the core leaves if asked)."""
        self.on_target: Callable[[float, float], None] | None = None
        """Told (heading_enu_rad, now_s) of each target sent (the override detector)."""
        self.has_steered = False
        """We have commanded this vehicle since the operator last took it (HOLD is ours to
        ask for only then)."""
        self._step: PlanStep | None = None
        """This cycle's planner step, for the operator view (None: no step this cycle)."""

    @property
    def cause_checks(self) -> list[CauseCheck]:
        """Extra failsafe causes, asked in order after the built-in input checks."""
        return self.failsafe.cause_checks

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
        self._step = None
        try:
            self._decide_and_steer(t, est, position_lag_s)
        finally:
            if p.keepup.targets_sent == sent_before:
                p.keepup.steering_stopped()
            if st.engaged != was_engaged:
                self.report.intent(now, "engaged" if st.engaged else "disengaged",
                                   "guiding" if st.engaged else "not guiding")
                if st.engaged:
                    self.report.tell(said.Engaged(st.goal_index + 1, st.goals_total,
                                                  "SHADOW" if p.commander.shadow else GUIDED),
                                     now)
            if self.report.view is not None:
                step = self._step
                self.report.view.cycle(now, step.output if step is not None else None,
                                       step.encounters if step is not None else ())
            # Logging waits until the target has gone: it is not on the latency path.
            self.out.flush_deferred()
            self.report.log_estimate(now, est, p.sensing.frame)
            self.out.cycled = True

    def _decide_and_steer(self, t: VehicleTime, est: OwnShipEstimate | None,
                          position_lag_s: float) -> None:
        p, st, now = self.p, self.status, t.now_s
        cause = self.failsafe.input_cause(t, est)
        in_guided = st.mode == GUIDED
        # HOLD is ours to ask for only while we are the ones steering this vehicle: a vehicle
        # found in GUIDED when we start, before we ever commanded it, is left alone.
        ours = in_guided and self.has_steered
        goal = p.goals.current
        if goal is None:
            goal = self._finishing_goal(now)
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
            self._requests(decision, now)
        if not decision.steer or goal is None or st.finished or wp_speed is None:
            self.keep_clear.end(now, "steering stopped")
            if self._finishing is not None and not (in_guided and st.armed):
                # the operator took the boat while we kept clear at the last goal: it is
                # theirs now, and the goals are done
                self.goal_clear.end(now, f"steering stopped: mode {st.mode}")
                self._finish(now, "", taken=True)
            st.engaged = False
            # A cause that appears while not steering is still an episode worth reporting,
            # but a vehicle outside GUIDED is the operator's: never ask it for HOLD.
            self.failsafe.episode(now, cause if (in_guided and st.armed) else "", ours)
            p.steering.reset_reference()
            return
        if not cause:
            cause = p.keepup.gap_cause(now, p.params.guid_timeout_s())
        if cause:
            self.keep_clear.end(now, cause)  # data or link: no manoeuvre on it, hold now
            st.engaged = False
            self.failsafe.episode(now, cause, ours)
            p.steering.reset_reference()
            return
        assert est is not None
        self.report.behind(p.keepup.cycle(max(est.position_age_s, position_lag_s)), now)
        contacts = p.sensing.contacts(now)
        st.contacts = len(contacts)
        step = p.steering.step(est, goal, contacts)
        out = step.output
        self._step = step
        self.out.defer(now, "plan", **plan_record(out, est.x_m, est.y_m, step.encounters),
                       hull_clearance_m=_metres(step.hull_clearance_m))
        st.planner_status = out.status.value
        if self._finishing is not None:
            self._keep_clear_at_goal(now, step, est, wp_speed, in_guided)
            return
        if out.status is Status.REACHED:
            self.keep_clear.end(now, "goal reached")
            self._goal_reached(now, step, est, wp_speed, in_guided)
            return
        reason = out.reason
        if out.status.value in PLANNER_HOLD_STATUSES and not out.bad_input:
            k = self.keep_clear.step(now, step, est)
            if not k.hold:
                # manoeuvring clear of a closing vessel this cycle
                self._steer(now, k.heading_enu_rad, k.speed_mps, wp_speed, in_guided,
                            kept_clear=True)
                return
            reason = k.reason
        else:
            self.keep_clear.end(now, "the planner steers again")
        planner_cause = p.safety.planner_cause(out.status.value, reason)
        if planner_cause:
            st.engaged = False
            self.failsafe.episode(now, planner_cause, ours or in_guided)
            return
        self._steer(now, out.heading_enu_rad, out.speed_mps, wp_speed, in_guided)

    def _requests(self, decision: Engagement, now: float) -> None:
        """The mode / arm requests the engagement decision asks for."""
        p = self.p
        if decision.request_mode:
            p.engagement.note_request(decision.request_mode, now)
            self.out.send_all(p.commander.request_mode(decision.request_mode, now))
            self.out.log(now, "request", mode=decision.request_mode,
                         reason=decision.reason)
        if decision.request_arm:
            self.out.send_all(p.commander.request_arm(now))
            self.out.log(now, "request", arm=True, reason=decision.reason,
                         attempt=decision.arm_attempt, attempts=p.engagement.retry.attempts)

    def _steer(self, now: float, heading_enu_rad: float, speed_mps: float, wp_speed: float,
               in_guided: bool, *, kept_clear: bool = False) -> None:
        """Send a target (the planner's, or a keep-clear course, which the heading reference
        is told of since the planner did not choose it)."""
        p = self.p
        self.failsafe.episode(now, "", in_guided)
        self.status.engaged = True
        self.has_steered = True
        self.out.send_all(p.commander.steer(heading_enu_rad, speed_mps, wp_speed, now))
        if kept_clear:
            p.steering.commanded(heading_enu_rad, speed_mps)
        if self.on_target is not None and not p.commander.shadow:
            self.on_target(heading_enu_rad, now)
        self.report.behind(p.keepup.target_sent(now), now)

    def _goal_reached(self, now: float, step: PlanStep, est: OwnShipEstimate,
                      wp_speed: float, in_guided: bool) -> None:
        queue = self.p.goals.queue
        assert queue is not None
        idx = queue.index
        goal = queue.current
        nxt = queue.mark_reached(now)
        st = self.status
        st.goals_reached = len(queue.reached_at_s)
        st.goal_index = queue.index
        self.p.steering.reset_memory()
        self.out.log(now, "goal", index=idx, state="reached",
                     next=None if nxt is None else {"x_m": nxt.x_m, "y_m": nxt.y_m})
        self.report.intent(now, "goal_reached", f"goal {idx + 1} reached", value=float(idx))
        if nxt is not None:
            self.report.tell(said.GoalReached(idx + 1, len(queue.goals)), now)
            return
        if self.at_last_goal_hold:
            # A vessel closing: not a HOLD in its path, keep clear first (told as it starts)
            assert goal is not None
            self._finishing = (queue, goal)
            self._keep_clear_at_goal(now, step, est, wp_speed, in_guided)
        else:
            self._finish(now, "")

    def _keep_clear_at_goal(self, now: float, step: PlanStep, est: OwnShipEstimate,
                            wp_speed: float, in_guided: bool) -> None:
        """At the last goal: steer clear of a closing vessel, or hold (then finished)."""
        k = self.goal_clear.step(now, step, est, status=Status.REACHED.value,
                                 cause="last goal reached")
        if k.hold:
            self._finish(now, k.reason, kept=k)
            return
        self._steer(now, k.heading_enu_rad, k.speed_mps, wp_speed, in_guided, kept_clear=True)

    def _finishing_goal(self, now: float) -> Goal | None:
        """The last goal while keeping clear before its HOLD (None: not doing so; new goals
        end it, as they do a finished voyage)."""
        if self._finishing is None:
            return None
        queue, goal = self._finishing
        if queue is self.p.goals.queue:
            return goal
        self._finishing = None
        self.goal_clear.end(now, "new goals")
        return None

    def _finish(self, now: float, hold_reason: str, *, kept: KeepClearStep | None = None,
                taken: bool = False) -> None:
        """All goals done: HOLD if `hold_reason` (asked for), the `finished` record, told
        (`kept`: the keep-clear's last step; `taken`: the operator has the boat, nothing more
        is told)."""
        self._finishing = None
        st = self.status
        queue = self.p.goals.queue
        assert queue is not None
        st.finished = True
        st.engaged = False
        self.has_steered = False
        fields = {} if kept is None or kept.kept_s <= 0.0 else {
            "kept_clear_s": round(kept.kept_s, 1), "hold_reason": kept.reason}
        self.out.log(now, "finished", goals_reached=st.goals_reached, **fields)
        self.report.intent(now, "finished", f"all {st.goals_reached} goals reached")
        if hold_reason:
            self.failsafe.request_hold(now, hold_reason)
        if fields and kept is not None:
            names = ", ".join(self.goal_clear.contacts) or "traffic"
            limited = kept.kept_s >= self.goal_clear.keep_clear.max_s
            self.report.tell(said.GoalHold(names, kept.kept_s, limited), now)
        elif not taken:
            self.report.tell(said.GoalReached(len(queue.goals), len(queue.goals)), now)
        self.on_finished(now)


def _metres(value: float | None) -> float | None:
    """A distance for a record: cm, and None for none or infinite (JSON has no inf)."""
    return None if value is None or value == float("inf") else round(value, 2)

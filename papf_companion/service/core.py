"""The guidance core: every decision the service makes, with no socket, no clock and no file.

Inputs are decoded MAVLink messages and timer ticks, each with the vehicle time it happens at
(`VehicleTime`, read by the shell from its VehicleClock); outputs collect in an `Outbox` and
every public method returns them as `Outputs` (messages to send, events to log, console lines,
operator intent), h11 style. The pieces, one job each:

* `MessageDispatch` (service.dispatch): each decoded message to the pieces it feeds;
  `LinkEvents` (service.link_events): the vehicle link's events (link, mode, arming, acks);
  `MissionFollow` (service.mission_follow): the autopilot's mission changing under us;
* `Sensing` (service.sensing): own-ship filter and contact tracker, fed decoded samples;
* `GoalSetup` (service.goal_setup): the local frame, the goals, the mission download;
* `GuidanceCycle` (service.cycle): one cycle, ordering the decision pieces of guidance/:
  `EngagementPolicy` + `ArmingWatch` (may we steer, shall we ask for GUIDED / arm),
  `Failsafe` (service.failsafe: `SafetyLayer` + `cause_checks`, what forbids steering, when
  to HOLD), `GoalKeeper`, `Steering` (one planner step), `KeepClearEpisode`, `Commander`
  (what is sent to move the vehicle; shadow mode); `Reporter` (service.reporting) tells;
* `TelemetryRequests`, `VehicleParams`: what a new link is asked for.

This module builds them, hands the inputs over, runs the timers and stops in order. The shell
(service.app) owns the transport, the clock, the lockstep handshake and the logs.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from papf_companion.chart.index import ChartIndex, planner_range_m
from papf_companion.estimation.samples import AisSample, Rejected
from papf_companion.geodesy import LocalFrame
from papf_companion.guidance.arming import ArmingWatch
from papf_companion.guidance.commanding import Commander
from papf_companion.guidance.engagement import GUIDED, ArmRetry, EngagementPolicy
from papf_companion.guidance.goals import GoalKeeper
from papf_companion.guidance.keep_clear import KeepClear
from papf_companion.guidance.outputs import Outbox, Outputs
from papf_companion.guidance.safety import SafetyLayer
from papf_companion.guidance.steering import Steering
from papf_companion.mavlink import messages as mm
from papf_companion.mavlink.mission import MissionDownload
from papf_companion.mavlink.vehicle import VehicleLink
from papf_companion.operator import intent as said
from papf_companion.planning import Goal
from papf_companion.planning.moving_inputs import MovingParams
from papf_companion.planning.obstacles import ObstacleSet
from papf_companion.service.config import ServiceConfig, channel_set, chart_obstacles
from papf_companion.service.cycle import GuidanceCycle, Pieces
from papf_companion.service.dispatch import MessageDispatch
from papf_companion.service.failsafe import CauseCheck, Failsafe
from papf_companion.service.goal_setup import GoalSetup
from papf_companion.service.keep_clear_episode import KeepClearEpisode
from papf_companion.service.keepup import KeepUp
from papf_companion.service.link_events import LinkEvents
from papf_companion.service.mission_follow import MissionFollow
from papf_companion.service.operator_view import OperatorView
from papf_companion.service.reporting import Reporter
from papf_companion.service.sensing import Sensing
from papf_companion.service.status import ServiceStatus
from papf_companion.service.telemetry import TelemetryRequests
from papf_companion.service.vehicle_params import VehicleParams
from papf_companion.service.vehicle_time import VehicleTime

__all__ = ["GuidanceCore"]

CYCLE_GATE = 0.8
"""A position report makes a cycle due once this fraction of a period has passed."""
EXIT_LINGER_S = 2.0
"""Lockstep: vehicle seconds the service keeps answering after deciding to stop, so a HOLD it
asked for takes effect while it still watches. In every clock mode it also stays until that
HOLD is confirmed (see may_leave)."""


class GuidanceCore:
    """The service's decisions. Feed it `on_message` / `tick` / `cycle`; send what it returns.

    `cycle_due` is set when a position report makes a guidance cycle due: the shell runs
    `cycle` once after the batch of input that set it (one cycle per batch)."""

    def __init__(self, cfg: ServiceConfig, *, exit_when_done: bool = False,
                 shadow: bool = False, cpu_time: Callable[[], float] | None = None) -> None:
        self.cfg = cfg
        self.exit_when_done = exit_when_done
        conn, g = cfg.connection, cfg.guidance
        self.out = Outbox()
        self.link = VehicleLink(system_id=conn.source_system, target_system=conn.source_system,
                                component_id=conn.source_component,
                                link_timeout_s=conn.link_timeout_s,
                                command_timeout_s=conn.command_timeout_s,
                                command_retries=conn.command_retries,
                                autopilot_component=conn.autopilot_component,
                                autopilot_ids=conn.autopilot_ids)
        k = cfg.keepup
        self.keepup = KeepUp(k.max_telemetry_age_s, k.max_target_interval_s,
                             k.failsafe_gap_fraction)
        self.engagement = EngagementPolicy(g.engagement, g.arm, ArmRetry(
            g.arm_attempts, g.arm_retry_s, g.arm_retry_max_s))
        self.arming = ArmingWatch(self.engagement, self.out)
        self.safety = SafetyLayer(g.on_failsafe == "hold", g.max_estimate_age_s)
        self.commander = Commander(self.link, g.command, shadow=shadow)
        self.period_s = 1.0 / g.rate_hz
        self.params = VehicleParams(self.link, self.out, self.period_s)
        self.telemetry = TelemetryRequests(self.link, cfg.telemetry, self.out,
                                           readiness=g.engagement == "takeover",
                                           mission=cfg.goals.source == "mission")
        self.sensing = Sensing(cfg.filter, cfg.contact_tracking, self.out, cfg.ais_watch,
                               cfg.telemetry.ais_rate_hz if cfg.telemetry.ais else None)
        self.moving_params = MovingParams(**cfg.contacts)
        self.sensing.hull = cfg.hull
        self.sensing.cpa_horizon_s = self.moving_params.horizon_s
        static = chart_obstacles(cfg)
        static_raw = chart_obstacles(cfg, margin_m=0.0)
        self.steering = Steering(cfg.planner, self.moving_params, static,
                                 static_raw, margin_m=cfg.chart.margin_m,
                                 max_heading_lag_rad=g.max_heading_lag_rad, cpu_time=cpu_time,
                                 chart_query=self._chart_query(static, static_raw),
                                 hull=cfg.hull, channels=channel_set(cfg))
        self.goals = GoalKeeper(static, cfg.planner.goal_clearance_m)
        self.status = ServiceStatus(shadow=shadow)
        self.setup = GoalSetup(cfg, self.out, self.sensing, self.goals, self.steering,
                               self.commander, self.status)
        self.setup.query_range_m = round(self.query_range_m, 1)
        self.view = OperatorView(self.out, self.status)
        """STATUSTEXT / NAMED_VALUE_FLOAT for the ground station (service.operator_view)."""
        self.report = Reporter(self.out, self.view, estimate_every_s=cfg.logs.estimate_every_s)
        pieces = Pieces(self.link, self.sensing, self.engagement, self.arming, self.safety,
                        self.params, self.keepup, self.goals, self.steering, self.commander)
        self.failsafe = Failsafe(self.safety, self.link, self.engagement, self.commander,
                                 self.sensing, self.out, self.status, self.report,
                                 hold_confirm_s=self.hold_confirm_s())
        self.cycler = GuidanceCycle(
            pieces, self.out, self.status, self.report, self.failsafe,
            KeepClearEpisode(KeepClear(g.keep_clear_max_s, cfg.planner.cruise_speed_mps,
                                       cfg.planner.min_speed_mps), self.out, self.report),
            KeepClearEpisode(KeepClear(g.last_goal_keep_clear_max_s,
                                       cfg.planner.cruise_speed_mps, cfg.planner.min_speed_mps),
                             self.out, self.report, at_goal=True),
            at_last_goal_hold=g.at_last_goal == "hold", on_finished=self._finished)
        mission_goals = cfg.goals.source == "mission"
        self.mission_follow = MissionFollow(self.out, self.setup, self.report)
        self.mission_watch = self.mission_follow.watch
        """Notices a mission edited in the ground station (operator.mission_watch)."""
        self.link_events = LinkEvents(pieces, self.cycler, self.failsafe, self.telemetry,
                                      self.setup, self.out, self.status, self.report,
                                      mission_goals=mission_goals)
        self.dispatch = MessageDispatch(self.link, self.link_events, self.setup, self.sensing,
                                        self.mission_follow, self.out, self.report,
                                        mission_goals=mission_goals)
        self.cycler.on_target = self.dispatch.override.target_sent
        self.transport_open = False
        """Set by the shell: whether a transport carries what we send."""
        self.cycle_due = False
        self.stopping = False
        self.release_at_s: float | None = None
        """Stopping: before this vehicle time the service may not leave (see may_leave)."""
        self._faults = 0
        self._last_cycle_s = -math.inf
        self._last_heartbeat_s = -math.inf
        if cfg.origin:
            self.sensing.start(LocalFrame(*cfg.origin))
            self.setup.config_goals(0.0)

    def _chart_query(self, static: ObstacleSet, static_raw: ObstacleSet
                     ) -> Callable[[float, float, Goal, bool], ObstacleSet]:
        """Each planner step sees only the chart within `query_range_m` of the boat (and
        what is near its goal): an STRtree query, so a chart of thousands of features costs
        the step what its neighbourhood costs. The same neighbourhood is the same set object,
        so the planner's per-set memo carries over from step to step."""
        c = self.cfg
        self.static_index, self.raw_index = ChartIndex(static), ChartIndex(static_raw)
        self.query_range_m = c.chart.query_range_m or planner_range_m(c.planner)
        range_m, clearance_m = self.query_range_m, c.planner.goal_clearance_m

        def query(x_m: float, y_m: float, goal: Goal, raw: bool) -> ObstacleSet:
            index = self.raw_index if raw else self.static_index
            return index.in_range(x_m, y_m, range_m, (goal.x_m, goal.y_m), clearance_m)

        return query

    @property
    def frame(self) -> LocalFrame | None:
        return self.sensing.frame

    @property
    def shadow(self) -> bool:
        return self.commander.shadow

    @property
    def cause_checks(self) -> list[CauseCheck]:
        """Extra failsafe causes (`CauseContext -> str`, service.failsafe), asked in order
        each cycle after the built-in input checks; append to it."""
        return self.failsafe.cause_checks

    @property
    def mission(self) -> MissionDownload | None:
        return self.setup.mission

    # --- public inputs (each returns what it produced) ------------------------------------
    def start(self, now_s: float, url: str) -> Outputs:
        c = self.cfg
        self.out.log(now_s, "start", url=url, config=c.source,
                     origin=({"lat_deg": c.origin[0], "lon_deg": c.origin[1]}
                             if c.origin else None),
                     engagement=c.guidance.engagement, command=c.guidance.command,
                     shadow=self.shadow,
                     rate_hz=c.guidance.rate_hz, time_scale=c.clock.time_scale)
        self.setup.log_chart(now_s)
        return self.out.take()

    def on_message(self, msg: Any, t: VehicleTime) -> Outputs:
        """One decoded message from the link (TIMESYNC is the shell's)."""
        position = self.dispatch.on_message(msg, t)
        # One cycle per period even if the stream runs faster (a ground station on the same
        # link may raise it): the planner's dt_s is the period.
        if position and t.now_s - self._last_cycle_s >= CYCLE_GATE * self.period_s:
            self.cycle_due = True
        return self.out.take()

    def on_contact(self, sample: AisSample, sample_t_s: float, t: VehicleTime,
                   source: str) -> Outputs:
        """A contact report from a second source (AIS from NMEA, ...), measured at
        `sample_t_s` on the vehicle's clock, into the same tracker as AIS_VESSEL; `source`
        names it in the `rejected` / `filter_reset` records."""
        self.sensing.contact(sample, sample_t_s, source, t.now_s)
        return self.out.take()

    def on_contact_rejected(self, rejected: Rejected, source: str, now_s: float) -> Outputs:
        """A report from a second contact source that could not be decoded: logged (and
        counted) as a refused AIS_VESSEL is."""
        self.sensing.reject(source, rejected, now_s)
        return self.out.take()

    def tick(self, t: VehicleTime) -> Outputs:
        """Timer work: heartbeat, command retries, link timeout, a cycle when data stops."""
        self._tick(t)
        return self.out.take()

    def tick_link(self, now_s: float) -> Outputs:
        """The link's own timers alone: command re-sends and their results."""
        self._tick_link(now_s)
        return self.out.take()

    def cycle(self, t: VehicleTime) -> Outputs:
        """One guidance cycle (an internal error becomes a failsafe, not an exception)."""
        self.cycle_due = False
        self._guarded_cycle(t)
        return self.out.take()

    def fault(self, where: str, exc: BaseException, now_s: float) -> Outputs:
        self._fault(where, exc, now_s)
        return self.out.take()

    def transport_closed(self, now_s: float) -> Outputs:
        self.transport_open = False
        self.link_events.link_down("transport closed", now_s)
        return self.out.take()

    def finish(self, now_s: float, reason: str) -> Outputs:
        """Leave in order from inside the message path (the goals are done, a limit is hit):
        what is decided here happens at the same vehicle time in every run."""
        self.begin_stop(now_s, reason)
        self.out.done = True
        return self.out.take()

    def begin_stop(self, now_s: float, reason: str) -> bool:
        """Stop commanding; request HOLD when configured and we were guiding (outputs stay
        in the outbox for the next take). Returns whether a HOLD was asked for."""
        if self.stopping:
            return False
        self.stopping = True
        st = self.status
        was_guiding = st.engaged or (self.link.mode_name == GUIDED and self.link.armed)
        st.engaged = False
        self.release_at_s = now_s + EXIT_LINGER_S
        self.out.log(now_s, "stopping", reason=reason)
        hold = (self.cfg.guidance.on_exit == "hold" and was_guiding and self.transport_open
                and self.link.connected and not st.finished)
        if hold:
            self.failsafe.request_hold(now_s, "service stopping")
        self.view.event(said.Stopping(reason), now_s)
        return hold

    def may_leave(self, now_s: float) -> bool:
        """Stopping: whether the service may go. In lockstep not before the release time
        (the simulator then stops at the same frame in every run); in every clock mode not
        while a HOLD is unconfirmed, since a vehicle drops what a closed link still held."""
        if (self.cfg.clock.lockstep and self.release_at_s is not None
                and now_s < self.release_at_s):
            return False
        return self.commander.hold_settled(now_s)

    def hold_confirm_s(self) -> float:
        """How long (vehicle time) a HOLD is waited for: the command's whole resend policy,
        and at least the exit linger."""
        c = self.cfg.connection
        return max(EXIT_LINGER_S, c.command_timeout_s * (c.command_retries + 1))

    def request_mission(self, now_s: float) -> Outputs:
        """Download the autopilot's mission (again): done on link-up with `goals.source:
        mission`; call it when the autopilot says its mission changed. The same waypoints
        again keep our place (GoalKeeper.set)."""
        self.setup.request_mission(now_s)
        return self.out.take()

    def rebase(self, step_s: float) -> None:
        """The vehicle clock stepped (first sync, a pause, a reboot): move our timers along.

        They hold vehicle times; left alone, a step back would put them in the future and
        silence the heartbeat, the guidance and the link check for as long as the step.
        """
        self._last_cycle_s += step_s
        self._last_heartbeat_s += step_s
        self.report.rebase(step_s)
        if self.link.last_heartbeat_s is not None:
            self.link.last_heartbeat_s += step_s
        self.arming.rebase(step_s)
        self.commander.rebase(step_s)
        self.engagement.rebase(step_s)

    def summary(self, now_s: float, cpu_s: float) -> Outputs:
        """The closing `keepup` and `stop` records."""
        self.out.log(now_s, "keepup", cycles=self.status.cycles, **self.keepup.summary(),
                     cpu_s=round(cpu_s, 3), planner_cpu_s=round(self.steering.planner_cpu_s, 3))
        self.out.log(now_s, "stop", goals_reached=self.status.goals_reached,
                     failsafes=len(self.status.failsafe_events))
        return self.out.take()

    # --- timers ---------------------------------------------------------------------------
    def _tick(self, t: VehicleTime) -> None:
        now = t.now_s
        period = 1.0 / self.cfg.connection.heartbeat_rate_hz
        if now - self._last_heartbeat_s >= period:
            # on a fixed schedule (not "now + period"), so the rate does not drift low
            late = now - self._last_heartbeat_s - period
            self._last_heartbeat_s = now - late if late < period else now
            self.out.send(mm.companion_heartbeat())
        self._tick_link(now)
        self.setup.tick(now)
        if self.cfg.goals.source == "mission":
            self.mission_follow.tick(now)
        if now - self._last_cycle_s >= 1.5 * self.period_s:
            self._guarded_cycle(t)

    def _tick_link(self, now: float) -> None:
        events, msgs = self.link.tick(now)
        self.out.send_all(msgs)
        for event in events:
            self.link_events.on_event(event, now)

    def _fault(self, where: str, exc: BaseException, now: float) -> None:
        """An unexpected error: log it, stop steering and hold (the safe state), go on."""
        self._faults += 1
        if self._faults <= 20 or self._faults % 1000 == 0:
            self.out.log(now, "error", where=where, error=f"{type(exc).__name__}: {exc}",
                         count=self._faults)
            self.out.notice(f"internal error while {where}: {type(exc).__name__}: {exc}")
        if self.status.engaged or self.cycler.has_steered:
            self.status.engaged = False
            self.failsafe.episode(now, f"internal error while {where}", True)

    def _guarded_cycle(self, t: VehicleTime) -> None:
        if self.stopping:
            return  # shutting down: nothing more is commanded
        self._last_cycle_s = t.now_s
        try:
            self.cycler.run(t, self.link.connected and self.transport_open,
                            self.dispatch.position_lag_s)
        except Exception as exc:
            self._fault("running a guidance cycle", exc, t.now_s)

    def _finished(self, now_s: float) -> None:
        if self.exit_when_done:
            self.begin_stop(now_s, "goals done")
            self.out.done = True

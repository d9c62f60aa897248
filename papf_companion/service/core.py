"""The guidance core: every decision the service makes, with no socket, no clock and no file.

Inputs are decoded MAVLink messages and timer ticks, each with the vehicle time it happens at
(`VehicleTime`, read by the shell from its VehicleClock); outputs collect in an `Outbox` and
every public method returns them as `Outputs` (messages to send, events to log, console lines,
operator intent), h11 style. The pieces, one job each:

* `Sensing` (service.sensing): own-ship filter and contact tracker, fed decoded samples;
* `GoalSetup` (service.goal_setup): the local frame, the goals, the mission download;
* `GuidanceCycle` (service.cycle): one cycle, ordering the decision pieces of guidance/:
  `EngagementPolicy` + `ArmingWatch` (may we steer, shall we ask for GUIDED / arm),
  `SafetyLayer` + `cause_checks` (what forbids steering, when to HOLD), `GoalKeeper`,
  `Steering` (one planner step), `Commander` (what is sent to move the vehicle; shadow mode);
* `TelemetryRequests`, `VehicleParams`: what a new link is asked for.

This module dispatches the inputs to them and runs the timers. The shell (service.app) owns
the transport, the clock, the lockstep handshake and the logs.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from papf_companion.chart.index import ChartIndex, planner_range_m
from papf_companion.estimation.decode import (
    decode_ais_vessel,
    decode_attitude,
    decode_global_position,
    decode_gps_quality,
    decode_gps_raw,
    decode_home_position,
    decode_vfr_hud,
)
from papf_companion.estimation.samples import AisSample, PositionSample, Rejected
from papf_companion.geodesy import LocalFrame
from papf_companion.guidance.arming import ArmingWatch
from papf_companion.guidance.commanding import Commander
from papf_companion.guidance.engagement import BOOTING, GUIDED, ArmRetry, EngagementPolicy
from papf_companion.guidance.goals import GoalKeeper
from papf_companion.guidance.keep_clear import KeepClear
from papf_companion.guidance.outputs import Outbox, Outputs
from papf_companion.guidance.safety import SafetyLayer
from papf_companion.guidance.steering import Steering
from papf_companion.mavlink import events as ev
from papf_companion.mavlink import messages as mm
from papf_companion.mavlink.mission import MissionDownload
from papf_companion.mavlink.override import Override, OverrideDetector
from papf_companion.mavlink.vehicle import VehicleLink
from papf_companion.operator import intent as said
from papf_companion.operator.mission_watch import MissionWatch
from papf_companion.planning import Goal
from papf_companion.planning.moving_inputs import MovingParams
from papf_companion.planning.obstacles import ObstacleSet
from papf_companion.service.config import ServiceConfig, channel_set, chart_obstacles
from papf_companion.service.cycle import (
    CauseCheck,
    CauseContext,
    GuidanceCycle,
    Pieces,
    VehicleTime,
)
from papf_companion.service.goal_setup import GoalSetup
from papf_companion.service.keepup import KeepUp
from papf_companion.service.operator_view import OperatorView
from papf_companion.service.sensing import Sensing
from papf_companion.service.status import ServiceStatus
from papf_companion.service.telemetry import TelemetryRequests
from papf_companion.service.vehicle_params import VehicleParams

__all__ = ["CauseCheck", "CauseContext", "GuidanceCore", "Outputs", "VehicleTime"]

CMD_DO_SET_MODE = 176
CMD_COMPONENT_ARM_DISARM = 400
CMD_SET_MESSAGE_INTERVAL = 511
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
        self.cycler = GuidanceCycle(
            Pieces(self.link, self.sensing, self.engagement, self.arming, self.safety,
                   self.params, self.keepup, self.goals, self.steering, self.commander),
            self.out, self.status, at_last_goal_hold=g.at_last_goal == "hold",
            estimate_every_s=cfg.logs.estimate_every_s, hold_confirm_s=self.hold_confirm_s(),
            on_finished=self._finished,
            keep_clear=KeepClear(g.keep_clear_max_s, cfg.planner.cruise_speed_mps,
                                 cfg.planner.min_speed_mps))
        self.view = OperatorView(self.out, self.status)
        """STATUSTEXT / NAMED_VALUE_FLOAT for the ground station (service.operator_view)."""
        self.cycler.view = self.view
        self.mission_watch = MissionWatch()
        """Notices a mission edited in the ground station (operator.mission_watch)."""
        self._mission_recheck = False
        self._mission_announced = False
        self.setup.on_downloaded = self._mission_downloaded
        self.override = OverrideDetector()
        """Is the vehicle following our targets or someone else's (its own reports)?"""
        self.cycler.on_target = self.override.target_sent
        self.transport_open = False
        """Set by the shell: whether a transport carries what we send."""
        self.cycle_due = False
        self.stopping = False
        self.release_at_s: float | None = None
        """Stopping: before this vehicle time the service may not leave (see may_leave)."""
        self._faults = 0
        self._position_lag_s = 0.0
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
        """Extra failsafe causes (`CauseContext -> str`), asked in order each cycle after the
        built-in input checks; append to it."""
        return self.cycler.cause_checks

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
        self._on_message(msg, t)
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
        self._link_down("transport closed", now_s)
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
            self.cycler.request_hold(now_s, "service stopping")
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
        self.cycler.rebase(step_s)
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

    # --- messages -------------------------------------------------------------------------
    def _on_message(self, msg: Any, t: VehicleTime) -> None:
        kind = msg.get_type()
        now = t.now_s
        link = self.link
        from_vehicle = (link.target_system in (None, msg.get_srcSystem())
                        and link.target_component in (None, msg.get_srcComponent()))
        for event in link.on_message(msg, now):
            self._on_link_event(event, now)
        if not from_vehicle or link.target_system is None:
            return
        self.setup.on_message(msg, now)
        if t.sample_rejected:
            return  # stamped far off the vehicle's clock (counted by the clock's judge)
        s = self.sensing
        if kind == "GLOBAL_POSITION_INT":
            self._position_lag_s = t.lag_s
            self._position(decode_global_position(msg), self._sample_time(msg, t),
                           "GLOBAL_POSITION_INT", now)
            # One cycle per period even if the stream runs faster (a ground station on the
            # same link may raise it): the planner's dt_s is the period.
            if now - self._last_cycle_s >= CYCLE_GATE * self.period_s:
                self.cycle_due = True
        elif kind == "GPS_RAW_INT":
            ts = self._sample_time(msg, t)
            quality = decode_gps_quality(msg)
            if not isinstance(quality, Rejected):
                s.quality(quality, ts)
            self._position(decode_gps_raw(msg), ts, "GPS_RAW_INT", now)
        elif kind in ("ATTITUDE", "VFR_HUD"):
            sample = decode_attitude(msg) if kind == "ATTITUDE" else decode_vfr_hud(msg)
            if isinstance(sample, Rejected):
                s.reject(kind, sample, now)
            else:
                s.heading(sample, self._sample_time(msg, t), kind, now)
                if kind == "ATTITUDE":
                    self._overridden(self.override.update_heading(sample.heading_enu_rad, now),
                                     now)
        elif kind == "POSITION_TARGET_GLOBAL_INT":
            self._overridden(self.override.update_position_target(now), now)
        elif kind == "NAV_CONTROLLER_OUTPUT":
            self._overridden(self.override.update_nav_bearing(float(msg.nav_bearing), now), now)
        elif kind == "AIS_VESSEL":
            ais = decode_ais_vessel(msg)
            if isinstance(ais, Rejected):
                s.reject(kind, ais, now)
            else:
                s.contact(ais, self._sample_time(msg, t), kind, now)
        elif kind == "MISSION_CURRENT" and self.cfg.goals.source == "mission":
            change = self.mission_watch.on_mission_current(int(msg.total), now)
            if change is not None and not self.setup.downloading:
                self._mission_changed(change.reason, now)
        elif kind == "HOME_POSITION":
            home = decode_home_position(msg)
            if isinstance(home, Rejected):
                s.reject(kind, home, now)
            else:
                self.setup.origin_from(*home, "HOME_POSITION", now)

    def _overridden(self, found: Override | None, now: float) -> None:
        """The vehicle follows someone else's targets (or ours again): log, say, tell."""
        if found is None:
            return
        self.out.log(now, "override", active=found.active, reason=found.reason,
                     since_s=round(found.since_s, 3), count=self.override.count)
        if found.active:
            self.out.notice(f"warning: overridden: {found.reason}")
            self.cycler.intent(now, "override", f"overridden: {found.reason}", severity=4)
        else:
            self.cycler.intent(now, "override_clear", found.reason)
        self.cycler.tell(said.Overridden(found.reason, found.active), now)

    @staticmethod
    def _sample_time(msg: Any, t: VehicleTime) -> float:
        """When a sample was measured, on the vehicle's clock: its own time_boot_ms, else the
        newest vehicle time seen (never the extrapolated clock: a backlog must age)."""
        if t.sample_s is not None:
            return t.sample_s  # as the clock judged it: unwrapped past 49.7 days
        boot_ms = getattr(msg, "time_boot_ms", None)
        if boot_ms is not None:
            return int(boot_ms) / 1000.0
        return t.newest_s if t.newest_s is not None else t.now_s

    def _position(self, sample: PositionSample | Rejected, t_s: float, source: str,
                  now_s: float) -> None:
        if isinstance(sample, Rejected):
            self.sensing.reject(source, sample, now_s)
            return
        if self.sensing.filter is None:
            self.setup.origin_from(sample.lat_deg, sample.lon_deg, f"first {source} fix",
                                   now_s)
        self.sensing.position(sample, t_s, source, now_s)

    # --- vehicle events -------------------------------------------------------------------
    def _on_link_event(self, event: ev.Event, now: float) -> None:
        log = self.out.log
        if isinstance(event, ev.LinkUp):
            log(now, "link", state="up", target_system=event.target_system,
                target_component=event.target_component)
            self._on_link_up(now)
        elif isinstance(event, ev.LinkLost):
            self._link_down(f"no heartbeat for {event.silence_s:.1f} s", now)
        elif isinstance(event, ev.ModeChanged) and (event.reboot or event.new == BOOTING):
            self.status.mode = event.new
            log(now, "mode", old=event.old, new=event.new, by="vehicle",
                reason="autopilot restarted")
            self._vehicle_restarted(now)
        elif isinstance(event, ev.ArmedChanged) and event.reboot:
            self.status.armed = event.armed
            log(now, "armed", armed=event.armed, by="vehicle", reason="autopilot restarted")
            self._vehicle_restarted(now)
        elif isinstance(event, ev.ModeChanged):
            operator = self.engagement.on_mode_changed(event.old, event.new, now)
            self.status.mode = event.new
            log(now, "mode", old=event.old, new=event.new,
                by="operator" if operator else (
                    "vehicle" if event.old in (None, BOOTING) else "service"))
            if operator and (self.status.engaged or self.cycler.has_steered) \
                    and not self.shadow:
                self.view.event(said.Yielded(event.new, "operator"), now)
            if operator:
                self.safety.reset_latch()
                self.steering.reset_reference()
                self.cycler.has_steered = False
        elif isinstance(event, ev.ArmedChanged):
            self.status.armed = event.armed
            operator = self.engagement.on_armed_changed(event.armed, now)
            log(now, "armed", armed=event.armed, by="operator" if operator else "vehicle")
            if operator:
                self.cycler.has_steered = False
        elif isinstance(event, ev.CommandResult):
            log(now, "command_result", command=event.command, result=event.result,
                accepted=event.accepted, timed_out=event.timed_out)
            if event.command == CMD_SET_MESSAGE_INTERVAL:
                self.telemetry.on_result(event.accepted, now)
            elif event.command == CMD_COMPONENT_ARM_DISARM:
                self.arming.on_result(event.accepted, now)
            elif event.command == CMD_DO_SET_MODE:
                self.commander.mode_result(event.accepted, event.timed_out)
        elif isinstance(event, ev.ParamReceived):
            log(now, "param", name=event.name, value=event.value)
            self.params.on_param(event.name, now)
        elif isinstance(event, ev.ParamRequestFailed):
            self.params.on_param_failed(event.name, event.attempts, now)
        elif isinstance(event, ev.StatusText):
            log(now, "statustext", severity=event.severity, text=event.text)
            self.arming.on_statustext(event.text, now)
        elif isinstance(event, ev.VehicleRebooted):
            log(now, "vehicle_rebooted", reason="its time_boot_ms went back (a new boot)")
            self._vehicle_restarted(now)
            # Everything timed on the old boot clock is void: filters and tracks start over.
            if self.frame is not None:
                self.sensing.start(self.frame)
            self.steering.reset()
            self.cycler.has_steered = False
            self._on_link_up(now)

    def _vehicle_restarted(self, now: float) -> None:
        """The autopilot restarted (its heartbeat, or its clock, says so): nobody's decision.
        Our requests to the old boot are void and we have not steered the new one; under
        takeover the start-up procedure runs again (EngagementPolicy.on_vehicle_restart)."""
        self.engagement.on_vehicle_restart(now)
        for command in (CMD_DO_SET_MODE, CMD_COMPONENT_ARM_DISARM):
            self.link.cancel_command(command)
        self.commander.hold = None
        self.cycler.has_steered = False
        self.steering.reset_reference()

    def _on_link_up(self, now: float) -> None:
        self.arming.link_up_s = now
        self.telemetry.start(now)
        self.out.send_all(self.params.request(now))
        if self.cfg.goals.source == "mission":
            self.setup.request_mission(now)

    def _link_down(self, why: str, now: float) -> None:
        if self.status.link_up or why.startswith("transport"):
            self.out.log(now, "link", state="lost", reason=why)
        self.status.link_up = False
        self.steering.reset_reference()
        self.cycler.suspend_hold(now)

    # --- the autopilot's mission changing under us ------------------------------------------
    def _mission_changed(self, reason: str, now: float) -> None:
        self.out.log(now, "mission", state="changed", reason=reason)
        self.view.event(said.MissionChanged(), now)
        self._mission_recheck = False
        self._mission_announced = True
        self.setup.request_mission(now, "changed")

    def _mission_downloaded(self, items: list[Any], goals: int, now: float) -> None:
        """A download finished: the first, one after a change, or the periodic re-check."""
        watch = self.mission_watch
        if self._mission_recheck:
            self._mission_recheck = False
            change = watch.compare(items, now)
            if change is not None:
                self.out.log(now, "mission", state="changed", reason=change.reason)
                self.view.event(said.MissionChanged(goals), now)
            return
        watch.loaded(items, now)
        if self._mission_announced:
            self._mission_announced = False
            self.view.event(said.MissionChanged(goals), now)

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
        if (self.cfg.goals.source == "mission" and not self.setup.downloading
                and self.mission_watch.recheck_due(now)):
            self._mission_recheck = True
            self.setup.request_mission(now, "recheck")
        if now - self._last_cycle_s >= 1.5 * self.period_s:
            self._guarded_cycle(t)

    def _tick_link(self, now: float) -> None:
        events, msgs = self.link.tick(now)
        self.out.send_all(msgs)
        for event in events:
            self._on_link_event(event, now)

    def _fault(self, where: str, exc: BaseException, now: float) -> None:
        """An unexpected error: log it, stop steering and hold (the safe state), go on."""
        self._faults += 1
        if self._faults <= 20 or self._faults % 1000 == 0:
            self.out.log(now, "error", where=where, error=f"{type(exc).__name__}: {exc}",
                         count=self._faults)
            self.out.notice(f"internal error while {where}: {type(exc).__name__}: {exc}")
        if self.status.engaged or self.cycler.has_steered:
            self.status.engaged = False
            self.cycler.safety(now, f"internal error while {where}", True)

    def _guarded_cycle(self, t: VehicleTime) -> None:
        if self.stopping:
            return  # shutting down: nothing more is commanded
        self._last_cycle_s = t.now_s
        try:
            self.cycler.run(t, self.link.connected and self.transport_open,
                            self._position_lag_s)
        except Exception as exc:
            self._fault("running a guidance cycle", exc, t.now_s)

    def _finished(self, now_s: float) -> None:
        if self.exit_when_done:
            self.begin_stop(now_s, "goals done")
            self.out.done = True

"""The guidance core: every decision the service makes, with no socket, no clock and no file.

Inputs are decoded MAVLink messages and timer ticks, each with the vehicle time it happens at
(`VehicleTime`, read by the shell from its VehicleClock); outputs collect in an `Outbox` and
every public method returns them as `Outputs` (messages to send, events to log, console lines,
operator intent), h11 style. The pieces, one job each:

* `Sensing` (service.sensing): own-ship filter and contact tracker, fed decoded samples;
* `EngagementPolicy` + `ArmingWatch` (guidance.engagement, guidance.arming): may we steer,
  shall we ask for GUIDED / arm;
* `SafetyLayer` (guidance.safety) + `cause_checks`: what forbids steering, when to HOLD;
* `GoalKeeper` (guidance.goals): the goals and where we are along them;
* `Steering` (guidance.steering): one planner step;
* `Commander` (guidance.commanding): what is sent to move the vehicle (and `shadow` mode);
* `TelemetryRequests`, `VehicleParams`, `MissionDownload`: what a new link is asked for.

The shell (service.app) owns the transport, the clock, the lockstep handshake and the logs.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from papf_companion.estimation.decode import (
    decode_ais_vessel,
    decode_attitude,
    decode_global_position,
    decode_gps_quality,
    decode_gps_raw,
    decode_vfr_hud,
)
from papf_companion.estimation.ownship import OwnShipEstimate
from papf_companion.estimation.samples import AisSample, PositionSample, Rejected
from papf_companion.geodesy import LocalFrame
from papf_companion.guidance.arming import ArmingWatch
from papf_companion.guidance.commanding import Commander
from papf_companion.guidance.engagement import (
    BOOTING,
    GUIDED,
    HOLD,
    ArmRetry,
    EngagementPolicy,
)
from papf_companion.guidance.goals import GoalKeeper
from papf_companion.guidance.outputs import Intent, Outbox, Outputs
from papf_companion.guidance.safety import SafetyLayer
from papf_companion.guidance.steering import Steering
from papf_companion.mavlink import events as ev
from papf_companion.mavlink import messages as mm
from papf_companion.mavlink.mission import MissionDownload, waypoints
from papf_companion.mavlink.vehicle import VehicleLink
from papf_companion.planning import Goal, Status
from papf_companion.planning.moving import MovingParams
from papf_companion.service.config import ServiceConfig, chart_obstacles, waypoint_local
from papf_companion.service.keepup import Behind, KeepUp
from papf_companion.service.records import plan_record
from papf_companion.service.sensing import Sensing
from papf_companion.service.status import ServiceStatus
from papf_companion.service.telemetry import TelemetryRequests
from papf_companion.service.vehicle_params import VehicleParams

CMD_DO_SET_MODE = 176
CMD_COMPONENT_ARM_DISARM = 400
CMD_SET_MESSAGE_INTERVAL = 511
CYCLE_GATE = 0.8
"""A position report makes a cycle due once this fraction of a period has passed."""
EXIT_LINGER_S = 2.0
"""Lockstep: vehicle seconds the service keeps answering after deciding to stop, so a HOLD it
asked for takes effect while it still watches. In every clock mode it also stays until that
HOLD is confirmed (see may_leave)."""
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


@dataclass(frozen=True, slots=True)
class CauseContext:
    """What a failsafe cause check sees each cycle (see GuidanceCore.cause_checks)."""

    now_s: float
    estimate: OwnShipEstimate
    sensing: Sensing
    """The contact tracker is `sensing.tracker` (tracks predicted with `.tracks(now_s)`)."""


CauseCheck = Callable[[CauseContext], str]
"""A failsafe cause beyond the built-in ones: returns '' or the reason not to steer."""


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
                                command_retries=conn.command_retries)
        k = cfg.keepup
        self.keepup = KeepUp(k.max_telemetry_age_s, k.max_target_interval_s,
                             k.failsafe_gap_fraction)
        self.engagement = EngagementPolicy(g.engagement, g.arm, ArmRetry(
            g.arm_attempts, g.arm_retry_s, g.arm_retry_max_s))
        self.arming = ArmingWatch(self.engagement, self.out)
        self.safety = SafetyLayer(g.on_failsafe == "hold", g.max_estimate_age_s)
        self.cause_checks: list[CauseCheck] = []
        """Extra failsafe causes, asked in order after the built-in input checks."""
        self.commander = Commander(self.link, g.command, shadow=shadow)
        self.period_s = 1.0 / g.rate_hz
        self.params = VehicleParams(self.link, self.out, self.period_s)
        self.telemetry = TelemetryRequests(self.link, cfg.telemetry, self.out,
                                           readiness=g.engagement == "takeover")
        self.sensing = Sensing(cfg.filter, cfg.contact_tracking, self.out)
        self.moving_params = MovingParams(**cfg.contacts)
        static = chart_obstacles(cfg)
        self.steering = Steering(cfg.planner, self.moving_params, static,
                                 chart_obstacles(cfg, margin_m=0.0), margin_m=cfg.chart.margin_m,
                                 max_heading_lag_rad=g.max_heading_lag_rad, cpu_time=cpu_time)
        self.goals = GoalKeeper(static, cfg.planner.goal_clearance_m)
        self.mission: MissionDownload | None = None
        self.status = ServiceStatus()
        self.transport_open = False
        """Set by the shell: whether a transport carries what we send."""
        self.cycle_due = False
        self.stopping = False
        self.release_at_s: float | None = None
        """Stopping: before this vehicle time the service may not leave (see may_leave)."""
        self._has_steered = False
        self._faults = 0
        self._behind_count = 0
        self._position_lag_s = 0.0
        self._last_cycle_s = -math.inf
        self._last_heartbeat_s = -math.inf
        self._last_estimate_log_s = -math.inf
        if cfg.origin:
            self.sensing.start(LocalFrame(*cfg.origin))
            self._config_goals(0.0)

    @property
    def frame(self) -> LocalFrame | None:
        return self.sensing.frame

    @property
    def shadow(self) -> bool:
        return self.commander.shadow

    # --- public inputs (each returns what it produced) ------------------------------------
    def start(self, now_s: float, url: str) -> Outputs:
        c = self.cfg
        self.out.log(now_s, "start", url=url, config=c.source,
                     origin=({"lat_deg": c.origin[0], "lon_deg": c.origin[1]}
                             if c.origin else None),
                     engagement=c.guidance.engagement, command=c.guidance.command,
                     rate_hz=c.guidance.rate_hz, time_scale=c.clock.time_scale)
        self._log_chart(now_s)
        return self.out.take()

    def on_message(self, msg: Any, t: VehicleTime) -> Outputs:
        """One decoded message from the link (TIMESYNC is the shell's)."""
        self._on_message(msg, t)
        return self.out.take()

    def on_contact(self, sample: AisSample, sample_t_s: float, t: VehicleTime,
                   source: str) -> Outputs:
        """A contact report from a second source (already on the vehicle's clock)."""
        self.sensing.contact(sample, sample_t_s, source, t.now_s)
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
        if (self.cfg.guidance.on_exit == "hold" and was_guiding and self.transport_open
                and self.link.connected and not st.finished):
            self._request_hold(now_s, "service stopping")
            return True
        return False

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
        self._request_mission(now_s)
        return self.out.take()

    def rebase(self, step_s: float) -> None:
        """The vehicle clock stepped (first sync, a pause, a reboot): move our timers along.

        They hold vehicle times; left alone, a step back would put them in the future and
        silence the heartbeat, the guidance and the link check for as long as the step.
        """
        self._last_cycle_s += step_s
        self._last_heartbeat_s += step_s
        self._last_estimate_log_s += step_s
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

    # --- set-up ---------------------------------------------------------------------------
    def _config_goals(self, now_s: float) -> None:
        frame = self.frame
        if self.cfg.goals.source == "config" and frame is not None:
            self._set_goals([Goal(*waypoint_local(w, frame), w.acceptance_radius_m)
                             for w in self.cfg.goals.waypoints], now_s)

    def _set_goals(self, goals: list[Goal], now_s: float) -> None:
        problems = self.goals.set(goals)
        if problems is None:
            return  # the same mission again (a re-download after a reconnect): keep our place
        st = self.status
        st.goals_total, st.goal_index, st.goals_reached, st.finished = len(goals), 0, 0, False
        self.steering.reset_memory()
        self.out.log(now_s, "goals", goals=[{"x_m": g.x_m, "y_m": g.y_m,
                                             "acceptance_radius_m": g.acceptance_radius_m}
                                            for g in goals], problems=problems)

    def _origin_from(self, lat_deg: float, lon_deg: float, why: str, now_s: float) -> None:
        if self.frame is not None:
            return
        self.sensing.start(LocalFrame(lat_deg, lon_deg))
        self.out.log(now_s, "origin", lat_deg=lat_deg, lon_deg=lon_deg, source=why)
        self._config_goals(now_s)
        self._log_chart(now_s)

    def _log_chart(self, now_s: float) -> None:
        frame = self.frame
        if frame is None:
            return
        obstacles = []
        for name, poly in zip(self.cfg.chart.names, self.cfg.chart.polygons, strict=True):
            ring = [frame.to_geodetic(x, y) for x, y in poly.exterior.coords]
            obstacles.append({"name": name, "polygon_ll": [[round(a, 8), round(b, 8)]
                                                             for a, b in ring]})
        self.out.log(now_s, "chart", obstacles=obstacles, margin_m=self.cfg.chart.margin_m,
                     safety_margin_m=self.moving_params.safety_margin_m)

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
        m = self.mission
        if m is not None and not m.done and not m.failed:
            self.out.send_all(m.on_message(msg, now))
            self._check_mission(now)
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
        elif kind == "AIS_VESSEL":
            ais = decode_ais_vessel(msg)
            if isinstance(ais, Rejected):
                s.reject(kind, ais, now)
            else:
                s.contact(ais, self._sample_time(msg, t), kind, now)
        elif kind == "HOME_POSITION":
            self._origin_from(msg.latitude / 1e7, msg.longitude / 1e7, "HOME_POSITION", now)

    @staticmethod
    def _sample_time(msg: Any, t: VehicleTime) -> float:
        """When a sample was measured, on the vehicle's clock: its own time_boot_ms, else the
        newest vehicle time seen (never the extrapolated clock: a backlog must age)."""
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
            self._origin_from(sample.lat_deg, sample.lon_deg, f"first {source} fix", now_s)
        self.sensing.position(sample, t_s, source, now_s)

    def _check_mission(self, now_s: float) -> None:
        m = self.mission
        if m is None:
            return
        if m.failed:
            self.out.log(now_s, "mission", state="failed", error=m.error)
            return
        if not m.done:
            return
        items = waypoints(m.items)
        if self.frame is None and items:
            self._origin_from(items[0].lat_deg, items[0].lon_deg, "mission", now_s)
        frame = self.frame
        assert frame is not None
        goals = []
        for item in items:
            x, y = frame.to_local(item.lat_deg, item.lon_deg)
            radius = item.param2 if item.param2 > 0 else self.cfg.goals.acceptance_radius_m
            goals.append(Goal(x, y, radius))
        self.out.log(now_s, "mission", state="downloaded", items=len(m.items),
                     waypoints=len(goals))
        self._set_goals(goals, now_s)

    # --- vehicle events -------------------------------------------------------------------
    def _on_link_event(self, event: ev.Event, now: float) -> None:
        log = self.out.log
        if isinstance(event, ev.LinkUp):
            log(now, "link", state="up", target_system=event.target_system,
                target_component=event.target_component)
            self._on_link_up(now)
        elif isinstance(event, ev.LinkLost):
            self._link_down(f"no heartbeat for {event.silence_s:.1f} s", now)
        elif isinstance(event, ev.ModeChanged):
            operator = self.engagement.on_mode_changed(event.old, event.new, now)
            self.status.mode = event.new
            log(now, "mode", old=event.old, new=event.new,
                by="operator" if operator else (
                    "vehicle" if event.old in (None, BOOTING) else "service"))
            if operator:
                self.safety.reset_latch()
                self.steering.reset_reference()
                self._has_steered = False
        elif isinstance(event, ev.ArmedChanged):
            self.status.armed = event.armed
            operator = self.engagement.on_armed_changed(event.armed, now)
            log(now, "armed", armed=event.armed, by="operator" if operator else "vehicle")
            if operator:
                self._has_steered = False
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
            log(now, "vehicle_rebooted")
            # Everything timed on the old boot clock is void: filters and tracks start over.
            if self.frame is not None:
                self.sensing.start(self.frame)
            self.steering.reset()
            self._has_steered = False
            self._on_link_up(now)

    def _on_link_up(self, now: float) -> None:
        self.arming.link_up_s = now
        self.telemetry.start(now)
        self.out.send_all(self.params.request(now))
        if self.cfg.goals.source == "mission":
            self._request_mission(now)

    def _request_mission(self, now: float) -> None:
        target = self.commander.target
        if target is None:
            return
        conn = self.cfg.connection
        self.mission = MissionDownload(*target, system_id=conn.source_system,
                                       component_id=conn.source_component)
        self.out.send_all(self.mission.start(now))
        self.out.log(now, "mission", state="downloading")

    def _link_down(self, why: str, now: float) -> None:
        if self.status.link_up or why.startswith("transport"):
            self.out.log(now, "link", state="lost", reason=why)
        self.status.link_up = False
        self.steering.reset_reference()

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
        m = self.mission
        if m is not None and not m.done and not m.failed:
            self.out.send_all(m.tick(now))
            self._check_mission(now)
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
        if self.status.engaged or self._has_steered:
            self.status.engaged = False
            self._safety(now, f"internal error while {where}", True)

    def _guarded_cycle(self, t: VehicleTime) -> None:
        try:
            self._cycle(t)
        except Exception as exc:
            self._fault("running a guidance cycle", exc, t.now_s)

    # --- one guidance cycle ---------------------------------------------------------------
    def _cycle(self, t: VehicleTime) -> None:
        """Estimate, decide, plan, command: the service's one job, every period."""
        if self.stopping:
            return  # shutting down: nothing more is commanded
        now = t.now_s
        self._last_cycle_s = now
        st = self.status
        was_engaged = st.engaged
        st.cycles += 1
        st.t_s = now
        st.link_up = self.link.connected and self.transport_open
        st.mode = self.link.mode_name
        st.armed = self.link.armed
        est = self.sensing.estimate(now)
        self.sensing.expire(now)
        if est is not None:
            st.x_m, st.y_m, st.speed_mps = est.x_m, est.y_m, est.speed_mps
        sent_before = self.keepup.targets_sent
        try:
            self._decide_and_steer(t, est)
        finally:
            if self.keepup.targets_sent == sent_before:
                self.keepup.steering_stopped()
            # Logging waits until the target has gone: it is not on the latency path.
            self.out.flush_deferred()
            self._log_estimate(now, est)
            if st.engaged != was_engaged:
                self._intent(now, "engaged" if st.engaged else "disengaged",
                             "guiding" if st.engaged else "not guiding")
            self.out.cycled = True

    def _input_cause(self, t: VehicleTime, est: OwnShipEstimate | None) -> str:
        """What forbids steering before planning: the built-in checks, then cause_checks."""
        st = self.status
        cause = self.safety.check_inputs(
            st.link_up, est is not None and est.valid,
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

    def _decide_and_steer(self, t: VehicleTime, est: OwnShipEstimate | None) -> None:
        now = t.now_s
        st = self.status
        cause = self._input_cause(t, est)
        in_guided = st.mode == GUIDED
        # HOLD is ours to ask for only while we are the ones steering this vehicle: a vehicle
        # found in GUIDED when we start, before we ever commanded it, is left alone.
        ours = in_guided and self._has_steered
        goal = self.goals.current
        wp_speed = self.params.wp_speed_mps(now)
        ready = not cause and goal is not None and wp_speed is not None
        decision = self.engagement.decide(
            st.mode, st.armed, now, ready, failsafe=bool(self.safety.cause),
            vehicle_ready=self.arming.vehicle_ready(self.link.readiness(), now)
            if self.engagement.taking_over else True)
        if self.commander.target is not None:
            if decision.request_mode:
                self.engagement.note_request(decision.request_mode, now)
                self.out.send_all(self.commander.request_mode(decision.request_mode, now))
                self.out.log(now, "request", mode=decision.request_mode, reason=decision.reason)
            if decision.request_arm:
                self.out.send_all(self.commander.request_arm(now))
                self.out.log(now, "request", arm=True, reason=decision.reason,
                             attempt=decision.arm_attempt,
                             attempts=self.engagement.retry.attempts)
        if not decision.steer or goal is None or st.finished or wp_speed is None:
            st.engaged = False
            # A cause that appears while not steering is still an episode worth reporting,
            # but a vehicle outside GUIDED is the operator's: never ask it for HOLD.
            self._safety(now, cause if (in_guided and st.armed) else "", ours)
            self.steering.reset_reference()
            return
        if not cause:
            cause = self.keepup.gap_cause(now, self.params.guid_timeout_s())
        if cause:
            st.engaged = False
            self._safety(now, cause, ours)
            self.steering.reset_reference()
            return
        assert est is not None
        self._behind(self.keepup.cycle(max(est.position_age_s, self._position_lag_s)), now)
        contacts = self.sensing.contacts(now)
        st.contacts = len(contacts)
        step = self.steering.step(est, goal, contacts)
        out = step.output
        self.out.defer(now, "plan", **plan_record(out, est.x_m, est.y_m, step.encounters))
        st.planner_status = out.status.value
        if out.status is Status.REACHED:
            self._goal_reached(now)
            return
        planner_cause = self.safety.planner_cause(out.status.value, out.reason)
        if planner_cause:
            st.engaged = False
            self._safety(now, planner_cause, ours or in_guided)
            return
        self._safety(now, "", in_guided)
        st.engaged = True
        self._has_steered = True
        self.out.send_all(self.commander.steer(out.heading_enu_rad, out.speed_mps, wp_speed,
                                               now))
        self._behind(self.keepup.target_sent(now), now)

    def _goal_reached(self, now: float) -> None:
        queue = self.goals.queue
        assert queue is not None
        idx = queue.index
        nxt = queue.mark_reached(now)
        st = self.status
        st.goals_reached = len(queue.reached_at_s)
        st.goal_index = queue.index
        self.steering.reset_memory()
        self.out.log(now, "goal", index=idx, state="reached",
                     next=None if nxt is None else {"x_m": nxt.x_m, "y_m": nxt.y_m})
        self._intent(now, "goal_reached", f"goal {idx + 1} reached", value=float(idx))
        if nxt is None:
            st.finished = True
            st.engaged = False
            self._has_steered = False
            self.out.log(now, "finished", goals_reached=st.goals_reached)
            self._intent(now, "finished", f"all {st.goals_reached} goals reached")
            if self.cfg.guidance.at_last_goal == "hold":
                self._request_hold(now, "last goal reached")
            if self.exit_when_done:
                self.begin_stop(now, "goals done")
                self.out.done = True

    def _safety(self, now: float, cause: str, in_guided: bool) -> None:
        verdict = self.safety.verdict(now, cause, self.status.link_up, in_guided)
        self.status.failsafe = verdict.cause
        if verdict.started:
            action = "hold" if verdict.request_hold else "stop commanding"
            self.status.failsafe_events.append({"t_s": round(now, 3), "reason": verdict.cause,
                                                "action": action})
            self.out.log(now, "failsafe", state="start", reason=verdict.cause, action=action,
                         latched=verdict.latched)
            self._intent(now, "failsafe", f"failsafe: {verdict.cause}", severity=4)
        elif verdict.changed:
            self.out.log(now, "failsafe", state="update", reason=verdict.cause)
        if verdict.cleared:
            self.out.log(now, "failsafe", state="clear")
            self._intent(now, "failsafe_clear", "failsafe cleared")
        if verdict.request_hold:
            self._request_hold(now, verdict.cause)

    def _request_hold(self, now: float, why: str) -> None:
        if self.commander.target is None or not self.link.connected:
            return
        self.engagement.note_request(HOLD, now)
        self.out.send_all(self.commander.request_hold(now, self.hold_confirm_s()))
        self.out.log(now, "request", mode=HOLD, reason=why)

    def _intent(self, now: float, kind: str, text: str, severity: int = 6,
                value: float | None = None) -> None:
        """Operator intent: one place where state changes become words for a person."""
        self.out.intent(Intent(now, kind, text, severity, value))

    def _behind(self, behind: Behind | None, now: float) -> None:
        """Log a keep-up figure past its limit (the first ones, then every 100th)."""
        if behind is None:
            return
        self._behind_count += 1
        n = self._behind_count
        if n <= BEHIND_EVENTS_LOGGED or n % 100 == 0:
            self.out.defer(now, "behind", what=behind.what, value_s=round(behind.value_s, 3),
                           limit_s=behind.limit_s, count=n)

    def _log_estimate(self, now: float, est: OwnShipEstimate | None) -> None:
        if est is None or now - self._last_estimate_log_s < self.cfg.logs.estimate_every_s:
            return
        self._last_estimate_log_s = now
        frame = self.frame
        assert frame is not None
        lat, lon = frame.to_geodetic(est.x_m, est.y_m)
        self.out.log(now, "estimate", x_m=round(est.x_m, 3), y_m=round(est.y_m, 3),
                     lat_deg=round(lat, 8), lon_deg=round(lon, 8),
                     heading_deg=round(math.degrees(est.heading_enu_rad), 2),
                     speed_mps=round(est.speed_mps, 3), pos_std_m=round(est.pos_std_m, 3),
                     position_age_s=round(est.position_age_s, 3), valid=est.valid,
                     reason=est.reason)

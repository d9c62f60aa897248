"""The companion service: one asyncio task reads MAVLink, one times the guidance on vehicle time.

Bytes from the transport go through the sans-IO codec into the vehicle state machine, the
own-ship filter and the contact tracker. Every position report (at the guidance rate) runs one
guidance cycle at once, so a target leaves a few hundred microseconds after the telemetry that
caused it; a timer runs the cycle when telemetry stops, so silence is noticed and held on.
Everything is timed on the vehicle's clock (service.clock), which is what lets the same
service run a simulator at 20x speed-up unchanged.
"""

from __future__ import annotations

import asyncio
import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from papf_companion.estimation.contacts import ContactParams, ContactTracker
from papf_companion.estimation.cpa import cpa_tcpa
from papf_companion.estimation.decode import (
    decode_ais_vessel,
    decode_attitude,
    decode_global_position,
    decode_gps_quality,
    decode_gps_raw,
    decode_vfr_hud,
)
from papf_companion.estimation.ownship import OwnShipFilter, OwnShipFilterParams
from papf_companion.estimation.samples import Rejected
from papf_companion.geodesy import LocalFrame
from papf_companion.guidance.engagement import (
    BOOTING,
    GUIDED,
    HOLD,
    ArmRetry,
    EngagementPolicy,
)
from papf_companion.guidance.goals import GoalQueue
from papf_companion.guidance.safety import SafetyLayer
from papf_companion.mavlink import events as ev
from papf_companion.mavlink import messages as mm
from papf_companion.mavlink.codec import MavCodec
from papf_companion.mavlink.mission import MissionDownload, waypoints
from papf_companion.mavlink.tlog import TlogWriter
from papf_companion.mavlink.transport import LinkClosed, Transport, connect_with_retry
from papf_companion.mavlink.urls import parse_url
from papf_companion.mavlink.vehicle import VehicleLink
from papf_companion.planning import Goal, OwnShip, PlannerInputs, PlannerMemory, Status, plan
from papf_companion.planning.angles import wrap_pi
from papf_companion.planning.moving import MovingContact, MovingParams, moving_obstacles
from papf_companion.service.clock import VehicleClock
from papf_companion.service.config import ServiceConfig, chart_obstacles, waypoint_local
from papf_companion.service.eventlog import EventLog
from papf_companion.service.keepup import Behind, KeepUp
from papf_companion.service.records import plan_record

# MAVLink message ids the service asks for (ardupilotmega dialect).
MSG_GLOBAL_POSITION_INT = 33
MSG_ATTITUDE = 30
MSG_VFR_HUD = 74
MSG_GPS_RAW_INT = 24
MSG_AIS_VESSEL = 301
MSG_HOME_POSITION = 242
MSG_SYS_STATUS = 1
MSG_EKF_STATUS_REPORT = 193
# MAV_CMD ids whose results the service acts on
CMD_DO_SET_MODE = 176
CMD_COMPONENT_ARM_DISARM = 400
CMD_SET_MESSAGE_INTERVAL = 511
# REQUEST_DATA_STREAM fallback: the stream group (MAV_DATA_STREAM_*) carrying each message.
# AIS_VESSEL has no standard group (ArduPilot sends it in its ADSB group): no fallback.
STREAM_OF_MESSAGE = {
    MSG_GLOBAL_POSITION_INT: 6,  # POSITION
    MSG_ATTITUDE: 10,  # EXTRA1
    MSG_VFR_HUD: 11,  # EXTRA2
    MSG_GPS_RAW_INT: 2,  # EXTENDED_STATUS
    MSG_SYS_STATUS: 2,  # EXTENDED_STATUS
    MSG_EKF_STATUS_REPORT: 12,  # EXTRA3
}
READINESS_RATE_HZ = 1.0
"""EKF_STATUS_REPORT rate under takeover: what says when the vehicle can arm."""
PARAMS_NEEDED = ("WP_SPEED",)
PARAMS_OPTIONAL = ("GUID_TIMEOUT",)
"""Asked for once: Copter has GUID_TIMEOUT, Rover's guided timeout is fixed in firmware."""
CYCLE_GATE = 0.8
"""A position report starts a cycle once this fraction of a period has passed."""
EXIT_LINGER_S = 2.0
"""Lockstep: vehicle seconds the service keeps answering after deciding to stop, so a HOLD it
asked for takes effect while it still watches (the simulator runs that long more). In every
clock mode it also stays until that HOLD is confirmed (see _may_leave)."""
LOCKSTEP_MISSING_S = 2.0
"""Lockstep: vehicle seconds of telemetry without a TIMESYNC request before the service says
the vehicle is not in lockstep and runs its timers on the telemetry instead."""
DEFAULT_GUID_TIMEOUT_S = 3.0
"""ArduRover's guided timeout (fixed in its firmware; it has no GUID_TIMEOUT parameter), used
unless the vehicle has a GUID_TIMEOUT parameter of its own."""
READINESS_REPORT_WAIT_S = 5.0
"""Takeover: vehicle seconds after the link comes up to wait for EKF_STATUS_REPORT or the
SYS_STATUS pre-arm bit before asking an autopilot that reports neither."""
ARM_REFUSAL_PREFIXES = ("PreArm:", "Arm:")
"""ArduPilot's STATUSTEXT prefixes for a failed pre-arm check and for a refused arm."""
BEHIND_EVENTS_LOGGED = 20
"""`behind` events logged one by one; after that every 100th (all are counted)."""


@dataclass
class _HoldWait:
    """A HOLD we asked for, until the vehicle has acknowledged it and its heartbeat shows it
    (or `deadline_s` of vehicle time passes): leaving before that can lose it."""

    deadline_s: float
    acked: bool = False
    refused: bool = False


@dataclass
class ServiceStatus:
    """What the service is doing, for progress displays and the final summary."""

    t_s: float = 0.0
    link_up: bool = False
    mode: str | None = None
    armed: bool | None = None
    engaged: bool = False
    goal_index: int = 0
    goals_total: int = 0
    goals_reached: int = 0
    finished: bool = False
    x_m: float = math.nan
    y_m: float = math.nan
    speed_mps: float = math.nan
    planner_status: str = ""
    failsafe: str = ""
    contacts: int = 0
    failsafe_events: list[dict[str, Any]] = field(default_factory=list)
    cycles: int = 0


class CompanionService:
    """The whole service; `run(stop)` drives it until `stop` is set (or the goals are done)."""

    def __init__(self, cfg: ServiceConfig, *, log_dir: Path | None = None,
                 progress: Callable[[ServiceStatus], None] | None = None,
                 exit_when_done: bool = False,
                 wall: Callable[[], float] = time.monotonic) -> None:
        self.cfg = cfg
        self.wall = wall
        self.progress = progress
        self.exit_when_done = exit_when_done
        self.endpoint = parse_url(cfg.connection.url)
        conn = cfg.connection
        self.codec = MavCodec(conn.source_system, conn.source_component, signing=conn.signing)
        self.link = VehicleLink(system_id=conn.source_system,
                                target_system=conn.source_system,
                                component_id=conn.source_component,
                                link_timeout_s=conn.link_timeout_s,
                                command_timeout_s=conn.command_timeout_s,
                                command_retries=conn.command_retries,
                                autopilot_component=conn.autopilot_component,
                                autopilot_ids=conn.autopilot_ids)
        self.clock = VehicleClock(cfg.clock.time_scale, lockstep=cfg.clock.lockstep,
                                  silence_grace_s=cfg.clock.silence_grace_s)
        k = cfg.keepup
        self.keepup = KeepUp(k.max_telemetry_age_s, k.max_target_interval_s,
                             k.failsafe_gap_fraction)
        self._behind_count = 0
        self._position_lag_s = 0.0
        self._release_at_s: float | None = None
        """Stopping: before this vehicle time the service may not leave (see _may_leave)."""
        self._planner_cpu_s = 0.0
        self._last_timesync_s: float | None = None
        self._lockstep_warned = False
        self._batching = False
        self._cycle_pending = False
        self._cpu_start_s = time.process_time()
        log_dir = log_dir if log_dir is not None else cfg.logs.dir
        self.log_dir = log_dir
        self.tlog = TlogWriter(log_dir / "companion.tlog") if (log_dir and cfg.logs.tlog) else None
        self.events = EventLog(log_dir / "events.jsonl" if (log_dir and cfg.logs.events) else None)
        g = cfg.guidance
        self.engagement = EngagementPolicy(g.engagement, g.arm, ArmRetry(
            g.arm_attempts, g.arm_retry_s, g.arm_retry_max_s))
        self._link_up_s: float | None = None
        self._readiness_reason: str | None = None
        self._arm_refusals: set[str] = set()
        self._last_arm_refusal = ""
        self._guid_timeout_logged: tuple[float, str] | None = None
        self._hold_wait: _HoldWait | None = None
        self.safety = SafetyLayer(cfg.guidance.on_failsafe == "hold",
                                  cfg.guidance.max_estimate_age_s)
        self.moving_params = MovingParams(**cfg.contacts)
        self.static = chart_obstacles(cfg)
        self.static_raw = chart_obstacles(cfg, margin_m=0.0)
        self.status = ServiceStatus()
        self.transport: Transport | None = None
        self.frame: LocalFrame | None = LocalFrame(*cfg.origin) if cfg.origin else None
        self.filter: OwnShipFilter | None = None
        self.tracker: ContactTracker | None = None
        self.goals: GoalQueue | None = None
        self.mission: MissionDownload | None = None
        self.memory = PlannerMemory()
        self.encounters: Any = None
        self._ref_heading_enu_rad: float | None = None
        self._ref_speed_mps = 0.0
        self._period_s = 1.0 / cfg.guidance.rate_hz
        self._last_cycle_s = -math.inf
        self._last_heartbeat_s = -math.inf
        self._last_estimate_log_s = -math.inf
        self._interval_queue: list[tuple[int, float]] = []
        self._interval_current: tuple[int, float] | None = None
        self._done = asyncio.Event()
        self._guid_timeout_warned = False
        self._rejected_counts: dict[str, int] = {}
        self._has_steered = False
        self._stopping = False
        self._faults = 0
        self._wp_speed_warned = False
        self._connect_errors = 0
        self._deferred: list[tuple[str, dict[str, Any]]] = []
        if self.frame is not None:
            self._make_estimators(self.frame)
        if cfg.goals.source == "config" and self.frame is not None:
            self._set_goals([Goal(*waypoint_local(w, self.frame), w.acceptance_radius_m)
                             for w in cfg.goals.waypoints])

    # --- set-up ---------------------------------------------------------------------------
    def _make_estimators(self, frame: LocalFrame) -> None:
        self.frame = frame
        self.filter = OwnShipFilter(frame, OwnShipFilterParams(**self.cfg.filter))
        self.tracker = ContactTracker(ContactParams(**self.cfg.contact_tracking), frame)

    def _set_goals(self, goals: list[Goal]) -> None:
        if self.goals is not None and tuple(goals) == self.goals.goals:
            return  # the same mission again (a re-download after a reconnect): keep our place
        self.goals = GoalQueue(goals)
        self.status.goals_total = len(goals)
        self.status.goal_index = 0
        self.status.goals_reached = 0
        self.status.finished = False
        self.memory = PlannerMemory()
        blocked = []
        for i, g in enumerate(goals):
            hit = self.static.first_within(g.x_m, g.y_m, self.cfg.planner.goal_clearance_m)
            if hit is not None:
                blocked.append(f"goal {i} ({g.x_m:.1f}, {g.y_m:.1f}) is inside obstacle "
                               f"{self.static.names[hit]!r}")
        self._event("goals", goals=[{"x_m": g.x_m, "y_m": g.y_m,
                                     "acceptance_radius_m": g.acceptance_radius_m}
                                    for g in goals], problems=blocked)

    def _origin_from(self, lat_deg: float, lon_deg: float, why: str) -> None:
        if self.frame is not None:
            return
        frame = LocalFrame(lat_deg, lon_deg)
        self._make_estimators(frame)
        self._event("origin", lat_deg=lat_deg, lon_deg=lon_deg, source=why)
        if self.cfg.goals.source == "config":
            self._set_goals([Goal(*waypoint_local(w, frame), w.acceptance_radius_m)
                             for w in self.cfg.goals.waypoints])
        self._log_chart()

    def _log_chart(self) -> None:
        if self.frame is None:
            return
        obstacles = []
        for name, poly in zip(self.cfg.chart.names, self.cfg.chart.polygons, strict=True):
            ring = [list(self.frame.to_geodetic(x, y)) for x, y in poly.exterior.coords]
            obstacles.append({"name": name, "polygon_ll": [[round(a, 8), round(b, 8)]
                                                             for a, b in ring]})
        self._event("chart", obstacles=obstacles, margin_m=self.cfg.chart.margin_m,
                    safety_margin_m=self.moving_params.safety_margin_m)

    # --- time and logging -----------------------------------------------------------------
    def now_s(self) -> float:
        return self.clock.now_s(self.wall())

    def _event(self, kind: str, **fields: Any) -> None:
        self.events.write(self.now_s(), kind, **fields)

    def _send(self, msg: Any) -> None:
        data = self.codec.encode(msg)
        if self.transport is None:
            return  # not connected: nothing is sent, so nothing is logged as sent
        self.transport.send(data)
        if self.tlog is not None:
            self.tlog.write(data, time.time())

    def _send_all(self, msgs: list[Any]) -> None:
        for msg in msgs:
            self._send(msg)

    # --- the run --------------------------------------------------------------------------
    async def run(self, stop: asyncio.Event) -> ServiceStatus:
        """Run until `stop` is set; on the way out stop commanding and request HOLD."""
        self._event("start", url=str(self.endpoint), config=self.cfg.source,
                    origin=({"lat_deg": self.cfg.origin[0], "lon_deg": self.cfg.origin[1]}
                            if self.cfg.origin else None),
                    engagement=self.cfg.guidance.engagement, command=self.cfg.guidance.command,
                    rate_hz=self.cfg.guidance.rate_hz, time_scale=self.cfg.clock.time_scale)
        self._log_chart()
        self._cpu_start_s = time.process_time()
        io_task = asyncio.create_task(self._io_loop(stop))
        timer_task = asyncio.create_task(self._timer_loop(stop))
        stop_task = asyncio.create_task(stop.wait())
        done_task = asyncio.create_task(self._done.wait())
        try:
            await asyncio.wait({stop_task, done_task, io_task, timer_task},
                               return_when=asyncio.FIRST_COMPLETED)
            for task in (io_task, timer_task):
                if task.done() and task.exception() is not None:
                    raise task.exception()  # type: ignore[misc]
        finally:
            await self._shutdown()
            for task in (io_task, timer_task, stop_task, done_task):
                task.cancel()
            await asyncio.gather(io_task, timer_task, stop_task, done_task,
                                 return_exceptions=True)
            self._close_logs()
        return self.status

    async def _io_loop(self, stop: asyncio.Event) -> None:
        while not stop.is_set():
            transport = await connect_with_retry(self.endpoint, stop,
                                                 on_error=self._connect_error)
            if transport is None:
                return
            self.transport = transport
            self._connect_errors = 0
            self._event("transport", state="open", peer=transport.peer)
            if self.cfg.clock.lockstep:
                # join the simulator's lockstep: a TIMESYNC request (see docs/sitl_boat.md)
                self._send(mm.timesync(0, round(self.now_s() * 1e9)))
            try:
                while True:
                    data = await transport.recv()
                    self.on_bytes(data)
            except LinkClosed as exc:
                self._event("transport", state="closed", reason=str(exc) or "peer closed")
            finally:
                self.transport = None
                await transport.close()
            self._link_down("transport closed")

    def _connect_error(self, exc: BaseException) -> None:
        """Say why the link does not open (first time, then now and then), and keep trying."""
        self._connect_errors += 1
        n = self._connect_errors
        if n == 1 or n % 50 == 0:
            self._event("transport", state="error", error=str(exc), attempts=n)
            print(f"papf-companion: cannot open {self.endpoint}: {exc} (attempt {n}; "
                  f"retrying)", file=sys.stderr, flush=True)

    async def _timer_loop(self, stop: asyncio.Event) -> None:
        """The clock's own work. In lockstep the vehicle's TIMESYNC requests drive it (so it
        runs at the same vehicle times whatever the load); the timer only takes over when
        the link has gone silent for the clock's grace."""
        lockstep = self.cfg.clock.lockstep
        while not stop.is_set():
            await asyncio.sleep(self.clock.wall_interval_s(self._period_s / 2))
            if not lockstep or self.clock.silent(self.wall()):
                self.tick()

    # --- inputs ---------------------------------------------------------------------------
    def on_bytes(self, data: bytes) -> None:
        """Feed received bytes; a position report in them runs one guidance cycle, after all
        of them are handled.

        A machine that fell behind reads a backlog in one go: it then plans once, on the
        newest position and heading and on the vehicle's newest time (so the gap since the
        last target is measured as the vehicle lived it), instead of once per stale report.
        In lockstep the cycle waits for the TIMESYNC request that ends the simulator's
        frame, so how TCP happens to cut the bytes never changes what is decided.
        """
        stamp = time.time()
        self._batching = True
        try:
            for msg in self.codec.feed(data):
                if self.tlog is not None:
                    self.tlog.write(msg.get_msgbuf(), stamp)
                try:
                    self.on_message(msg)
                except Exception as exc:  # a message we cannot handle must not end the service
                    self._fault(f"handling {msg.get_type()}", exc)
        finally:
            self._batching = False
        if not self._timesync_driven:
            self._run_pending_cycle()

    @property
    def _timesync_driven(self) -> bool:
        """Lockstep with a vehicle that ends its frames with TIMESYNC requests."""
        return self.cfg.clock.lockstep and not self._lockstep_warned

    def _run_pending_cycle(self) -> None:
        if self._cycle_pending:
            self._cycle_pending = False
            self._guarded_cycle(self.now_s())

    def _fault(self, where: str, exc: BaseException) -> None:
        """An unexpected error: log it, stop steering and hold (the safe state), go on."""
        self._faults += 1
        if self._faults <= 20 or self._faults % 1000 == 0:
            self._event("error", where=where, error=f"{type(exc).__name__}: {exc}",
                        count=self._faults)
            print(f"papf-companion: internal error while {where}: {type(exc).__name__}: "
                  f"{exc}", file=sys.stderr, flush=True)
        if self.status.engaged or self._has_steered:
            self.status.engaged = False
            self._safety(self.now_s(), f"internal error while {where}", True)

    def on_message(self, msg: Any) -> None:
        kind = msg.get_type()
        src_sys = msg.get_srcSystem()
        src_comp = msg.get_srcComponent()
        boot_ms = getattr(msg, "time_boot_ms", None)
        from_vehicle = (self.link.target_system in (None, src_sys)
                        and self.link.target_component in (None, src_comp))
        if kind == "TIMESYNC":
            if from_vehicle:
                self._timesync(msg)
            return
        if boot_ms is not None and from_vehicle and self.link.target_system is not None:
            step = self.clock.observe(int(boot_ms), self.wall())  # VehicleLink reports reboots
            if step:
                self._rebase(step)
        now = self.now_s()
        for event in self.link.on_message(msg, now):
            self._on_link_event(event, now)
        if not from_vehicle or self.link.target_system is None:
            return
        if boot_ms is not None and self.cfg.clock.lockstep:
            self._lockstep_fallback(now)
        if self.mission is not None and not self.mission.done and not self.mission.failed:
            self._send_all(self.mission.on_message(msg, now))
            self._check_mission(now)
        if kind == "GLOBAL_POSITION_INT":
            self._position_lag_s = self.clock.last_lag_s
            self._position(decode_global_position(msg), self._sample_time(msg),
                           "GLOBAL_POSITION_INT")
            # One cycle per period even if the stream runs faster (a ground station on the
            # same link may raise it): the planner's dt_s is the period.
            if now - self._last_cycle_s >= CYCLE_GATE * self._period_s:
                if self._batching:
                    self._cycle_pending = True
                else:
                    self._guarded_cycle(now)
        elif kind == "GPS_RAW_INT":
            t = self._sample_time(msg)
            quality = decode_gps_quality(msg)
            if self.filter is not None and not isinstance(quality, Rejected):
                self.filter.update_quality(quality, t)
            self._position(decode_gps_raw(msg), t, "GPS_RAW_INT")
        elif kind == "ATTITUDE":
            self._heading(decode_attitude(msg), self._sample_time(msg), "ATTITUDE")
        elif kind == "VFR_HUD":
            self._heading(decode_vfr_hud(msg), self._sample_time(msg), "VFR_HUD")
        elif kind == "AIS_VESSEL":
            self._ais(msg, self._sample_time(msg))
        elif kind == "HOME_POSITION":
            self._origin_from(msg.latitude / 1e7, msg.longitude / 1e7, "HOME_POSITION")

    def _timesync(self, msg: Any) -> None:
        """Answer the vehicle's TIMESYNC requests (tc1 = our vehicle-time clock in ns).

        In lockstep each request ends what the simulator sent in one go, and its ts1 is the
        vehicle's boot time in ns: the clock takes it, the timers run at that time (so what
        they send is part of this answer), and the answer goes out last, after everything
        the service had to say. Leaving, the service stops answering at a vehicle time fixed
        when it decided to leave, so the simulator stops at the same frame in every run.
        """
        if int(msg.tc1) != 0:
            return  # the answer to a request of ours
        ts1 = int(msg.ts1)
        if self.cfg.clock.lockstep:
            if ts1 >= 0:
                step = self.clock.observe(ts1 // 1_000_000, self.wall())
                if step:
                    self._rebase(step)
            now = self.now_s()
            self._last_timesync_s = now
            if self._release_at_s is not None and self._may_leave(now):
                self._cycle_pending = False
                return
            self._run_pending_cycle()
            try:
                self.tick()
            except Exception as exc:  # the answer must still go, or the simulator waits
                self._fault("running the timers", exc)
        # tc1 0 would read as another request: at vehicle time 0 the answer says 1 ns
        self._send(mm.timesync(max(1, round(self.now_s() * 1e9)), ts1))

    def _lockstep_fallback(self, now: float) -> None:
        """`clock.lockstep` is set but the vehicle sends no TIMESYNC requests (it is not a
        simulator in lockstep): say so once, and let its messages drive the timers."""
        last = self._last_timesync_s
        if last is None:
            self._last_timesync_s = now
            return
        if now - last <= LOCKSTEP_MISSING_S:
            return
        if not self._lockstep_warned:
            self._lockstep_warned = True
            text = (f"clock.lockstep is set but the vehicle sent no TIMESYNC request for "
                    f"{LOCKSTEP_MISSING_S:g} s: not a simulator in --lockstep? Set "
                    f"clock.lockstep: false for a real vehicle")
            self._event("warning", text=text)
            print(f"papf-companion: warning: {text}", file=sys.stderr, flush=True)
        self.tick()

    def _rebase(self, step_s: float) -> None:
        """The vehicle clock stepped (first sync, a pause, a reboot): move our timers along.

        They hold vehicle times; left alone, a step back would put them in the future and
        silence the heartbeat, the guidance and the link check for as long as the step.
        """
        self._last_cycle_s += step_s
        self._last_heartbeat_s += step_s
        self._last_estimate_log_s += step_s
        if self.link.last_heartbeat_s is not None:
            self.link.last_heartbeat_s += step_s
        if self._link_up_s is not None:
            self._link_up_s += step_s
        if self._hold_wait is not None:
            self._hold_wait.deadline_s += step_s
        self.engagement.rebase(step_s)

    def _sample_time(self, msg: Any) -> float:
        """When a sample was measured, on the vehicle's clock: its own time_boot_ms, else the
        newest vehicle time seen (never the extrapolated clock: a backlog must age)."""
        boot_ms = getattr(msg, "time_boot_ms", None)
        if boot_ms is not None:
            return int(boot_ms) / 1000.0
        newest = self.clock.last_observed_s
        return newest if newest is not None else self.now_s()

    def _position(self, sample: Any, now: float, source: str) -> None:
        if isinstance(sample, Rejected):
            self._reject(source, sample, now)
            return
        if self.filter is None:
            self._origin_from(sample.lat_deg, sample.lon_deg, f"first {source} fix")
        assert self.filter is not None
        result = self.filter.update_position(sample, now)
        self._filter_result(source, result)

    def _heading(self, sample: Any, now: float, source: str) -> None:
        if isinstance(sample, Rejected):
            self._reject(source, sample, now)
            return
        if self.filter is not None:
            self._filter_result(source, self.filter.update_heading(sample, now))

    def _ais(self, msg: Any, now: float) -> None:
        sample = decode_ais_vessel(msg)
        if isinstance(sample, Rejected):
            self._reject("AIS_VESSEL", sample, now)
            return
        if self.tracker is None:
            return
        result = self.tracker.update(sample, now)
        self._filter_result("AIS_VESSEL", result, mmsi=sample.mmsi)
        if not result.accepted:
            return
        self._log_contact(sample, now)

    def _log_contact(self, sample: Any, now: float) -> None:
        """One `contact` event per accepted report: the report's own lat/lon, the track's
        velocity, and CPA/TCPA against the own-ship estimate."""
        assert self.tracker is not None
        track = self.tracker.track(sample.mmsi, now)
        if track is None:
            return
        est = self.filter.estimate(now) if self.filter is not None else None
        cpa = tcpa = None
        if est is not None:
            cpa, tcpa = cpa_tcpa((est.x_m, est.y_m), (est.vx_mps, est.vy_mps),
                                 (track.x_m, track.y_m), (track.vx_mps, track.vy_mps))
        self._event("contact", mmsi=sample.mmsi, name=track.name,
                    lat_deg=round(sample.lat_deg, 8), lon_deg=round(sample.lon_deg, 8),
                    x_m=round(track.x_m, 2), y_m=round(track.y_m, 2),
                    speed_mps=round(track.speed_mps, 3),
                    course_deg=round(math.degrees(track.course_enu_rad), 2),
                    length_m=track.length_m, beam_m=track.beam_m,
                    cpa_m=None if cpa is None else round(cpa, 2),
                    tcpa_s=None if tcpa is None else round(tcpa, 2))

    def _filter_result(self, source: str, result: Any, **extra: Any) -> None:
        """Log what a filter refused (gated jumps, resets); stand-by sources are not news."""
        if result.reset:
            self._event("filter_reset", message=source, reason=result.reason, **extra)
        elif not result.accepted and not result.ignored:
            self._reject(source, Rejected("innovation", None, result.reason), self.now_s())


    def _reject(self, source: str, rej: Rejected, now: float) -> None:
        counts = self._rejected_counts
        key = f"{source}.{rej.field}"
        counts[key] = counts.get(key, 0) + 1
        if counts[key] in (1, 10, 100, 1000) or counts[key] % 10000 == 0:
            self._event("rejected", message=source, field=rej.field, value=repr(rej.value),
                        reason=rej.reason, count=counts[key])

    # --- vehicle events -------------------------------------------------------------------
    def _on_link_event(self, event: Any, now: float) -> None:
        if isinstance(event, ev.LinkUp):
            self._event("link", state="up", target_system=event.target_system,
                        target_component=event.target_component)
            self._on_link_up(now)
        elif isinstance(event, ev.LinkLost):
            self._link_down(f"no heartbeat for {event.silence_s:.1f} s")
        elif isinstance(event, ev.ModeChanged):
            operator = self.engagement.on_mode_changed(event.old, event.new, now)
            self.status.mode = event.new
            self._event("mode", old=event.old, new=event.new,
                        by="operator" if operator else (
                            "vehicle" if event.old in (None, BOOTING) else "service"))
            if operator:
                self.safety.reset_latch()
                self._ref_heading_enu_rad = None
                self._has_steered = False
        elif isinstance(event, ev.ArmedChanged):
            self.status.armed = event.armed
            operator = self.engagement.on_armed_changed(event.armed, now)
            self._event("armed", armed=event.armed, by="operator" if operator else "vehicle")
            if operator:
                self._has_steered = False
        elif isinstance(event, ev.CommandResult):
            self._event("command_result", command=event.command, result=event.result,
                        accepted=event.accepted, timed_out=event.timed_out)
            if event.command == CMD_SET_MESSAGE_INTERVAL:
                self._interval_result(event.accepted, now)
            elif event.command == CMD_COMPONENT_ARM_DISARM:
                self._arm_result(event, now)
            elif event.command == CMD_DO_SET_MODE and self._hold_wait:
                self._hold_wait.acked = event.accepted
                self._hold_wait.refused = not event.accepted and not event.timed_out
        elif isinstance(event, ev.ParamReceived):
            self._event("param", name=event.name, value=event.value)
            if event.name == "GUID_TIMEOUT":
                self._log_guid_timeout()
            if event.name == "WP_SPEED":
                self._wp_speed_warned = False
        elif isinstance(event, ev.ParamRequestFailed):
            if event.name == "GUID_TIMEOUT":
                self._log_guid_timeout()  # Rover: none; its timeout is fixed in firmware
            else:
                self._event("warning", text=f"parameter {event.name} not received after "
                                            f"{event.attempts} requests")
        elif isinstance(event, ev.StatusText):
            self._event("statustext", severity=event.severity, text=event.text)
            if event.text.startswith(ARM_REFUSAL_PREFIXES):
                self._arm_refusal(event.text)
        elif isinstance(event, ev.VehicleRebooted):
            self._event("vehicle_rebooted")
            # Everything timed on the old boot clock is void: filters and tracks start over.
            if self.frame is not None:
                self._make_estimators(self.frame)
            self.memory = PlannerMemory()
            self.encounters = None
            self._ref_heading_enu_rad = None
            self._has_steered = False
            self._on_link_up(now)

    def _on_link_up(self, now: float) -> None:
        ts, tc = self.link.target_system, self.link.target_component
        assert ts is not None and tc is not None
        t = self.cfg.telemetry
        wanted = [(MSG_GLOBAL_POSITION_INT, t.position_rate_hz), (MSG_ATTITUDE, t.attitude_rate_hz),
                  (MSG_VFR_HUD, t.vfr_hud_rate_hz), (MSG_GPS_RAW_INT, t.gps_raw_rate_hz)]
        if t.ais:
            wanted.append((MSG_AIS_VESSEL, t.ais_rate_hz))
        if self.engagement.policy == "takeover":
            # what says when the vehicle can arm; SYS_STATUS shares GPS_RAW_INT's stream group
            wanted += [(MSG_SYS_STATUS, t.gps_raw_rate_hz),
                       (MSG_EKF_STATUS_REPORT, READINESS_RATE_HZ)]
        self._link_up_s = now
        # One request at a time: an ack names only the command, so the next waits for it.
        self._interval_queue = list(wanted)
        self._interval_current = None
        self._next_interval(now)
        self._send(mm.command_long(ts, tc, 512, MSG_HOME_POSITION))
        self._send_all(self.link.request_params(list(PARAMS_NEEDED), now))
        self._send_all(self.link.request_params(list(PARAMS_OPTIONAL), now, retries=0))
        if self.cfg.goals.source == "mission":
            self.mission = MissionDownload(ts, tc, system_id=self.cfg.connection.source_system,
                                           component_id=self.cfg.connection.source_component)
            self._send_all(self.mission.start(now))
            self._event("mission", state="downloading")

    def _next_interval(self, now: float) -> None:
        ts, tc = self.link.target_system, self.link.target_component
        if ts is None or tc is None or not self._interval_queue:
            self._interval_current = None
            return
        msg_id, rate = self._interval_queue.pop(0)
        self._interval_current = (msg_id, rate)
        self._send_all(self.link.send_command(mm.set_message_interval(ts, tc, msg_id, rate), now))

    def _interval_result(self, accepted: bool, now: float) -> None:
        """SET_MESSAGE_INTERVAL answered (or timed out): fall back for that message only."""
        current = self._interval_current
        if current is not None and not accepted:
            self._request_stream_fallback(*current)
        self._next_interval(now)

    def _request_stream_fallback(self, msg_id: int, rate_hz: float) -> None:
        """REQUEST_DATA_STREAM for the group that carries `msg_id` (older firmware)."""
        ts, tc = self.link.target_system, self.link.target_component
        if ts is None or tc is None:
            return
        stream_id = STREAM_OF_MESSAGE.get(msg_id)
        if stream_id is None:
            self._event("warning", text=f"message {msg_id} could not be requested: the "
                                        "autopilot refused SET_MESSAGE_INTERVAL for it")
            return
        self._send(mm.request_data_stream(ts, tc, stream_id, rate_hz))
        self._event("telemetry", fallback="REQUEST_DATA_STREAM", message_id=msg_id,
                    stream_id=stream_id)

    def _log_guid_timeout(self) -> None:
        """Say which guided timeout the service works with, and where it came from (once
        per change): the vehicle's GUID_TIMEOUT parameter where it has one, else Rover's
        fixed 3 s."""
        value = self.link.params.get("GUID_TIMEOUT")
        timeout_s = self._guid_timeout_s()
        if value is None:
            source = "fixed in firmware: the vehicle has no GUID_TIMEOUT parameter"
        elif timeout_s == value:
            source = "GUID_TIMEOUT parameter"
        else:
            source = f"default: GUID_TIMEOUT is {value!r}"
        if self._guid_timeout_logged != (timeout_s, source):
            self._guid_timeout_logged = (timeout_s, source)
            self._event("guid_timeout", timeout_s=timeout_s, source=source)
        self._check_guid_timeout(timeout_s)

    def _check_guid_timeout(self, guid_timeout_s: float) -> None:
        if self._period_s > guid_timeout_s / 3 and not self._guid_timeout_warned:
            self._guid_timeout_warned = True
            self._event("warning", text=f"guidance period {self._period_s:g} s is not well "
                                        f"inside the guided timeout {guid_timeout_s:g} s")

    def _check_mission(self, now: float) -> None:
        m = self.mission
        if m is None:
            return
        if m.failed:
            self._event("mission", state="failed", error=m.error)
            return
        if not m.done:
            return
        items = waypoints(m.items)
        if self.frame is None and items:
            self._origin_from(items[0].lat_deg, items[0].lon_deg, "mission")
        assert self.frame is not None
        goals = []
        for item in items:
            x, y = self.frame.to_local(item.lat_deg, item.lon_deg)
            radius = item.param2 if item.param2 > 0 else self.cfg.goals.acceptance_radius_m
            goals.append(Goal(x, y, radius))
        self._event("mission", state="downloaded", items=len(m.items), waypoints=len(goals))
        self._set_goals(goals)

    def _link_down(self, why: str) -> None:
        if self.status.link_up or why.startswith("transport"):
            self._event("link", state="lost", reason=why)
        self.status.link_up = False
        self._ref_heading_enu_rad = None

    # --- the clock ------------------------------------------------------------------------
    def tick(self) -> None:
        """Timer work: heartbeat, command retries, link timeout, and cycles when data stops."""
        now = self.now_s()
        period = 1.0 / self.cfg.connection.heartbeat_rate_hz
        if now - self._last_heartbeat_s >= period:
            # on a fixed schedule (not "now + period"), so the rate does not drift low
            late = now - self._last_heartbeat_s - period
            self._last_heartbeat_s = now - late if late < period else now
            self._send(mm.companion_heartbeat())
        events, msgs = self.link.tick(now)
        self._send_all(msgs)
        for event in events:
            self._on_link_event(event, now)
        if self.mission is not None and not self.mission.done and not self.mission.failed:
            self._send_all(self.mission.tick(now))
            self._check_mission(now)
        if now - self._last_cycle_s >= 1.5 * self._period_s:
            self._guarded_cycle(now)

    def _guarded_cycle(self, now: float) -> None:
        try:
            self.cycle(now)
        except Exception as exc:
            self._fault("running a guidance cycle", exc)

    # --- one guidance cycle ---------------------------------------------------------------
    def cycle(self, now: float) -> None:
        """Estimate, decide, plan, command: the service's one job, every period."""
        if self._stopping:
            return  # shutting down: nothing more is commanded
        self._last_cycle_s = now
        st = self.status
        st.cycles += 1
        st.t_s = now
        st.link_up = self.link.connected and self.transport is not None
        st.mode = self.link.mode_name
        st.armed = self.link.armed
        est = self.filter.estimate(now) if self.filter is not None else None
        if self.tracker is not None:
            for mmsi in self.tracker.expire(now):
                self._event("contact_lost", mmsi=mmsi)
        if est is not None:
            st.x_m, st.y_m, st.speed_mps = est.x_m, est.y_m, est.speed_mps
        sent_before = self.keepup.targets_sent
        try:
            self._decide_and_steer(now, est)
        finally:
            if self.keepup.targets_sent == sent_before:
                self.keepup.steering_stopped()
            # Logging waits until the target has gone: it is not on the latency path.
            for kind, fields in self._deferred:
                self.events.write(now, kind, **fields)
            self._deferred.clear()
            self._log_estimate(now, est)
            self._report()

    def _decide_and_steer(self, now: float, est: Any) -> None:
        st = self.status
        newest = self.clock.last_observed_s
        cause = self.safety.check_inputs(
            st.link_up,
            est is not None and est.valid,
            est.position_age_s if est is not None else math.inf,
            est.reason if est is not None else "no position yet",
            silence_s=now - newest if newest is not None else 0.0,
        )
        in_guided = st.mode == GUIDED
        # HOLD is ours to ask for only while we are the ones steering this vehicle: a vehicle
        # found in GUIDED when we start, before we ever commanded it, is left alone.
        ours = in_guided and self._has_steered
        goal = self.goals.current if self.goals is not None else None
        wp_speed_known = self._wp_speed() is not None
        ready = not cause and goal is not None and wp_speed_known
        decision = self.engagement.decide(st.mode, st.armed, now, ready,
                                          failsafe=bool(self.safety.cause),
                                          vehicle_ready=self._vehicle_ready(now))
        self._request(decision, now)
        if not decision.steer or goal is None or st.finished or not wp_speed_known:
            st.engaged = False
            # A cause that appears while not steering is still an episode worth reporting,
            # but a vehicle outside GUIDED is the operator's: never ask it for HOLD.
            self._safety(now, cause if (in_guided and st.armed) else "", ours)
            self._ref_heading_enu_rad = None
            return
        if not cause:
            cause = self.keepup.gap_cause(now, self._guid_timeout_s())
        if cause:
            st.engaged = False
            self._safety(now, cause, ours)
            self._ref_heading_enu_rad = None
            return
        assert est is not None
        self._behind(self.keepup.cycle(max(est.position_age_s, self._position_lag_s)), now)
        out = self._plan(est, goal, now)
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
        self._command(out.heading_enu_rad, out.speed_mps)

    def _guid_timeout_s(self) -> float:
        value = self.link.params.get("GUID_TIMEOUT")
        if value is None or not math.isfinite(value) or value <= 0:
            return DEFAULT_GUID_TIMEOUT_S
        return float(value)

    def _behind(self, behind: Behind | None, now: float) -> None:
        """Log a keep-up figure past its limit (the first ones, then every 100th)."""
        if behind is None:
            return
        self._behind_count += 1
        n = self._behind_count
        if n <= BEHIND_EVENTS_LOGGED or n % 100 == 0:
            self._deferred.append(("behind", dict(
                what=behind.what, value_s=round(behind.value_s, 3),
                limit_s=behind.limit_s, count=n)))

    def _log_estimate(self, now: float, est: Any) -> None:
        if est is None or now - self._last_estimate_log_s < self.cfg.logs.estimate_every_s:
            return
        self._last_estimate_log_s = now
        assert self.frame is not None
        lat, lon = self.frame.to_geodetic(est.x_m, est.y_m)
        self._event("estimate", x_m=round(est.x_m, 3), y_m=round(est.y_m, 3),
                    lat_deg=round(lat, 8), lon_deg=round(lon, 8),
                    heading_deg=round(math.degrees(est.heading_enu_rad), 2),
                    speed_mps=round(est.speed_mps, 3), pos_std_m=round(est.pos_std_m, 3),
                    position_age_s=round(est.position_age_s, 3), valid=est.valid,
                    reason=est.reason)

    def _plan(self, est: Any, goal: Goal, now: float) -> Any:
        """Build the planner's inputs (own ship on the heading reference), plan, log."""
        measured = est.heading_enu_rad
        ref = self._ref_heading_enu_rad
        if ref is None or abs(wrap_pi(ref - measured)) > self.cfg.guidance.max_heading_lag_rad:
            ref = measured
            self._ref_speed_mps = min(est.speed_mps, self.cfg.planner.max_speed_mps)
        own = OwnShip(est.x_m, est.y_m, ref, max(0.0, self._ref_speed_mps))
        contacts = []
        if self.tracker is not None:
            for t in self.tracker.tracks(now):
                contacts.append(MovingContact(str(t.mmsi), t.x_m, t.y_m, t.vx_mps, t.vy_mps,
                                              t.length_m, t.beam_m, t.heading_enu_rad))
        self.status.contacts = len(contacts)
        picture, self.encounters = moving_obstacles(
            own, (est.vx_mps, est.vy_mps), contacts, self.moving_params, self.encounters)
        inputs = PlannerInputs(own, goal, self.static, moving=picture.current,
                               predicted=picture.predicted)
        cpu0 = time.process_time()
        out, memory = plan(inputs, self.cfg.planner, self.memory)
        if out.status is Status.INSIDE_OBSTACLE and self.cfg.chart.margin_m > 0:
            # Inside the planning margin but outside the outline itself: steer out on the
            # true outlines (their field is steep this close) rather than stop and drift.
            raw = replace(inputs, obstacles=self.static_raw)
            out_raw, memory_raw = plan(raw, self.cfg.planner, self.memory)
            self._planner_cpu_s += time.process_time() - cpu0
            cpu0 = time.process_time()
            if out_raw.status is not Status.INSIDE_OBSTACLE:
                out, memory = out_raw, memory_raw
        self._planner_cpu_s += time.process_time() - cpu0
        self.memory = memory
        self._ref_heading_enu_rad = out.heading_enu_rad
        self._ref_speed_mps = out.speed_mps
        self._deferred.append(("plan", plan_record(out, est.x_m, est.y_m, picture.encounters)))
        return out

    def _wp_speed(self) -> float | None:
        """WP_SPEED when it is usable (finite, > 0); else None, reported once."""
        value = self.link.params.get("WP_SPEED")
        if value is None:
            return None
        if math.isfinite(value) and value > 0:
            return float(value)
        if not self._wp_speed_warned:
            self._wp_speed_warned = True
            self._event("warning", text=f"WP_SPEED is {value!r}: thrust cannot be scaled; "
                                        "set WP_SPEED > 0 on the autopilot (not steering)")
        return None

    def _command(self, heading_enu_rad: float, speed_mps: float) -> None:
        ts, tc = self.link.target_system, self.link.target_component
        assert ts is not None and tc is not None
        wp_speed = self._wp_speed()
        assert wp_speed is not None
        speed = min(speed_mps, wp_speed)
        now = self.now_s()
        boot_ms = int(now * 1000) & 0xFFFFFFFF
        if self.cfg.guidance.command == "attitude":
            msg = mm.attitude_target_heading(ts, tc, heading_enu_rad, speed, wp_speed, boot_ms)
        else:
            msg = mm.position_target_velocity_yaw(ts, tc, heading_enu_rad, speed, boot_ms)
        self._send(msg)
        self._behind(self.keepup.target_sent(now), now)

    def _goal_reached(self, now: float) -> None:
        assert self.goals is not None
        idx = self.goals.index
        nxt = self.goals.mark_reached(now)
        self.status.goals_reached = len(self.goals.reached_at_s)
        self.status.goal_index = self.goals.index
        self.memory = PlannerMemory()
        self._event("goal", index=idx, state="reached", next=None if nxt is None else
                    {"x_m": nxt.x_m, "y_m": nxt.y_m})
        if nxt is None:
            self.status.finished = True
            self.status.engaged = False
            self._has_steered = False
            self._event("finished", goals_reached=self.status.goals_reached)
            if self.cfg.guidance.at_last_goal == "hold":
                self._request_hold(now, "last goal reached")
            if self.exit_when_done:
                self.finish(now, "goals done")

    def _safety(self, now: float, cause: str, in_guided: bool) -> None:
        verdict = self.safety.verdict(now, cause, self.status.link_up, in_guided)
        self.status.failsafe = verdict.cause
        if verdict.started:
            record = {"t_s": round(now, 3), "reason": verdict.cause,
                      "action": "hold" if verdict.request_hold else "stop commanding"}
            self.status.failsafe_events.append(record)
            self._event("failsafe", state="start", reason=verdict.cause, action=record["action"],
                        latched=verdict.latched)
        elif verdict.changed:
            self._event("failsafe", state="update", reason=verdict.cause)
        if verdict.cleared:
            self._event("failsafe", state="clear")
        if verdict.request_hold:
            self._request_hold(now, verdict.cause)

    def _request_hold(self, now: float, why: str) -> None:
        ts, tc = self.link.target_system, self.link.target_component
        if ts is None or tc is None or not self.link.connected:
            return
        self.engagement.note_request(HOLD, now)
        self._hold_wait = _HoldWait(now + self._hold_confirm_s())
        self._send_all(self.link.send_command(mm.set_mode(ts, tc, mm.mode_number(HOLD)), now))
        self._event("request", mode=HOLD, reason=why)

    def _hold_confirm_s(self) -> float:
        """How long (vehicle time) a HOLD is waited for: the command's whole resend policy,
        and at least the exit linger."""
        c = self.cfg.connection
        return max(EXIT_LINGER_S, c.command_timeout_s * (c.command_retries + 1))

    def _hold_settled(self, now: float) -> bool:
        """No HOLD of ours is in doubt: none asked for, acknowledged and shown in the
        heartbeat (or the vehicle left GUIDED otherwise), refused, or given up on."""
        w = self._hold_wait
        if w is None or w.refused or now >= w.deadline_s:
            return True
        return w.acked and self.link.mode_name != GUIDED

    def _may_leave(self, now: float) -> bool:
        """Stopping: whether the service may go. In lockstep not before the release time
        (the simulator then stops at the same frame in every run); in every clock mode not
        while a HOLD is unconfirmed, since a vehicle drops what a closed link still held."""
        if self.cfg.clock.lockstep and self._release_at_s is not None \
                and now < self._release_at_s:
            return False
        return self._hold_settled(now)

    def _request(self, decision: Any, now: float) -> None:
        ts, tc = self.link.target_system, self.link.target_component
        if ts is None or tc is None:
            return
        if decision.request_mode:
            self.engagement.note_request(decision.request_mode, now)
            self._hold_wait = None  # the pending DO_SET_MODE is this one now
            self._send_all(self.link.send_command(
                mm.set_mode(ts, tc, mm.mode_number(decision.request_mode)), now))
            self._event("request", mode=decision.request_mode, reason=decision.reason)
        if decision.request_arm:
            self._send_all(self.link.send_command(mm.arm(ts, tc, True), now))
            self._event("request", arm=True, reason=decision.reason,
                        attempt=decision.arm_attempt, attempts=self.engagement.retry.attempts)

    # --- arming under takeover ------------------------------------------------------------
    def _vehicle_ready(self, now: float) -> bool | None:
        """Whether the vehicle reports itself armable (takeover only; None: it reports
        nothing, so the arm command is the question). A change is logged (`arming`)."""
        if not self.engagement.taking_over:
            return True
        readiness = self.link.readiness()
        ready, reason = readiness.ready, readiness.reason
        if ready is None and (self._link_up_s is None
                              or now - self._link_up_s < READINESS_REPORT_WAIT_S):
            ready, reason = False, "waiting for the vehicle's first readiness report"
        if reason != self._readiness_reason:
            self._readiness_reason = reason
            state = {True: "ready", False: "not_ready", None: "unknown"}[ready]
            self._event("arming", state=state, reason=reason)
        return ready

    def _arm_refusal(self, text: str) -> None:
        """A "PreArm: ..." or "Arm: ..." STATUSTEXT: while taking over, each text once
        (ArduPilot repeats failing pre-arm checks every 30 s)."""
        self._last_arm_refusal = text
        if self.engagement.taking_over and text not in self._arm_refusals:
            self._arm_refusals.add(text)
            self._event("arming", state="refused", text=text)

    def _arm_result(self, result: Any, now: float) -> None:
        """The answer to an arm command: under takeover a refusal is retried after a
        back-off, and the last one allowed hands arming to the operator."""
        p = self.engagement
        if p.on_arm_result(result.accepted, now):
            text = (f"takeover: the vehicle refused to arm {p.arm_attempts} times"
                    f"{': ' + self._last_arm_refusal if self._last_arm_refusal else ''}; "
                    "no more attempts: arm it and select GUIDED in the ground station")
            self._event("arming", state="gave_up", attempts=p.arm_attempts,
                        last_refusal=self._last_arm_refusal or None)
            print(f"papf-companion: {text}", file=sys.stderr, flush=True)
        elif not result.accepted and p.policy == "takeover":
            self._event("arming", state="retry", attempt=p.arm_attempts,
                        attempts=p.retry.attempts,
                        retry_in_s=round(p.retry.backoff_s(p.arm_attempts), 3))

    def _report(self) -> None:
        if self.progress is not None:
            self.progress(self.status)

    # --- the end --------------------------------------------------------------------------
    def finish(self, now: float, reason: str) -> None:
        """Leave in order from inside the message path (the goals are done, a limit is hit):
        what is decided here happens at the same vehicle time in every run."""
        self._begin_stop(now, reason)
        self._done.set()

    def _begin_stop(self, now: float, reason: str) -> bool:
        """Stop commanding; request HOLD when configured and we were guiding. Returns whether
        a HOLD was asked for. Only the first call acts."""
        if self._stopping:
            return False
        self._stopping = True
        was_guiding = self.status.engaged or (self.link.mode_name == GUIDED and self.link.armed)
        self.status.engaged = False
        self._release_at_s = now + EXIT_LINGER_S
        self._event("stopping", reason=reason)
        if (self.cfg.guidance.on_exit == "hold" and was_guiding and self.transport is not None
                and self.link.connected and not self.status.finished):
            self._request_hold(now, "service stopping")
            return True
        return False

    async def _shutdown(self) -> None:
        """Stop (see _begin_stop), stay until a HOLD is confirmed, log the figures."""
        self._begin_stop(self.now_s(), "stop requested")
        lockstep = self.cfg.clock.lockstep
        # Decided on vehicle time (_may_leave); the wall cap only ends the wait on a dead
        # link. In lockstep the simulator runs on only as we answer its TIMESYNC requests,
        # whose handling also re-sends an unacknowledged HOLD.
        wait_s = max(EXIT_LINGER_S, self._hold_confirm_s())
        deadline = (self.wall() + self.clock.wall_interval_s(wait_s) + 1.0
                    + (self.cfg.clock.silence_grace_s if lockstep else 0.0))
        while (self.transport is not None and self.wall() < deadline
               and not self._may_leave(self.now_s())):
            await asyncio.sleep(0.005 if lockstep else 0.02)
            if not lockstep:
                self._tick_link(self.now_s())  # the timer stops with a stop request
        self._event("keepup", cycles=self.status.cycles, **self.keepup.summary(),
                    cpu_s=round(time.process_time() - self._cpu_start_s, 3),
                    planner_cpu_s=round(self._planner_cpu_s, 3))
        self._event("stop", goals_reached=self.status.goals_reached,
                    failsafes=len(self.status.failsafe_events))

    def _tick_link(self, now: float) -> None:
        """The link's own timers alone: command re-sends and their results."""
        events, msgs = self.link.tick(now)
        self._send_all(msgs)
        for event in events:
            self._on_link_event(event, now)

    def _close_logs(self) -> None:
        self.events.close()
        if self.tlog is not None:
            self.tlog.close()

"""The companion service's asyncio shell: the transport, the clock, the lockstep handshake and
the logs around the guidance core (service.core), which makes every decision.

The shell's parts are mixins in their own modules: the link (service.connection), who drives
the timers (service.lockstep), the NMEA AIS feed (service.nmea_feed) and the logs
(service.shell_logs); this module ties them to the core.

One task reads MAVLink, one times the guidance on vehicle time. Bytes go through the sans-IO
codec into the core; what the core returns is sent (and written to the tlog) first, then
logged, so a target leaves a few hundred microseconds after the telemetry that caused it.
Everything is timed on the vehicle's clock (service.clock), which is what lets the same
service run a simulator at 20x speed-up unchanged.
"""

from __future__ import annotations

import asyncio
import sys
import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

from papf_companion.guidance.outputs import Intent, Outputs
from papf_companion.mavlink.boottime import REJECTED
from papf_companion.mavlink.codec import MavCodec
from papf_companion.mavlink.transport import ReconnectBackoff, RepeatLog, Transport
from papf_companion.mavlink.urls import parse_url
from papf_companion.mavlink.vehicle import VehicleLink
from papf_companion.nmea.reader import NmeaAisReader, NmeaSourceError
from papf_companion.service.baddata import BadDataReport
from papf_companion.service.clock import VehicleClock
from papf_companion.service.config import ServiceConfig
from papf_companion.service.connection import ConnectionMixin
from papf_companion.service.core import EXIT_LINGER_S, GuidanceCore
from papf_companion.service.keepup import KeepUp
from papf_companion.service.lockstep import LOCKSTEP_MISSING_S, LockstepMixin
from papf_companion.service.nmea_feed import NmeaFeedMixin
from papf_companion.service.shell_logs import BAD_DATA_PERIOD_S, ShellLogsMixin, open_logs
from papf_companion.service.status import ServiceStatus
from papf_companion.service.vehicle_time import VehicleTime

__all__ = ["BAD_DATA_PERIOD_S", "EXIT_LINGER_S", "LOCKSTEP_MISSING_S", "CompanionService",
           "NmeaSourceError", "ServiceStatus"]


class CompanionService(ConnectionMixin, LockstepMixin, NmeaFeedMixin, ShellLogsMixin):
    """The whole service; `run(stop)` drives it until `stop` is set (or the goals are done).

    `core` is the GuidanceCore; `on_intent` (optional) receives the core's operator intent.
    `shadow` (or `guidance.mode: shadow`): plan, log and tell, never command the vehicle.
    """

    SUPPORTS_SHADOW = True
    """Shadow mode is honoured (guidance.commanding.Commander sends nothing that moves)."""

    def __init__(self, cfg: ServiceConfig, *, log_dir: Path | None = None,
                 progress: Callable[[ServiceStatus], None] | None = None,
                 exit_when_done: bool = False,
                 wall: Callable[[], float] = time.monotonic,
                 shadow: bool = False,
                 on_intent: Callable[[Intent], None] | None = None) -> None:
        self.cfg = cfg
        self.wall = wall
        self.progress = progress
        self.on_intent = on_intent
        self.endpoint = parse_url(cfg.connection.url)
        conn = cfg.connection
        self.codec = MavCodec(conn.source_system, conn.source_component, signing=conn.signing)
        self.clock = VehicleClock(cfg.clock.time_scale, lockstep=cfg.clock.lockstep,
                                  silence_grace_s=cfg.clock.silence_grace_s)
        log_dir = log_dir if log_dir is not None else cfg.logs.dir
        self.log_dir = log_dir
        self.tlog, self.events = open_logs(cfg.logs, log_dir)
        self.done = asyncio.Event()
        """Set when the core decides to leave (the goals are done, `finish`)."""
        self._transport: Transport | None = None
        self._last_timesync_s: float | None = None
        self._lockstep_warned = False
        self._batching = False
        self._connect_errors = 0
        self._backoff = ReconnectBackoff()
        """One for the whole run: it judges the session between two connects."""
        self._repeats = RepeatLog()
        self._cpu_start_s = time.process_time()
        shadow = shadow or cfg.guidance.mode == "shadow"
        self.nmea: NmeaAisReader | None = None
        """The NMEA AIS feed (`contacts.nmea`), open while `run` runs."""
        self.bad_data = BadDataReport(BAD_DATA_PERIOD_S)
        self.core = GuidanceCore(cfg, exit_when_done=exit_when_done, shadow=shadow,
                                 cpu_time=time.process_time)
        self._apply(self.core.out.take())

    # --- the core's state, read-only for displays and tests -------------------------------
    @property
    def status(self) -> ServiceStatus:
        return self.core.status

    @property
    def link(self) -> VehicleLink:
        return self.core.link

    @property
    def keepup(self) -> KeepUp:
        return self.core.keepup

    @property
    def exit_when_done(self) -> bool:
        return self.core.exit_when_done

    @exit_when_done.setter
    def exit_when_done(self, value: bool) -> None:
        self.core.exit_when_done = value

    @property
    def transport(self) -> Transport | None:
        return self._transport

    @transport.setter
    def transport(self, value: Transport | None) -> None:
        self._transport = value
        self.core.transport_open = value is not None

    # --- time and output ------------------------------------------------------------------
    def now_s(self) -> float:
        return self.clock.now_s(self.wall())

    def _time(self) -> VehicleTime:
        c = self.clock
        return VehicleTime(c.now_s(self.wall()), c.last_observed_s, c.last_lag_s)

    def send(self, msg: Any) -> None:
        """Encode (the sequence number counts every message) and send when connected."""
        data = self.codec.encode(msg)
        if self._transport is None:
            return  # not connected: nothing is sent, so nothing is logged as sent
        self._transport.send(data)
        if self.tlog is not None:
            self.tlog.write(data, time.time())

    def _apply(self, out: Outputs) -> None:
        """Do what the core decided: send first, then log, then tell."""
        for msg in out.messages:
            self.send(msg)
        write = self.events.write
        for rec in out.logs:
            write(rec.t_s, rec.kind, **rec.fields)
        for text in out.notices:
            print(f"papf-companion: {text}", file=sys.stderr, flush=True)
        if self.on_intent is not None:
            for intent in out.intents:
                self.on_intent(intent)
        if out.done:
            self.done.set()
        if out.cycled and self.progress is not None:
            self.progress(self.core.status)

    # --- the run --------------------------------------------------------------------------
    async def run(self, stop: asyncio.Event) -> ServiceStatus:
        """Run until `stop` is set; on the way out stop commanding and request HOLD."""
        self._apply(self.core.start(self.now_s(), str(self.endpoint)))
        try:
            await self.open_nmea()
        except NmeaSourceError:
            self.close_logs()
            raise
        self._cpu_start_s = time.process_time()
        io_task = asyncio.create_task(self.io_loop(stop))
        timer_task = asyncio.create_task(self.timer_loop(stop))
        stop_task = asyncio.create_task(stop.wait())
        done_task = asyncio.create_task(self.done.wait())
        try:
            await asyncio.wait({stop_task, done_task, io_task, timer_task},
                               return_when=asyncio.FIRST_COMPLETED)
            for task in (io_task, timer_task):
                if task.done() and task.exception() is not None:
                    raise task.exception()  # type: ignore[misc]
        finally:
            await self.shutdown()
            for task in (io_task, timer_task, stop_task, done_task):
                task.cancel()
            await asyncio.gather(io_task, timer_task, stop_task, done_task,
                                 return_exceptions=True)
            self.close_logs()
        return self.core.status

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
                    self._apply(self.core.fault(f"handling {msg.get_type()}", exc,
                                                self.now_s()))
        finally:
            self._batching = False
        if not self._timesync_driven:
            self._run_due_cycle()

    def _run_due_cycle(self) -> None:
        if not self._timesync_driven:
            self.drain_nmea()
        if self.core.cycle_due:
            self._apply(self.core.cycle(self._time()))

    def on_message(self, msg: Any) -> None:
        """One decoded message: the clock learns its time, the core decides on it; outside
        a batch a cycle it made due runs at once."""
        core = self.core
        link = core.link
        boot_ms = getattr(msg, "time_boot_ms", None)
        from_vehicle = (link.target_system in (None, msg.get_srcSystem())
                        and link.target_component in (None, msg.get_srcComponent()))
        if msg.get_type() == "TIMESYNC":
            if from_vehicle:
                self._timesync(msg)
            return
        known = from_vehicle and link.target_system is not None
        t = None
        if boot_ms is not None and known:
            step = self.clock.observe(int(boot_ms), self.wall())  # VehicleLink reports reboots
            if step:
                core.rebase(step)
            if self.cfg.clock.lockstep:
                self._lockstep_fallback(self.now_s())
            verdict = self.clock.last_verdict
            if verdict is not None:
                t = replace(self._time(), sample_s=verdict.vehicle_s,
                            sample_rejected=verdict.kind == REJECTED)
        self._apply(core.on_message(msg, t if t is not None else self._time()))
        if not self._batching:
            self._run_due_cycle()

    def tick(self) -> None:
        """Timer work (heartbeat, command retries, link timeout, cycles when data stops)."""
        if not self._timesync_driven:
            self.drain_nmea()
        t = self._time()
        self._apply(self.core.tick(t))
        report = self.bad_data.due(t.now_s, self.bad_data_counts())
        if report is not None:
            self._log_bad_data(report)

    # --- the end --------------------------------------------------------------------------
    def finish(self, now: float, reason: str) -> None:
        """Leave in order from inside the message path (see GuidanceCore.finish)."""
        self._apply(self.core.finish(now, reason))

    def _leave_time_s(self) -> float:
        """The time a HOLD's confirmation is awaited on: the newest the vehicle has said, not
        the clock run on from it, so a vehicle (or simulator) that stalls for a moment is
        waited for instead of given up on; a dead link ends the wait at the wall cap."""
        if self.cfg.clock.lockstep or self.clock.last_observed_s is None:
            return self.now_s()
        return self.clock.last_observed_s

    async def shutdown(self) -> None:
        """Stop (see GuidanceCore.begin_stop), stay until a HOLD is confirmed, log the
        figures."""
        core = self.core
        core.begin_stop(self.now_s(), "stop requested")
        self._apply(core.out.take())
        lockstep = self.cfg.clock.lockstep
        # Decided on vehicle time (may_leave); the wall cap only ends the wait on a dead
        # link. In lockstep the simulator runs on only as we answer its TIMESYNC requests,
        # whose handling also re-sends an unacknowledged HOLD.
        wait_s = max(EXIT_LINGER_S, core.hold_confirm_s())
        deadline = (self.wall() + self.clock.wall_interval_s(wait_s)
                    + max(1.0, self.cfg.connection.link_timeout_s)
                    + (self.cfg.clock.silence_grace_s if lockstep else 0.0))
        while (self._transport is not None and self.wall() < deadline
               and not core.may_leave(self._leave_time_s())):
            await asyncio.sleep(0.005 if lockstep else 0.02)
            if not lockstep:
                self._apply(core.tick_link(self.now_s()))  # the timer stops with a stop
        await self.close_nmea()
        final = self.bad_data.final(self.now_s(), self.bad_data_counts())
        self._log_bad_data(final)  # before the closing keepup and stop records
        if final.totals:
            print(f"papf-companion: {final.line()}", file=sys.stderr, flush=True)
        self._apply(core.summary(self.now_s(), time.process_time() - self._cpu_start_s))

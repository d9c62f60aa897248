"""The companion service's asyncio shell: the transport, the clock, the lockstep handshake and
the logs around the guidance core (service.core), which makes every decision.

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

from papf_companion.estimation.samples import AisSample, Rejected
from papf_companion.guidance.outputs import Intent, Outputs
from papf_companion.mavlink import messages as mm
from papf_companion.mavlink.boottime import REJECTED
from papf_companion.mavlink.codec import MavCodec
from papf_companion.mavlink.tlog import TlogWriter
from papf_companion.mavlink.transport import (
    LinkClosed,
    ReconnectBackoff,
    RepeatLog,
    Transport,
    connect_with_retry,
)
from papf_companion.mavlink.urls import parse_url
from papf_companion.mavlink.vehicle import VehicleLink
from papf_companion.nmea.reader import NmeaAisReader, NmeaSourceError
from papf_companion.service.baddata import BadDataReport, BadDataSummary, flatten
from papf_companion.service.clock import VehicleClock
from papf_companion.service.config import ServiceConfig
from papf_companion.service.core import EXIT_LINGER_S, GuidanceCore, VehicleTime
from papf_companion.service.eventlog import EventLog
from papf_companion.service.keepup import KeepUp
from papf_companion.service.status import ServiceStatus

__all__ = ["EXIT_LINGER_S", "CompanionService", "NmeaSourceError", "ServiceStatus"]

BAD_DATA_PERIOD_S = 60.0
"""Vehicle seconds between `bad_data` reports (only when something grew; always at exit)."""
LOCKSTEP_MISSING_S = 2.0
"""Lockstep: vehicle seconds of telemetry without a TIMESYNC request before the service says
the vehicle is not in lockstep and runs its timers on the telemetry instead."""


class CompanionService:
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
        logs = cfg.logs
        self.tlog = (TlogWriter(log_dir / "companion.tlog", max_bytes=logs.max_bytes,
                                keep=logs.keep) if (log_dir and logs.tlog) else None)
        self.events = EventLog(log_dir / "events.jsonl" if (log_dir and logs.events) else None,
                               max_bytes=logs.max_bytes, keep=logs.keep,
                               min_interval_s={"plan": logs.plan_every_s})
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

    def _event(self, kind: str, **fields: Any) -> None:
        """The shell's own records (transport, lockstep): written at once."""
        self.events.write(self.now_s(), kind, **fields)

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

    async def io_loop(self, stop: asyncio.Event) -> None:
        while not stop.is_set():
            transport = await connect_with_retry(self.endpoint, stop,
                                                 on_error=self._connect_error,
                                                 backoff=self._backoff,
                                                 on_short_session=self._short_session)
            if transport is None:
                return
            self.transport = transport
            self._connect_errors = 0
            opened_s = time.monotonic()
            if (n := self._repeats.note("open")) is not None:
                self._event("transport", state="open", peer=transport.peer, count=n)
            if self.cfg.clock.lockstep:
                # join the simulator's lockstep: a TIMESYNC request (see docs/sitl_boat.md)
                self.send(mm.timesync(0, round(self.now_s() * 1e9)))
            try:
                while True:
                    data = await transport.recv()
                    self.on_bytes(data)
            except LinkClosed as exc:
                self._transport_closed(str(exc) or "peer closed",
                                       time.monotonic() - opened_s)
            finally:
                self.transport = None
                await transport.close()
            self._apply(self.core.transport_closed(self.now_s()))

    def _transport_closed(self, reason: str, session_s: float) -> None:
        """A session that lasted is said in full (with the short ones not yet said before
        it); a run of short ones (a peer that accepts and hangs up) makes one line now and
        then with a count, not two per reconnect."""
        if session_s >= self._backoff.stable_s:
            unsaid = self._repeats.flush("open") + self._repeats.flush("closed")
            self._event("transport", state="closed", reason=reason,
                        session_s=round(session_s, 3), unreported=unsaid)
        elif (n := self._repeats.note("closed")) is not None:
            self._event("transport", state="closed", reason=reason,
                        session_s=round(session_s, 3), count=n)

    def _short_session(self, count: int, wait_s: float) -> None:
        if (n := self._repeats.note("short_session")) is not None:
            self._event("transport", state="backoff", short_sessions=count,
                        wait_s=round(wait_s, 3), count=n)

    def _connect_error(self, exc: BaseException) -> None:
        """Say why the link does not open (first time, then now and then), and keep trying."""
        self._connect_errors += 1
        n = self._connect_errors
        if n == 1 or n % 50 == 0:
            self._event("transport", state="error", error=str(exc), attempts=n)
            print(f"papf-companion: cannot open {self.endpoint}: {exc} (attempt {n}; "
                  f"retrying)", file=sys.stderr, flush=True)

    async def timer_loop(self, stop: asyncio.Event) -> None:
        """The clock's own work. In lockstep the vehicle's TIMESYNC requests drive it (so it
        runs at the same vehicle times whatever the load); the timer only takes over when
        the link has gone silent for the clock's grace."""
        lockstep = self.cfg.clock.lockstep
        while not stop.is_set():
            await asyncio.sleep(self.clock.wall_interval_s(self.core.period_s / 2))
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
                    self._apply(self.core.fault(f"handling {msg.get_type()}", exc,
                                                self.now_s()))
        finally:
            self._batching = False
        if not self._timesync_driven:
            self._run_due_cycle()

    @property
    def _timesync_driven(self) -> bool:
        """Lockstep with a vehicle that ends its frames with TIMESYNC requests."""
        return self.cfg.clock.lockstep and not self._lockstep_warned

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
        core = self.core
        if self.cfg.clock.lockstep:
            if ts1 >= 0:
                step = self.clock.observe(ts1 // 1_000_000, self.wall())
                if step:
                    core.rebase(step)
            now = self.now_s()
            self._last_timesync_s = now
            self.drain_nmea(at_s=now)
            if core.release_at_s is not None and core.may_leave(now):
                core.cycle_due = False
                return
            self._run_due_cycle()
            try:
                self.tick()
            except Exception as exc:  # the answer must still go, or the simulator waits
                self._apply(core.fault("running the timers", exc, self.now_s()))
        # tc1 0 would read as another request: at vehicle time 0 the answer says 1 ns
        self.send(mm.timesync(max(1, round(self.now_s() * 1e9)), ts1))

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

    def tick(self) -> None:
        """Timer work (heartbeat, command retries, link timeout, cycles when data stops)."""
        if not self._timesync_driven:
            self.drain_nmea()
        t = self._time()
        self._apply(self.core.tick(t))
        report = self.bad_data.due(t.now_s, self.bad_data_counts())
        if report is not None:
            self._log_bad_data(report)

    def bad_data_counts(self) -> dict[str, int]:
        """Every bad-data counter, shell's and core's, as `group.name` -> count."""
        core = self.core
        judge = self.clock.judge
        f = core.sensing.filter
        return flatten(codec=self.codec.counters, link=core.link.counters,
                       rejected=core.sensing.rejected_counts,
                       time={"ahead": judge.rejected_ahead, "behind": judge.rejected_behind},
                       filter={"rejected_times": f.rejected_times if f is not None else 0})

    def _log_bad_data(self, report: BadDataSummary) -> None:
        self.events.write(report.t_s, "bad_data", totals=report.totals,
                          since_last=report.since_last, final=report.final)

    # --- the NMEA AIS feed ----------------------------------------------------------------
    async def open_nmea(self) -> None:
        """Bind the UDP port or open the serial device of `contacts.nmea` (if set).

        NmeaSourceError (port in use, no such device) ends the start-up: a source that
        cannot be opened is a setup error the operator must fix (`papf-companion run` exits
        2), not something to retry silently while the boat goes without its traffic.
        """
        url = self.cfg.nmea.url
        if url is None or self.nmea is not None:
            return
        reader = NmeaAisReader(url, now_s=self.now_s, own_mmsi=self.cfg.nmea.own_mmsi)
        await reader.start()
        self.nmea = reader
        self._event("nmea", state="open", source=str(reader.endpoint),
                    address=list(reader.local_address) if reader.local_address else None)

    def drain_nmea(self, at_s: float | None = None) -> None:
        """Hand what the NMEA feed decoded since the last call to the tracker (AIS_VESSEL's
        tracker: merged by MMSI). Each report is dated when it arrived on the vehicle clock,
        or `at_s` (lockstep: the frame's time, which is when the simulator sent it)."""
        reader = self.nmea
        if reader is None:
            return
        reader.pump()
        for t_s, item in reader.drain():
            if isinstance(item, Rejected):
                self._apply(self.core.on_contact_rejected(item, "NMEA", self.now_s()))
            else:
                self.on_contact(item, "NMEA", sample_t_s=t_s if at_s is None else at_s)

    async def close_nmea(self) -> None:
        """Close the feed and log its counters (sentences, decoded, rejected, dropped)."""
        reader, self.nmea = self.nmea, None
        if reader is None:
            return
        await reader.close()
        self._event("nmea", state="closed", source=str(reader.endpoint), **reader.counters,
                    last_error=reader.last_error or None)

    def on_contact(self, sample: AisSample, source: str, sample_t_s: float | None = None
                   ) -> None:
        """A contact report from a second receiver (AIS from NMEA over UDP, say), for the
        same tracker: dated `sample_t_s` on the vehicle's clock, by default the vehicle's
        newest timestamp (the report's own age is its `tslc_s`)."""
        t = self._time()
        if sample_t_s is None:
            sample_t_s = t.newest_s if t.newest_s is not None else t.now_s
        self._apply(self.core.on_contact(sample, sample_t_s, t, source))

    # --- the end --------------------------------------------------------------------------
    def finish(self, now: float, reason: str) -> None:
        """Leave in order from inside the message path (see GuidanceCore.finish)."""
        self._apply(self.core.finish(now, reason))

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
        deadline = (self.wall() + self.clock.wall_interval_s(wait_s) + 1.0
                    + (self.cfg.clock.silence_grace_s if lockstep else 0.0))
        while (self._transport is not None and self.wall() < deadline
               and not core.may_leave(self.now_s())):
            await asyncio.sleep(0.005 if lockstep else 0.02)
            if not lockstep:
                self._apply(core.tick_link(self.now_s()))  # the timer stops with a stop
        await self.close_nmea()
        final = self.bad_data.final(self.now_s(), self.bad_data_counts())
        self._log_bad_data(final)  # before the closing keepup and stop records
        if final.totals:
            print(f"papf-companion: {final.line()}", file=sys.stderr, flush=True)
        self._apply(core.summary(self.now_s(), time.process_time() - self._cpu_start_s))

    def close_logs(self) -> None:
        self.events.close()
        if self.tlog is not None:
            self.tlog.close()

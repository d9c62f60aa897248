"""The main loop: World + Autopilot + links, advanced in fixed simulated-time frames.

Each frame: handle all input that has arrived -> feed the autopilot this frame's sensor samples
-> let it run its modes and telemetry -> send what it queued -> step the world under its
ControlTarget. Pacing against the wall clock is the FrameClock's business (real time,
``--speedup N`` or ``--lockstep``). In lockstep the frames only start once the first client has
connected, in every pacing mode, as ArduPilot's SITL waits for a client on SERIAL0 before it
boots: a client always sees the whole boot (INITIALISING, GPS lock, EKF settle). With an
``--out`` configured the clock starts at once, since a fixed UDP destination never announces
itself.

The parts: the run's options and SIM_ parameters (sitl_boat.sim_options), one frame without
I/O (sitl_boat.stepper), the output side (sitl_boat.sending); this module is the loop and its
input.
"""

from __future__ import annotations

import math
import signal
import sys
import time
from collections.abc import Callable
from typing import Any

from sitl_boat.autopilot import Autopilot, MavCodec
from sitl_boat.autopilot.estimate import DEFAULT_EKF_SETTLE_S
from sitl_boat.autopilot.ids import COMPID, SYSID
from sitl_boat.clock import FrameClock
from sitl_boat.link import LinkHub
from sitl_boat.lockstep import Lockstep
from sitl_boat.routing import Router
from sitl_boat.scenario import Scenario
from sitl_boat.sending import SendingMixin
from sitl_boat.signing import VehicleSigning
from sitl_boat.sim_options import (
    BOOT_TIME_MAX_S,
    DEFAULT_PHYSICS_HZ,
    SimOptions,
    apply_sim_overrides,
    sim_param_specs,
)
from sitl_boat.stepper import AIS_POLL_PERIOD_S, Stepper
from sitl_boat.tlog import TlogWriter
from sitl_boat.world import World

IDLE_POLL_FRAMES = 5
"""Lockstep: with no answer owed, input is looked for every this many frames."""

__all__ = ["AIS_POLL_PERIOD_S", "BOOT_TIME_MAX_S", "DEFAULT_PHYSICS_HZ", "IDLE_POLL_FRAMES",
           "SimOptions", "Simulation", "Stepper", "apply_sim_overrides", "sim_param_specs"]


class Simulation(SendingMixin):
    """Owns the world, the autopilot, the links, the clock and the logs of one run."""

    def __init__(self, scenario: Scenario, options: SimOptions, ekf_settle_s: float =
                 DEFAULT_EKF_SETTLE_S) -> None:
        self.scenario = scenario
        self.options = options
        seed = options.seed if options.seed is not None else scenario.seed
        self.world = World(scenario, seed=seed)
        self.epoch_unix_s = options.epoch_unix_s if options.epoch_unix_s is not None else \
            math.floor(time.time())
        self.autopilot = Autopilot(
            scenario.frame, param_overrides=scenario.params,
            extra_params=sim_param_specs(scenario, options, ekf_settle_s, seed),
            epoch_unix_s=self.epoch_unix_s, ekf_settle_s=ekf_settle_s,
            params_source=f"{scenario.source}: params")
        self.autopilot.params.subscribe(self._on_param)
        self.dt_s = 1.0 / options.physics_hz
        self.clock = FrameClock(self.dt_s, options.speedup)
        self.hub = LinkHub(options.listens, options.outs)
        self.lockstep: Lockstep | None = Lockstep(options.lockstep_timeout_s) \
            if self.clock.lockstep else None
        self._first_link_wall_s: float | None = None
        self._late_clock: FrameClock | None = None
        self.tlog: TlogWriter | None = None
        """Opened by open() once the sockets are bound, so a failed start leaves it alone."""
        self._tlog_codec = MavCodec()
        self.signing = VehicleSigning(options.state_path)
        self.stepper = Stepper(self.world, self.autopilot, self.dt_s)
        self.nmea_out: Any = None
        if options.nmea_out is not None:
            from sitl_boat.nmea_out import NmeaAisOut  # pyais costs 0.3 s to import

            self.nmea_out = NmeaAisOut(options.nmea_out)
            self.stepper.on_ais = self.nmea_out.send
        self.router = Router(SYSID, COMPID)
        """Forwards what one client sends to the others, as ArduPilot's MAVLink routing."""
        self._stop = False
        self._started = False
        self._encode_warned: set[str] = set()
        self.frames = 0

    # -- control ---------------------------------------------------------------------------
    def request_stop(self, *_: Any) -> None:
        self._stop = True

    def _on_param(self, name: str, value: float) -> None:
        if name == "SIM_SPEEDUP" and value > 0.0 and not self.clock.lockstep:
            self.clock.set_speedup(value)

    @property
    def sim_time_s(self) -> float:
        return self.world.time_s

    def open(self) -> str:
        """Bind the sockets, then open the tlog; return the ready line.

        The tlog is opened (and so truncated) only after every socket is bound: a start that
        fails, e.g. on a port in use, leaves an existing log of an earlier run untouched.
        """
        self.hub.open()
        if self.options.tlog_path is not None:
            try:
                self.tlog = TlogWriter(self.options.tlog_path)
            except OSError:
                self.hub.close()
                raise
        where = " ".join(str(ep) for ep in self.hub.bound)
        outs = " ".join(f"out:{ep}" for ep in self.hub.out_endpoints)
        if self.nmea_out is not None:
            outs = f"{outs} nmea-out:{self.nmea_out.endpoint}".strip()
        mode = "lockstep" if self.clock.lockstep else f"speedup {self.clock.speedup:g}"
        return f"sitl-boat: listening on {where or '-'}{' ' + outs if outs else ''} ({mode})"

    # -- the loop ----------------------------------------------------------------------------
    def run(self, on_ready: Callable[[str], None] | None = None,
            install_signals: bool = True) -> int:
        """Run until stopped or ``duration_s`` of simulated time; always writes the logs."""
        if install_signals:
            signal.signal(signal.SIGINT, self.request_stop)
            signal.signal(signal.SIGTERM, self.request_stop)
        ready = self.open()
        if on_ready is not None:
            on_ready(ready)
        self._started = bool(self.options.outs)
        self.clock.reanchor()
        try:
            while not self._stop:
                if self.options.duration_s is not None and \
                        self.world.time_s >= self.options.duration_s - 1e-9:
                    break
                if not self._started:
                    self._handle(self.hub.poll(0.05))
                    if self._may_start():
                        self._started = True
                        self.clock.reanchor()
                    continue
                if self.lockstep is not None:
                    if not self._lockstep_wait():
                        continue
                    self.frame()
                    continue
                wait = self.clock.wall_wait_s()
                self._handle(self.hub.poll(wait))
                while self.clock.wall_wait_s() > 0.0 and not self._stop:
                    self._handle(self.hub.poll(self.clock.wall_wait_s()))
                self.frame()
        finally:
            self.shutdown()
        return 0

    def _may_start(self) -> bool:
        """Whether the simulated clock may start: a client is there (see the module doc).

        In lockstep it waits for the first client to join, so the boot a companion sees does
        not depend on how fast it connected; a client that never joins (a ground station
        alone) starts it after the lockstep budget.
        """
        if not self.hub.links:
            self._first_link_wall_s = None  # the budget runs for a client that is there
            return False
        if self.lockstep is None:
            return True
        if self.lockstep.clients:
            return True
        wall = time.monotonic()
        if self._first_link_wall_s is None:
            self._first_link_wall_s = wall
        return wall - self._first_link_wall_s >= self.lockstep.timeout_s

    def _lockstep_wait(self) -> bool:
        """Handle input until every joined client has answered; False while time must stand
        still (all joined clients have left, or a stop was asked for)."""
        ls = self.lockstep
        assert ls is not None
        # Nothing owed: only a client that was not asked can have spoken, and lockstep makes
        # no promise about when that is heard, so look every few frames, not every frame.
        if ls.owing() or self.frames % IDLE_POLL_FRAMES == 0:
            self._handle(self.hub.poll(0.0))
        while not self._stop:
            if ls.holding:
                self._handle(self.hub.poll(0.05))
                return False
            if not ls.owing():
                return self._pace_if_late()
            wait = ls.wait_s(time.monotonic())
            if wait <= 0.0:
                for client in ls.expire(time.monotonic(), self.world.time_s):
                    print(f"sitl-boat: lockstep: link {client.link} did not answer within "
                          f"{ls.timeout_s:g} s (wall); going on without it until it answers "
                          f"(counted in the truth log)", file=sys.stderr, flush=True)
                continue
            self._handle(self.hub.poll(wait))
        return False

    def _pace_if_late(self) -> bool:
        """While every joined client is late, time runs at the real rate, as a vehicle's
        clock goes on without its companion; frames back to back once one answers again."""
        ls = self.lockstep
        assert ls is not None
        late = bool(ls.clients) and all(c.late for c in ls.clients.values())
        if not late:
            self._late_clock = None
            return True
        if self._late_clock is None:
            self._late_clock = FrameClock(self.dt_s, 1.0)
        clock = self._late_clock
        while not self._stop and (wait := clock.wall_wait_s()) > 0.0:
            self._handle(self.hub.poll(wait))
            if ls.owing() or ls.holding:
                return False  # a late client answered (wait for it again), or all left
        clock.advance()
        return not self._stop

    def _handle(self, events: list[Any]) -> None:
        ap = self.autopilot
        now = self.world.time_s
        ls = self.lockstep
        for event in events:
            if event.kind == "data":
                link = self.hub.links.get(event.link)
                if link is None:
                    continue
                before = link.codec.bad_frames + link.codec.parse_errors
                for msg in link.codec.decode(event.data):
                    if self.tlog is not None:
                        self.tlog.write(self.epoch_unix_s + now, bytes(msg.get_msgbuf()))
                    if msg.get_type() == "SETUP_SIGNING":
                        self.signing.handle_setup(msg)
                        continue
                    if ls is not None and msg.get_type() == "TIMESYNC":
                        if msg.tc1 == 0:
                            ls.join(event.link)
                        else:
                            ls.answer(event.link, int(msg.ts1), time.monotonic())
                    decision = self.router.decide(event.link, msg, self.hub.links)
                    if decision.forward:
                        raw = bytes(msg.get_msgbuf())
                        for other in decision.forward:
                            self.hub.send(other, raw)
                    if decision.local:
                        ap.receive(event.link, msg, now, for_us=True)
                    else:
                        ap.count_not_for_us()
                bad = link.codec.bad_frames + link.codec.parse_errors - before
                if bad:
                    ap.count_malformed(bad)
            elif event.kind == "open":
                opened = self.hub.links.get(event.link)
                if opened is not None:
                    self.signing.attach(event.link, opened.codec)
                ap.add_link(event.link)
            elif event.kind == "close":
                self.signing.detach(event.link)
                ap.remove_link(event.link)
                self.router.drop_link(event.link)
                if ls is not None:
                    ls.leave(event.link)
        self._flush()

    def frame(self) -> None:
        """One physics frame of simulated time."""
        out = self.stepper.frame()
        if out:
            self._send(out)
        self.clock.advance()
        self.frames += 1

    def shutdown(self) -> None:
        """Flush and close links and logs; write the truth log."""
        try:
            self.hub.flush(0.5)
        finally:
            self.hub.close()
            if self.nmea_out is not None:
                self.nmea_out.close()
            self.signing.save()
            if self.tlog is not None:
                self.tlog.close()
            if self.options.truth_path is not None:
                extra = {"lockstep": self.lockstep.summary()} if self.lockstep else None
                self.world.write_truth_log(self.options.truth_path, extra)

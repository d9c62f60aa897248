"""The main loop: World + Autopilot + links, advanced in fixed simulated-time frames.

Each frame: handle all input that has arrived -> feed the autopilot this frame's sensor samples
-> let it run its modes and telemetry -> send what it queued -> step the world under its
ControlTarget. Pacing against the wall clock is the FrameClock's business (real time,
``--speedup N`` or ``--lockstep``). In lockstep the frames only start once the first client has
connected, in every pacing mode, as ArduPilot's SITL waits for a client on SERIAL0 before it
boots: a client always sees the whole boot (INITIALISING, GPS lock, EKF settle). With an
``--out`` configured the clock starts at once, since a fixed UDP destination never announces
itself.
"""

from __future__ import annotations

import dataclasses
import math
import signal
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from sitl_boat.autopilot import Autopilot, MavCodec, Outgoing
from sitl_boat.autopilot.estimate import DEFAULT_EKF_SETTLE_S
from sitl_boat.autopilot.ids import COMPID, SYSID
from sitl_boat.autopilot.params import ParamSpec, ParamType
from sitl_boat.clock import FrameClock
from sitl_boat.link import Endpoint, LinkHub, TcpLink
from sitl_boat.lockstep import DEFAULT_TIMEOUT_S, Lockstep
from sitl_boat.routing import Router
from sitl_boat.scenario import Scenario
from sitl_boat.signing import VehicleSigning
from sitl_boat.tlog import TlogWriter
from sitl_boat.world import World

DEFAULT_PHYSICS_HZ = 50.0
AIS_POLL_PERIOD_S = 0.1
BOOT_TIME_MAX_S = 3600.0
IDLE_POLL_FRAMES = 5
"""Lockstep: with no answer owed, input is looked for every this many frames."""


@dataclass
class SimOptions:
    """Run-time options (the CLI's flags)."""

    listens: list[Endpoint] = field(default_factory=lambda: [Endpoint("tcp", "127.0.0.1",
                                                                      5760)])
    outs: list[Endpoint] = field(default_factory=list)
    speedup: float | None = 1.0
    """Simulated seconds per wall second; None = lockstep."""
    duration_s: float | None = None
    seed: int | None = None
    truth_path: Path | None = None
    tlog_path: Path | None = None
    physics_hz: float = DEFAULT_PHYSICS_HZ
    epoch_unix_s: float | None = None
    lockstep_timeout_s: float = DEFAULT_TIMEOUT_S
    """Lockstep: wall seconds a joined client may take to answer before the sim goes on."""
    nmea_out: Endpoint | None = None
    """Also send the AIS receiver's traffic as NMEA AIVDM to this UDP address."""
    state_path: Path | None = None
    """What survives a restart (the MAVLink signing key and timestamp), as JSON."""


def sim_param_specs(scenario: Scenario, options: SimOptions, settle_s: float,
                    seed: int) -> list[ParamSpec]:
    """The simulator's own SIM_ parameters.

    SIM_SPEEDUP, SIM_GPS_LOCK_S and SIM_EKF_SETTLE_S may be changed with PARAM_SET; the two
    boot times only matter until the GPS has its first fix / the estimate is good.
    """
    speedup = options.speedup if options.speedup is not None else 0.0
    return [
        ParamSpec("SIM_SPEEDUP", ParamType.REAL32, speedup, minimum=0.0, maximum=10000.0,
                  read_only=options.speedup is None,
                  doc="simulated s per wall s; 0 = lockstep (read-only then)"),
        ParamSpec("SIM_RATE_HZ", ParamType.REAL32, options.physics_hz, read_only=True,
                  doc="physics frames per simulated second"),
        ParamSpec("SIM_GPS_LOCK_S", ParamType.REAL32, scenario.sensors.gps_lock_time_s,
                  minimum=0.0, maximum=BOOT_TIME_MAX_S,
                  doc="simulated s from boot to a 3-D GPS fix"),
        ParamSpec("SIM_GPS_RATE_HZ", ParamType.REAL32, scenario.sensors.gps_rate_hz,
                  read_only=True),
        ParamSpec("SIM_EKF_SETTLE_S", ParamType.REAL32, settle_s, minimum=0.0,
                  maximum=BOOT_TIME_MAX_S,
                  doc="s of 3-D fix before the position estimate is good"),
        ParamSpec("SIM_SEED", ParamType.INT32, float(seed), read_only=True),
        ParamSpec("SIM_TRAFFIC_N", ParamType.INT16, float(len(scenario.traffic)),
                  read_only=True, doc="number of traffic vessels"),
    ]


_SCENARIO_SIM_KEYS = {"SIM_SPEEDUP", "SIM_RATE_HZ", "SIM_GPS_LOCK_S", "SIM_GPS_RATE_HZ",
                      "SIM_EKF_SETTLE_S"}


def apply_sim_overrides(scenario: Scenario, options: SimOptions,
                        speedup_from_cli: bool) -> tuple[Scenario, SimOptions, float]:
    """Scenario ``params`` may set SIM_ values that shape the world; fold them in first."""
    params = dict(scenario.params)
    sensors = scenario.sensors
    settle = DEFAULT_EKF_SETTLE_S
    if "SIM_GPS_LOCK_S" in params:
        sensors = dataclasses.replace(sensors, gps_lock_time_s=float(params["SIM_GPS_LOCK_S"]))
    if "SIM_GPS_RATE_HZ" in params:
        sensors = dataclasses.replace(sensors, gps_rate_hz=float(params["SIM_GPS_RATE_HZ"]))
    if "SIM_EKF_SETTLE_S" in params:
        settle = float(params["SIM_EKF_SETTLE_S"])
    if "SIM_RATE_HZ" in params:
        options = dataclasses.replace(options, physics_hz=float(params["SIM_RATE_HZ"]))
    if "SIM_SPEEDUP" in params and not speedup_from_cli:
        value = float(params["SIM_SPEEDUP"])
        options = dataclasses.replace(options, speedup=value if value > 0 else None)
    rest = {k: v for k, v in params.items() if k not in _SCENARIO_SIM_KEYS}
    scenario = dataclasses.replace(scenario, sensors=sensors, params=rest)
    return scenario, options, settle


class Stepper:
    """World + autopilot advanced together, one physics frame at a time, without any I/O.

    ``frame()`` returns the messages the autopilot queued during the frame; the Simulation
    sends them, tests read them.
    """

    def __init__(self, world: World, autopilot: Autopilot, dt_s: float) -> None:
        self.world = world
        self.autopilot = autopilot
        self.dt_s = dt_s
        self._last_gps_time: float | None = None
        self._next_ais_s = 0.0
        self.on_ais: Callable[[list[Any], float], None] | None = None
        """Also given every batch of AIS reports (the NMEA output)."""
        autopilot.params.subscribe(self._on_param)

    def _on_param(self, name: str, value: float) -> None:
        """SIM_GPS_LOCK_S moves the world's GPS lock (only while it has not locked yet)."""
        if name == "SIM_GPS_LOCK_S":
            self.world.set_gps_lock_time(value)

    @property
    def time_s(self) -> float:
        return self.world.time_s

    def frame(self) -> list[Outgoing]:
        """Sensors -> autopilot -> world for one frame; the autopilot's output."""
        world, ap = self.world, self.autopilot
        now = world.time_s
        gps = world.gps()
        new_gps = gps if gps.time_s != self._last_gps_time else None
        self._last_gps_time = gps.time_s
        ap.update_sensors(now, world.compass_heading_rad(), world.state.yaw_rate_radps,
                          new_gps, throttle=world.actuators.throttle)
        if now >= self._next_ais_s:
            self._next_ais_s = now + AIS_POLL_PERIOD_S
            reports = world.ais_reports()
            ap.ingest_ais(reports, now)
            if reports and self.on_ais is not None:
                self.on_ais(reports, now)
        target = ap.step(now)
        out = ap.take_outgoing()
        world.step(target, self.dt_s)
        return out


class Simulation:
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

    def _flush(self) -> None:
        out = self.autopilot.take_outgoing()
        if out:
            self._send(out)

    def _send(self, out: list[Outgoing]) -> None:
        """Pack and send each message; one that cannot be packed is counted and dropped.

        What goes to one TCP client is sent in one write (a frame's telemetry, then the
        lockstep request): one wake-up of the reader instead of one per message.
        """
        links = self.hub.links
        tlog = self.tlog
        stamp = self.epoch_unix_s + self.world.time_s
        reached: set[int] = set()
        batches: dict[int, bytearray] = {}
        for item in out:
            first: bytes | None = None
            failed = False
            targets = list(links.items()) if item.link is None else \
                [(item.link, links[item.link])] if item.link in links else []
            for link_id, link in targets:
                data = link.codec.try_encode(item.msg)
                if data is None:
                    failed = True
                    break
                if isinstance(link, TcpLink):
                    batches.setdefault(link_id, bytearray()).extend(data)
                else:
                    link.send(data)
                reached.add(link_id)
                if first is None:
                    first = data
            if not failed and first is None and tlog is not None:
                first = self._tlog_codec.try_encode(item.msg)
                failed = first is None
            if failed:
                self._encode_failed(item.msg)
                continue
            if tlog is not None and first is not None:
                tlog.write(stamp, first)
        if self.lockstep is not None:
            self._request_answers(reached, stamp, batches)
        for link_id, buf in batches.items():
            link = links.get(link_id)
            if link is not None:
                link.send(bytes(buf))

    def _request_answers(self, reached: set[int], stamp: float,
                         batches: dict[int, bytearray]) -> None:
        """End what each joined client was just sent with a TIMESYNC request to answer."""
        ls = self.lockstep
        assert ls is not None
        for link_id in sorted(reached):
            link = self.hub.links.get(link_id)
            if link is None or link_id not in ls.clients:
                continue
            token = ls.token(self.autopilot.now_s)
            data = link.codec.try_encode(mavlink.MAVLink_timesync_message(0, token))
            if data is None:
                continue
            if link_id in batches:
                batches[link_id].extend(data)
            else:
                link.send(data)
            ls.sent(link_id, token, time.monotonic())
            if self.tlog is not None:
                self.tlog.write(stamp, data)

    def _encode_failed(self, msg: Any) -> None:
        """Count a message that could not be packed; say so once per message type."""
        counters = self.autopilot.counters
        counters.encode_failed += 1
        name = msg.get_type()
        if name not in self._encode_warned:
            self._encode_warned.add(name)
            print(f"sitl-boat: warning: dropped a {name} that could not be packed "
                  f"(counted in counters.encode_failed)", file=sys.stderr, flush=True)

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

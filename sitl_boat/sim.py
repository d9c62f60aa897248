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

from sitl_boat.autopilot import Autopilot, MavCodec, Outgoing
from sitl_boat.autopilot.estimate import DEFAULT_EKF_SETTLE_S
from sitl_boat.autopilot.params import ParamSpec, ParamType
from sitl_boat.clock import FrameClock
from sitl_boat.link import Endpoint, LinkHub
from sitl_boat.scenario import Scenario
from sitl_boat.tlog import TlogWriter
from sitl_boat.world import World

DEFAULT_PHYSICS_HZ = 50.0
AIS_POLL_PERIOD_S = 0.1
BOOT_TIME_MAX_S = 3600.0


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
            ap.ingest_ais(world.ais_reports(), now)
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
        self.tlog: TlogWriter | None = None
        """Opened by open() once the sockets are bound, so a failed start leaves it alone."""
        self._tlog_codec = MavCodec()
        self.stepper = Stepper(self.world, self.autopilot, self.dt_s)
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
                    if self.hub.links:
                        self._started = True
                        self.clock.reanchor()
                    continue
                wait = self.clock.wall_wait_s()
                self._handle(self.hub.poll(wait))
                while not self.clock.lockstep and self.clock.wall_wait_s() > 0.0 \
                        and not self._stop:
                    self._handle(self.hub.poll(self.clock.wall_wait_s()))
                self.frame()
        finally:
            self.shutdown()
        return 0

    def _handle(self, events: list[Any]) -> None:
        ap = self.autopilot
        now = self.world.time_s
        for event in events:
            if event.kind == "data":
                link = self.hub.links.get(event.link)
                if link is None:
                    continue
                before = link.codec.bad_frames + link.codec.parse_errors
                for msg in link.codec.decode(event.data):
                    if self.tlog is not None:
                        self.tlog.write(self.epoch_unix_s + now, bytes(msg.get_msgbuf()))
                    ap.receive(event.link, msg, now)
                bad = link.codec.bad_frames + link.codec.parse_errors - before
                if bad:
                    ap.count_malformed(bad)
            elif event.kind == "open":
                ap.add_link(event.link)
            elif event.kind == "close":
                ap.remove_link(event.link)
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
        """Pack and send each message; one that cannot be packed is counted and dropped."""
        links = self.hub.links
        tlog = self.tlog
        stamp = self.epoch_unix_s + self.world.time_s
        for item in out:
            first: bytes | None = None
            failed = False
            targets = list(links.values()) if item.link is None else \
                [links[item.link]] if item.link in links else []
            for link in targets:
                data = link.codec.try_encode(item.msg)
                if data is None:
                    failed = True
                    break
                link.send(data)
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
            if self.tlog is not None:
                self.tlog.close()
            if self.options.truth_path is not None:
                self.world.write_truth_log(self.options.truth_path)

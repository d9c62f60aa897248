"""The autopilot's shared state types, and the surface its message handlers use.

`core.Autopilot` owns the state and calls the handlers (`handlers`, `commands`, `telemetry`);
the handlers see it only as an `AutopilotSurface`, declared here, so they import this module
and never the core (no import circle: core -> handlers -> commands -> telemetry -> state).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol

from sitl_boat.autopilot import guided
from sitl_boat.autopilot.ais import AisSender, AisTable
from sitl_boat.autopilot.estimate import Estimator, Location
from sitl_boat.autopilot.mission import MissionProtocol
from sitl_boat.autopilot.modes import Mode
from sitl_boat.autopilot.navigation import NavOutput
from sitl_boat.autopilot.params import ParamStore
from sitl_boat.autopilot.streams import LinkStreams


@dataclass(slots=True)
class Outgoing:
    """A message to send on one link (``link``) or on every link (``link is None``)."""

    link: int | None
    msg: Any


@dataclass(slots=True)
class LinkState:
    """What the autopilot keeps per link (MAVLink channel)."""

    channel: int
    streams: LinkStreams


@dataclass(slots=True)
class Counters:
    """Input statistics: nothing malformed or unexpected is ever fatal, only counted."""

    received: int = 0
    malformed: int = 0
    unknown: int = 0
    not_for_us: int = 0
    ignored: int = 0
    dropped_guided: int = 0
    encode_failed: int = 0
    """Outgoing messages dropped because a field did not fit its wire type (the link layer
    counts them here, by name in each codec's ``encode_failed``)."""
    build_failed: int = 0
    """Telemetry messages that could not be built from the current state and were skipped."""


@dataclass(slots=True)
class Nav:
    """The navigation demand of the current mode (local ENU metres)."""

    submode: str = "stop"
    """stop | loiter | wp | heading | turn_rate"""
    dest: tuple[float, float] | None = None
    origin: tuple[float, float] | None = None
    speed_mps: float = 0.0
    heading_rad: float = 0.0
    turn_rate_radps: float = 0.0
    target_time_s: float = 0.0
    notify_reached: bool = False
    held_heading_rad: float = 0.0
    last: NavOutput | None = None


class AutopilotSurface(Protocol):
    """What `handlers`, `commands` and `telemetry` read and call on the autopilot
    (core.Autopilot)."""

    params: ParamStore
    est: Estimator
    mission: MissionProtocol
    home: Location | None
    mode: Mode
    nav: Nav
    links: dict[int, LinkState]
    outbox: list[Outgoing]
    counters: Counters
    ais: AisTable
    ais_sender: AisSender
    now_s: float
    epoch_unix_s: float
    armed: bool
    prearm_ok: bool
    auto_complete: bool
    throttle_pct: int
    guided_speed_mps: float | None

    @property
    def wp_speed_mps(self) -> float: ...

    def _send(self, link: int | None, msg: Any) -> None: ...

    def statustext(self, severity: int, text: str) -> None: ...

    def build(self, msg_id: int) -> Any | None: ...

    def arm(self, force: bool) -> bool: ...

    def disarm(self) -> bool: ...

    def set_mode(self, number: int) -> bool: ...

    def set_desired_speed(self, speed_mps: float) -> bool: ...

    def set_mission_current(self, seq: int) -> bool: ...

    def set_home(self, loc: Location) -> None: ...

    def guided_goto(self, target: guided.PositionTarget) -> None: ...

    def apply_guided(self, target: guided.GuidedTarget | None) -> None: ...

    def request_data_stream(self, link: int, stream_id: int, rate_hz: int,
                            start: int) -> None: ...

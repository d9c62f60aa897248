"""A real peer without sockets: sitl_boat's sans-IO autopilot, wired to our codec by bytes.

Everything crosses the wire format both ways: our messages are packed by our MavCodec and
parsed by the simulator's codec, the autopilot's are packed by the simulator's codec and
parsed by ours. ``drop_up`` / ``drop_down`` decide per frame whether the "radio" loses it.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from papf_companion.mavlink.codec import MavCodec
from papf_companion.mavlink.events import Event
from papf_companion.mavlink.vehicle import VehicleLink
from sitl_boat.autopilot import Autopilot
from sitl_boat.autopilot import MavCodec as SitlCodec
from sitl_boat.scenario import SensorParams, default_scenario
from sitl_boat.stepper import Stepper
from sitl_boat.world import World

LINK = 1
DT_S = 0.02

Drop = Callable[[Any], bool]


def _never(_msg: Any) -> bool:
    return False


class SitlPeer:
    """The simulated boat on one end, our codec on the other, simulated time throughout."""

    def __init__(self, params: dict[str, float] | None = None) -> None:
        sc = dataclasses.replace(default_scenario(),
                                 sensors=SensorParams(gps_lock_time_s=1.5, gps_rate_hz=5.0))
        self.scenario = sc
        self.world = World(sc, seed=1)
        self.ap = Autopilot(sc.frame, param_overrides=params or {}, ekf_settle_s=1.0,
                            epoch_unix_s=1_700_000_000.0)
        self.stepper = Stepper(self.world, self.ap, DT_S)
        self.ap.add_link(LINK)
        self.vehicle_codec = SitlCodec()
        self.codec = MavCodec()
        self.drop_up: Drop = _never
        """Lose this companion -> vehicle frame?"""
        self.drop_down: Drop = _never
        """Lose this vehicle -> companion frame?"""
        self.sent: list[Any] = []
        self.received: list[Any] = []
        self._replies: list[Any] = []

    @property
    def now_s(self) -> float:
        return self.world.time_s

    def send(self, msgs: list[Any]) -> None:
        """Companion -> vehicle, through both codecs."""
        for msg in msgs:
            data = self.codec.encode(msg)
            self.sent.append(msg)
            if self.drop_up(msg):
                continue
            for decoded in self.vehicle_codec.decode(data):
                self.ap.receive(LINK, decoded, self.now_s)
        self._replies.extend(self.ap.take_outgoing())

    def frame(self) -> list[Any]:
        """One physics frame; the messages that reached the companion (replies to what was
        sent since the last frame first)."""
        outgoing, self._replies = self._replies, []
        outgoing += self.stepper.frame()
        arrived: list[Any] = []
        for o in outgoing:
            if o.link not in (None, LINK) or self.drop_down(o.msg):
                continue
            data = self.vehicle_codec.try_encode(o.msg)
            if data is not None:
                arrived.extend(self.codec.feed(data))
        self.received.extend(arrived)
        return arrived


class Driver:
    """A VehicleLink driven against the peer, the way the service's loop drives it."""

    def __init__(self, peer: SitlPeer, link: VehicleLink | None = None) -> None:
        self.peer = peer
        self.link = link or VehicleLink()
        self.events: list[Event] = []
        self.hooks: list[Callable[[Any, float], list[Any]]] = []
        """Extra consumers of every arriving message (e.g. a mission download)."""

    def run(self, seconds: float) -> list[Event]:
        start = len(self.events)
        for _ in range(round(seconds / DT_S)):
            self._frame()
        return self.events[start:]

    def run_until(self, predicate: Callable[[], bool], timeout_s: float) -> float:
        end = self.peer.now_s + timeout_s
        while self.peer.now_s < end:
            self._frame()
            if predicate():
                return self.peer.now_s
        raise AssertionError(f"condition not met within {timeout_s} s of simulated time")

    def _frame(self) -> None:
        now = self.peer.now_s
        for msg in self.peer.frame():
            self.events += self.link.on_message(msg, now)
            for hook in self.hooks:
                self.peer.send(hook(msg, now))
        events, out = self.link.tick(now)
        self.events += events
        self.peer.send(out)

    def command(self, msg: Any, timeout_s: float = 6.0) -> Any:
        """Send a command with retries and run until its CommandResult."""
        start = len(self.events)
        self.peer.send(self.link.send_command(msg, self.peer.now_s))

        def done() -> bool:
            return any(getattr(e, "command", None) == msg.command
                       for e in self.events[start:])

        self.run_until(done, timeout_s)
        return next(e for e in self.events[start:] if getattr(e, "command", None) ==
                    msg.command)

    def boot(self) -> Driver:
        """Until the link is up and the peer's position estimate is good."""
        self.run_until(lambda: self.link.connected and self.peer.ap.est.position_ok
                       and self.link.mode_name not in (None, "INITIALISING"), 30.0)
        return self


@pytest.fixture
def peer() -> SitlPeer:
    return SitlPeer()


@pytest.fixture
def driver(peer: SitlPeer) -> Driver:
    return Driver(peer)


@pytest.fixture
def make_driver() -> Callable[..., Driver]:
    def make(params: dict[str, float] | None = None, **link_options: Any) -> Driver:
        return Driver(SitlPeer(params), VehicleLink(**link_options))
    return make


@pytest.fixture
def gcs() -> Any:
    """A ground station's packer (255/190), for frames someone else on the link sends."""
    return mavlink.MAVLink(None, srcSystem=255, srcComponent=190)

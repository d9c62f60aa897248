"""A sans-IO harness: the real World and Autopilot stepped frame by frame, no sockets.

Messages from the "ground station" are packed by a pymavlink MAVLink object (sysid 255) and
parsed back by the vehicle's codec, and every message the autopilot emits is packed by a
vehicle-side MAVLink object as it is collected, so every test exercises the wire format in
both directions: a field out of its wire type's range (e.g. a negative uint16) fails the test
that produced it instead of only crashing a real run.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterator
from typing import Any

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from sitl_boat.autopilot import Autopilot, MavCodec, Mode
from sitl_boat.autopilot.core import BOOT_INIT_S
from sitl_boat.scenario import Scenario, SensorParams, default_scenario
from sitl_boat.stepper import Stepper
from sitl_boat.world import World

GCS_SYSID = 255
GCS_COMPID = 190
LINK = 1


class Harness:
    """World + Autopilot + a ground station on link 1."""

    def __init__(self, params: dict[str, float] | None = None,
                 scenario: Scenario | None = None, ekf_settle_s: float = 1.0) -> None:
        sc = scenario or dataclasses.replace(
            default_scenario(), sensors=SensorParams(gps_lock_time_s=1.5, gps_rate_hz=5.0))
        self.scenario = sc
        self.world = World(sc, seed=1)
        self.ap = Autopilot(sc.frame, param_overrides=params or {}, ekf_settle_s=ekf_settle_s,
                            epoch_unix_s=1_700_000_000.0)
        self.stepper = Stepper(self.world, self.ap, 0.02)
        self.gcs = mavlink.MAVLink(None, srcSystem=GCS_SYSID, srcComponent=GCS_COMPID)
        self.vehicle = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
        self.codec = MavCodec()
        self.ap.add_link(LINK)
        self.out: list[tuple[int | None, Any]] = []

    @property
    def now(self) -> float:
        return self.world.time_s

    # -- input ------------------------------------------------------------------------------
    def send(self, msg: Any, link: int = LINK) -> None:
        data = msg.pack(self.gcs)
        for decoded in self.codec.decode(data):
            self.ap.receive(link, decoded, self.now)
        self._collect(self.ap.take_outgoing())

    def send_bytes(self, data: bytes, link: int = LINK) -> None:
        before = self.codec.bad_frames + self.codec.parse_errors
        for decoded in self.codec.decode(data):
            self.ap.receive(link, decoded, self.now)
        self.ap.count_malformed(self.codec.bad_frames + self.codec.parse_errors - before)
        self._collect(self.ap.take_outgoing())

    def command(self, command: int, *params: float, use_int: bool = False) -> int:
        """Send a command and return the result of the one ACK it must produce."""
        p = list(params) + [0.0] * (7 - len(params))
        start = len(self.out)
        if use_int:
            self.send(self.gcs.command_int_encode(1, 1, 0, command, 0, 0, p[0], p[1], p[2],
                                                  p[3], int(p[4]), int(p[5]), p[6]))
        else:
            self.send(self.gcs.command_long_encode(1, 1, command, 0, *p))
        acks = [m for _, m in self.out[start:] if m.get_type() == "COMMAND_ACK"]
        assert len(acks) == 1, f"expected exactly one COMMAND_ACK, got {acks}"
        assert acks[0].command == command
        assert acks[0].target_system == GCS_SYSID
        return acks[0].result

    def set_mode(self, mode: Mode) -> int:
        return self.command(176, 1, int(mode))

    def arm(self, force: bool = False) -> int:
        return self.command(400, 1, 21196 if force else 0)

    # -- time -------------------------------------------------------------------------------
    def _collect(self, out: list[Any]) -> None:
        for o in out:
            try:
                o.msg.pack(self.vehicle)
            except Exception as exc:  # the real run would have to drop this message
                raise AssertionError(f"the autopilot emitted an unpackable {o.msg}: "
                                     f"{exc!r}") from exc
            self.out.append((o.link, o.msg))

    def run(self, seconds: float) -> None:
        for _ in range(round(seconds / self.stepper.dt_s)):
            self._collect(self.stepper.frame())

    def run_until(self, predicate: Any, timeout_s: float) -> float:
        end = self.now + timeout_s
        while self.now < end:
            self._collect(self.stepper.frame())
            if predicate():
                return self.now
        raise AssertionError(f"condition not met within {timeout_s} s of simulated time")

    def past_init(self) -> Harness:
        """Run through INITIALISING into the boot mode (the first simulated second)."""
        if self.ap.mode == Mode.INITIALISING:
            self.run_until(lambda: self.ap.mode != Mode.INITIALISING, BOOT_INIT_S + 1.0)
        return self

    def boot(self) -> Harness:
        """Run until booted and the position estimate is good (GPS lock + EKF settle)."""
        self.run_until(lambda: self.ap.est.position_ok and self.ap.mode != Mode.INITIALISING,
                       60.0)
        self.run(0.1)
        return self

    def ready_guided(self) -> Harness:
        self.boot()
        assert self.set_mode(Mode.GUIDED) == 0
        assert self.arm() == 0
        return self

    # -- output -----------------------------------------------------------------------------
    def msgs(self, name: str) -> list[Any]:
        return [m for _, m in self.out if m.get_type() == name]

    def texts(self) -> list[str]:
        """STATUSTEXT texts with MAVLink 2 chunks (same non-zero id) joined."""
        texts: list[str] = []
        chunks: dict[int, int] = {}
        for m in self.msgs("STATUSTEXT"):
            if m.id and m.id in chunks:
                texts[chunks[m.id]] += m.text
            else:
                if m.id:
                    chunks[m.id] = len(texts)
                texts.append(m.text)
        return texts

    def clear(self) -> None:
        self.out.clear()

    @property
    def heading_deg(self) -> float:
        return math.degrees(self.world.state.heading_rad) % 360.0


@pytest.fixture
def harness() -> Iterator[Harness]:
    yield Harness()


@pytest.fixture
def make_harness() -> Any:
    return Harness

"""Start sitl-boat as a real subprocess on a free loopback port; stop it by PID.

Tests that talk to it are driven by vehicle time (the time_boot_ms of the messages they read),
never by the wall clock: wall-clock limits here only guard against a hang.
"""

from __future__ import annotations

import subprocess
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import pytest
from pymavlink import mavutil
from support.processes import BIN, SitlProcess, start_sitl, stop

FAST_BOOT = Path(__file__).with_name("fast_boot.yaml")
"""Open water with a 1 s GPS lock and 1 s EKF settle, for tests whose subject is not the
boot (the default boot takes 25 simulated seconds, like a real vehicle's)."""

WALL_GUARD_S = 60.0
"""Wall seconds after which a wait is taken to hang: a guard, never what decides a result."""


def read_until(m: mavutil.mavfile, done: Callable[[Any, int], bool],
               each: Callable[[Any, int], None] | None = None,
               wall_guard_s: float = WALL_GUARD_S) -> int:
    """Read every message from ``m`` until ``done(msg, now_ms)``; return ``now_ms``.

    ``now_ms`` is the vehicle time: the newest time_boot_ms read so far (-1 before any).
    ``each(msg, now_ms)`` sees every message first (e.g. to send something at a vehicle time).
    """
    now_ms = -1
    end = time.monotonic() + wall_guard_s
    while time.monotonic() < end:
        msg = m.recv_match(blocking=True, timeout=0.5)
        if msg is None:
            continue
        now_ms = max(now_ms, getattr(msg, "time_boot_ms", -1))
        if each is not None:
            each(msg, now_ms)
        if done(msg, now_ms):
            return now_ms
    raise AssertionError(f"hang: not done within {wall_guard_s:g} s of wall time "
                         f"(vehicle time {now_ms} ms)")


def read_for(m: mavutil.mavfile, vehicle_s: float,
             each: Callable[[Any, int], None] | None = None,
             wall_guard_s: float = WALL_GUARD_S) -> int:
    """Read every message for ``vehicle_s`` of vehicle time from the first one that has a
    time_boot_ms; return the vehicle time reached (ms)."""
    start: list[int] = []

    def done(_msg: Any, now_ms: int) -> bool:
        if now_ms >= 0 and not start:
            start.append(now_ms)
        return bool(start) and now_ms >= start[0] + round(vehicle_s * 1000)

    return read_until(m, done, each, wall_guard_s)


def drain(m: mavutil.mavfile, quiet_s: float,
          wall_guard_s: float = WALL_GUARD_S) -> tuple[int, int]:
    """Read until nothing has arrived for ``quiet_s`` of wall time; return (messages read,
    newest time_boot_ms among them or -1)."""
    count, newest = 0, -1
    end = time.monotonic() + wall_guard_s
    while time.monotonic() < end:
        msg = m.recv_match(blocking=True, timeout=quiet_s)
        if msg is None:
            return count, newest
        count += 1
        newest = max(newest, getattr(msg, "time_boot_ms", -1))
    raise AssertionError(f"never quiet for {quiet_s:g} s within {wall_guard_s:g} s of wall time "
                         f"(read {count}, newest time_boot_ms {newest})")


@pytest.fixture
def sitl_factory() -> Iterator:
    started: list[subprocess.Popen[str]] = []

    def factory(*args: str) -> SitlProcess:
        sitl = start_sitl(*args)
        started.append(sitl.proc)
        return sitl

    yield factory
    for proc in started:
        stop(proc)


@pytest.fixture
def sitl_tools() -> SimpleNamespace:
    """start_sitl / stop / BIN for tests that manage their own processes."""
    return SimpleNamespace(start_sitl=start_sitl, stop=stop, bin=BIN, fast_boot=FAST_BOOT)


@pytest.fixture
def vehicle() -> SimpleNamespace:
    """Reading helpers that drive a test by vehicle time, with wall-clock hang guards."""
    return SimpleNamespace(read_until=read_until, read_for=read_for, drain=drain)


@pytest.fixture
def sitl(sitl_factory) -> SitlProcess:
    """Lockstep with a fast boot: a client that joins (``connect(port, lockstep=True)``)
    gets simulated time exactly as fast as it reads, however loaded the machine is."""
    return sitl_factory("--lockstep", "--scenario", str(FAST_BOOT))


@pytest.fixture
def sitl_paced(sitl_factory) -> SitlProcess:
    """Paced at a modest speed-up, for clients that cannot join the lockstep and time
    themselves by the wall clock (MAVProxy's repeat timers)."""
    return sitl_factory("--speedup", "5", "--scenario", str(FAST_BOOT))

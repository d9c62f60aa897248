"""A pymavlink ground-station client for tests that talk to a real sitl-boat process.

With ``lockstep=True`` the client joins the simulator's lockstep (docs/sitl_boat.md): it sends
a TIMESYNC request and answers each of the simulator's TIMESYNC requests as pymavlink parses
it. pymavlink hands the test one message per parse, in order, so by the time a request is
answered the test has seen, and answered, everything before it: simulated time advances only
as fast as the test reads, and a test that is slow to act costs wall time, never vehicle time.
"""

from __future__ import annotations

import time
from typing import Any

from pymavlink import mavutil


def _answer_timesync(msg: Any, m: mavutil.mavfile) -> None:
    if msg.get_type() == "TIMESYNC" and msg.tc1 == 0:
        m.mav.timesync_send(max(1, time.monotonic_ns()), msg.ts1)


def join_lockstep(m: mavutil.mavfile) -> None:
    """From now on the simulator waits for this client (answers are sent as it reads)."""
    m.mav.set_callback(_answer_timesync, m)
    m.mav.timesync_send(0, max(1, time.monotonic_ns()))


def connect(port: int, source_system: int = 255, *, lockstep: bool = False,
            timeout_s: float = 10.0) -> mavutil.mavfile:
    m = mavutil.mavlink_connection(f"tcp:127.0.0.1:{port}", source_system=source_system,
                                   source_component=190, autoreconnect=False)
    if lockstep:
        join_lockstep(m)
    assert m.wait_heartbeat(timeout=timeout_s) is not None
    return m


def wait_for(m: mavutil.mavfile, predicate, msg_type, timeout_s: float = 10.0):
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        msg = m.recv_match(type=msg_type, blocking=True, timeout=0.5)
        if msg is not None and predicate(msg):
            return msg
    raise AssertionError(f"no matching {msg_type} within {timeout_s} s")

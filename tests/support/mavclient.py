"""A pymavlink ground-station client for tests that talk to a real sitl-boat process."""

from __future__ import annotations

import time

from pymavlink import mavutil


def connect(port: int, source_system: int = 255) -> mavutil.mavfile:
    m = mavutil.mavlink_connection(f"tcp:127.0.0.1:{port}", source_system=source_system,
                                   source_component=190, autoreconnect=False)
    assert m.wait_heartbeat(timeout=10) is not None
    return m


def wait_for(m: mavutil.mavfile, predicate, msg_type, timeout_s: float = 10.0):
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        msg = m.recv_match(type=msg_type, blocking=True, timeout=0.5)
        if msg is not None and predicate(msg):
            return msg
    raise AssertionError(f"no matching {msg_type} within {timeout_s} s")

"""Start sitl-boat as a real subprocess on a free loopback port; stop it by PID."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace

import pytest

BIN = Path(sys.executable).parent
FAST_BOOT = Path(__file__).with_name("fast_boot.yaml")
"""Open water with a 1 s GPS lock and 1 s EKF settle, for tests whose subject is not the
boot (the default boot takes 25 simulated seconds, like a real vehicle's)."""


@dataclass
class SitlProcess:
    proc: subprocess.Popen[str]
    port: int
    ready_line: str


def start_sitl(*args: str, timeout_s: float = 15.0) -> SitlProcess:
    """Run ``sitl-boat --listen tcp:127.0.0.1:0 ARGS`` and wait for its ready line."""
    cmd = [str(BIN / "sitl-boat"), "--listen", "tcp:127.0.0.1:0", *args]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + timeout_s
    assert proc.stdout is not None
    line = proc.stdout.readline()
    if "listening on tcp:127.0.0.1:" not in line or time.monotonic() > deadline:
        proc.kill()
        raise AssertionError(f"no ready line: {line!r} {proc.stderr.read() if proc.stderr else ''}")
    port = int(line.split("tcp:127.0.0.1:")[1].split()[0])
    return SitlProcess(proc, port, line.strip())


def stop(proc: subprocess.Popen[str], timeout_s: float = 5.0) -> int:
    if proc.poll() is None:
        os.kill(proc.pid, signal.SIGTERM)
        try:
            return proc.wait(timeout_s)
        except subprocess.TimeoutExpired:
            os.kill(proc.pid, signal.SIGKILL)
            return proc.wait(timeout_s)
    return proc.returncode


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
def sitl(sitl_factory) -> SitlProcess:
    return sitl_factory("--speedup", "20", "--scenario", str(FAST_BOOT))

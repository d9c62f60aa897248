"""Start sitl-boat as a real subprocess on a free loopback port; stop it by PID."""

from __future__ import annotations

import subprocess
from collections.abc import Iterator
from pathlib import Path
from types import SimpleNamespace

import pytest
from support.processes import BIN, SitlProcess, start_sitl, stop

FAST_BOOT = Path(__file__).with_name("fast_boot.yaml")
"""Open water with a 1 s GPS lock and 1 s EKF settle, for tests whose subject is not the
boot (the default boot takes 25 simulated seconds, like a real vehicle's)."""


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

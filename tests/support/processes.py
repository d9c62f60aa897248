"""Start and stop real sitl-boat / papf-companion processes on free loopback ports, by PID."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

BIN = Path(sys.executable).parent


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


def stop(proc: subprocess.Popen[Any], timeout_s: float = 5.0) -> int:
    """SIGTERM, then SIGKILL after `timeout_s`, by PID; the exit code."""
    if proc.poll() is None:
        os.kill(proc.pid, signal.SIGTERM)
        try:
            return proc.wait(timeout_s)
        except subprocess.TimeoutExpired:
            os.kill(proc.pid, signal.SIGKILL)
            return proc.wait(timeout_s)
    return proc.returncode

"""Stopping a suite stops all of it: no worker and no simulator outlives `suite run`.

A pool worker used to take the service's SIGTERM handling (HOLD, then end the run) and go on to
the next queued run after the suite process had gone, its simulator with it. Now SIGTERM stops
the suite as Ctrl-C does, and a worker also ends when the suite process is killed outright.
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.sitl

ROOT = Path(__file__).resolve().parents[2]
IMAZU = ROOT / "config" / "suites" / "imazu.yaml"
STARTUP_WAIT_S = 300.0  # spawning workers and simulators on a loaded machine: a wait, not a bound
STOP_WAIT_S = 60.0


def children_of() -> dict[int, list[int]]:
    """Parent pid -> child pids, from /proc."""
    tree: dict[int, list[int]] = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
        except OSError:
            continue
        ppid = int(stat.rsplit(")", 1)[1].split()[1])
        tree.setdefault(ppid, []).append(int(entry.name))
    return tree


def descendants(pid: int) -> list[int]:
    tree, out, todo = children_of(), [], [pid]
    while todo:
        for child in tree.get(todo.pop(), []):
            out.append(child)
            todo.append(child)
    return out


def cmdline(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode()
    except OSError:
        return ""


def alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


@pytest.mark.parametrize(("how", "backend"), [
    (signal.SIGTERM, []), (signal.SIGKILL, []), (signal.SIGTERM, ["--ray", "auto"])],
    ids=["sigterm", "sigkill", "ray-sigterm"])
def test_stopping_a_suite_leaves_no_worker_or_simulator_running(
        tmp_path: Path, how: int, backend: list[str]):
    suite = subprocess.Popen(
        [sys.executable, "-m", "papf_companion.cli", "suite", "run", str(IMAZU),
         "--only", "imazu-01,imazu-02,imazu-03,imazu-04,imazu-05,imazu-06", "--workers", "2",
         "--out", str(tmp_path / "out"), *backend],
        cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        start_new_session=True)
    try:
        deadline = time.monotonic() + STARTUP_WAIT_S
        sims: list[int] = []
        while time.monotonic() < deadline and suite.poll() is None:
            sims = [p for p in descendants(suite.pid) if "sitl-boat" in cmdline(p)]
            if len(sims) == 2:
                break
            time.sleep(0.2)
        assert len(sims) == 2, f"two runs never ran at once: {suite.poll()}"
        started = descendants(suite.pid)
        os.kill(suite.pid, how)
        suite.wait(STOP_WAIT_S)
        deadline = time.monotonic() + STOP_WAIT_S
        while time.monotonic() < deadline and any(alive(p) for p in started):
            time.sleep(0.2)
        left = [f"{p}: {cmdline(p)}" for p in started if alive(p)]
        assert not left, f"still running after the suite stopped: {left}"
        if how == signal.SIGTERM:
            assert suite.returncode == 130
            assert "Traceback" not in (suite.stderr.read() if suite.stderr else "")
    finally:
        with contextlib.suppress(OSError):  # the suite and all it started: its own group
            os.killpg(suite.pid, signal.SIGKILL)
        suite.wait(STOP_WAIT_S)

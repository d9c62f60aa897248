"""Same scenario, seed and config, same voyage: whatever else the machine is doing.

The demo runs twice in lockstep, the second time with a CPU burner on every core. The truth
logs (every state of the boat and the traffic, every event) must be byte-identical, and so
must the outcome fields of summary.json. Only wall-clock figures may differ.
"""

from __future__ import annotations

import hashlib
import json
import os
import signal
import subprocess
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import pytest
from support.processes import BIN

pytestmark = pytest.mark.sitl

OUTCOME_KEYS = ("goals_total", "goals_reached", "finished", "time_s", "distance_m",
                "collisions", "near_misses", "min_clearance_m", "min_vessel_distance_m",
                "failsafe_events", "truth_events", "service_cycles")
"""summary.json fields decided by the voyage (wall_s and the like are not)."""


@contextmanager
def cpu_burners() -> Iterator[list[int]]:
    """One busy loop per core, ended by PID."""
    procs = [subprocess.Popen(["sh", "-c", "while :; do :; done"])
             for _ in range(os.cpu_count() or 2)]
    try:
        yield [p.pid for p in procs]
    finally:
        for p in procs:
            os.kill(p.pid, signal.SIGKILL)
            p.wait(10)


def run_demo(out: Path) -> dict[str, Any]:
    res = subprocess.run([str(BIN / "papf-companion"), "demo", "--out", str(out), "--quiet"],
                         capture_output=True, text=True, timeout=900)
    assert res.returncode == 0, res.stderr[-2000:]
    return json.loads((out / "summary.json").read_text())


def sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def test_demo_is_the_same_voyage_idle_and_under_load(tmp_path: Path) -> None:
    idle = run_demo(tmp_path / "idle")
    with cpu_burners() as pids:
        assert pids
        loaded = run_demo(tmp_path / "loaded")
    assert sha256(tmp_path / "idle" / "truth.jsonl") == sha256(tmp_path / "loaded" /
                                                                "truth.jsonl")
    for key in OUTCOME_KEYS:
        assert idle[key] == loaded[key], key
    # the companion was never late: no wall-clock budget ran out in either run
    for run in ("idle", "loaded"):
        lines = (tmp_path / run / "truth.jsonl").read_text().splitlines()
        assert json.loads(lines[-1])["summary"]["lockstep"]["late_replies"] == 0, run

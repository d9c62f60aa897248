"""Logs survive restarts, are flushed within a second, rotate within a size budget."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from papf_companion.mavlink.tlog import TlogWriter, rotate_aside
from papf_companion.service.eventlog import EventLog


def _lines(path: Path) -> list[dict]:
    return [json.loads(line) for line in path.read_text().splitlines()]


def test_a_restart_keeps_the_previous_runs_event_log(tmp_path: Path) -> None:
    path = tmp_path / "events.jsonl"
    first = EventLog(path)
    first.write(1.0, "start", run=1)
    first.write(2.0, "error", text="the crash's evidence")
    first.close()
    second = EventLog(path)
    second.write(0.5, "start", run=2)
    second.close()
    assert [e["run"] for e in _lines(path) if e["event"] == "start"] == [2]
    old = _lines(tmp_path / "events.jsonl.1")
    assert [e["event"] for e in old] == ["start", "error"]


def test_a_restart_keeps_the_previous_runs_tlog(tmp_path: Path) -> None:
    path = tmp_path / "companion.tlog"
    frame = mavlink.MAVLink_heartbeat_message(6, 8, 0, 0, 0, 3).pack(mavlink.MAVLink(None))
    with TlogWriter(path) as t:
        t.write(frame, 1000.0)
    with TlogWriter(path) as t:
        t.write(frame, 2000.0)
        t.write(frame, 2000.1)
    assert (tmp_path / "companion.tlog.1").stat().st_size == 8 + len(frame)
    assert path.stat().st_size == 2 * (8 + len(frame))


def test_the_tlog_is_on_disk_within_a_second_without_close(tmp_path: Path) -> None:
    """kill -9 lost the last seconds: the file was flushed only on close."""
    path = tmp_path / "companion.tlog"
    frame = b"\xfd" + bytes(19)
    t = TlogWriter(path)
    t.write(frame, 100.0)  # the first record is flushed at once
    size_first = path.stat().st_size
    for i in range(1, 11):
        t.write(frame, 100.0 + i * 0.15)  # 1.5 s of records
    assert size_first == 28
    assert path.stat().st_size >= 28 * 7  # flushed again after a second of stamps
    t.close()


def test_the_event_log_rotates_within_its_budget(tmp_path: Path) -> None:
    path = tmp_path / "events.jsonl"
    log = EventLog(path, max_bytes=4096, keep=2)
    for i in range(1000):
        log.write(float(i), "estimate", x_m=float(i), text="x" * 40)
    log.close()
    files = sorted(tmp_path.iterdir())
    assert [f.name for f in files] == ["events.jsonl", "events.jsonl.1", "events.jsonl.2"]
    assert sum(f.stat().st_size for f in files) <= 3 * (4096 + 200)
    assert _lines(path)[-1]["x_m"] == 999.0  # the newest is in the current file


def test_plan_events_can_be_thinned(tmp_path: Path) -> None:
    path = tmp_path / "events.jsonl"
    log = EventLog(path, min_interval_s={"plan": 1.0})
    for i in range(40):  # 10 s at 4 Hz
        log.write(i * 0.25, "plan", i=i)
        log.write(i * 0.25, "estimate", i=i)
    log.close()
    kinds = [e["event"] for e in _lines(path)]
    assert kinds.count("plan") == 10 and kinds.count("estimate") == 40
    assert log.thinned == {"plan": 30} and log.counts["plan"] == 40


def test_rotate_aside_drops_the_oldest(tmp_path: Path) -> None:
    path = tmp_path / "a.log"
    for run in range(4):
        rotate_aside(path, keep=2)
        path.write_text(str(run))
    assert path.read_text() == "3"
    assert (tmp_path / "a.log.1").read_text() == "2"
    assert (tmp_path / "a.log.2").read_text() == "1"
    assert not (tmp_path / "a.log.3").exists()
    with pytest.raises(ValueError, match="keep"):
        rotate_aside(path, keep=-1)

"""The shell's hardening wiring: bad-data totals reach the event log now and then and at exit."""

from __future__ import annotations

import asyncio
import json
from pathlib import Path
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from papf_companion.service.app import BAD_DATA_PERIOD_S, CompanionService
from papf_companion.service.config import load_service_config


class Wall:
    def __init__(self) -> None:
        self.t_s = 100.0

    def __call__(self) -> float:
        return self.t_s


def _service(tmp_path: Path, wall: Wall) -> CompanionService:
    cfg = tmp_path / "service.yaml"
    cfg.write_text("""
connection: {url: "tcp:127.0.0.1:9"}
origin: {lat_deg: 47.0, lon_deg: 8.0}
goals: {waypoints: [{x_m: 0.0, y_m: 500.0}]}
clock: {lockstep: false}
logs: {tlog: false}
""")
    return CompanionService(load_service_config(cfg), log_dir=tmp_path, wall=wall)


def _frame(msg: Any) -> bytes:
    return msg.pack(mavlink.MAVLink(None, 1, 1))


def _events(tmp_path: Path, kind: str) -> list[dict[str, Any]]:
    lines = (tmp_path / "events.jsonl").read_text().splitlines()
    return [e for e in map(json.loads, lines) if e["event"] == kind]


def test_bad_data_totals_are_logged_each_period_and_at_exit(tmp_path, capsys) -> None:
    wall = Wall()
    svc = _service(tmp_path, wall)
    hb = _frame(mavlink.MAVLink_heartbeat_message(
        mavlink.MAV_TYPE_SURFACE_BOAT, mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA,
        mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 15, mavlink.MAV_STATE_ACTIVE, 3))
    bad = bytearray(hb)
    bad[-1] ^= 0xFF  # a CRC failure
    svc.tick()
    svc.on_bytes(hb + bytes(bad) + hb)
    stranger = mavlink.MAVLink_heartbeat_message(
        mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0, 3).pack(
        mavlink.MAVLink(None, 77, 1))
    svc.on_bytes(stranger)
    wall.t_s += BAD_DATA_PERIOD_S + 1.0
    svc.tick()
    assert svc.events.counts.get("bad_data") == 1, svc.events.counts
    wall.t_s += 1.0
    svc.tick()  # nothing new: no second report
    assert svc.events.counts.get("bad_data") == 1
    asyncio.run(svc.shutdown())
    svc.close_logs()
    reports = _events(tmp_path, "bad_data")
    assert len(reports) == 2 and reports[-1]["final"] is True, reports
    grown = reports[0]["since_last"]
    assert any(k.startswith("codec.") for k in grown), grown
    assert grown.get("link.other_source") == 1, grown
    assert reports[-1]["totals"] == reports[0]["totals"]
    assert "bad data, totals:" in capsys.readouterr().err


LAT0, LON0 = 47.0, 8.0
WRAP_MS = 2**32


def _position(boot_ms: int, north_m: float) -> bytes:
    return _frame(mavlink.MAVLink_global_position_int_message(
        boot_ms % WRAP_MS, int((LAT0 + north_m / 111_200.0) * 1e7), int(LON0 * 1e7), 0, 0,
        100, 0, 0, 0))


def _heartbeat() -> bytes:
    return _frame(mavlink.MAVLink_heartbeat_message(
        mavlink.MAV_TYPE_SURFACE_BOAT, mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA,
        mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 15, mavlink.MAV_STATE_ACTIVE, 3))


def _sail(svc: CompanionService, wall: Wall, start_ms: int, n: int,
          odd: dict[int, int] | None = None) -> None:
    """n positions 0.2 s apart going north at 1 m/s; `odd` re-stamps some (index -> ms)."""
    for i in range(n):
        wall.t_s += 0.2
        stamp = (odd or {}).get(i, start_ms + 200 * i)
        svc.on_bytes(_heartbeat() + _position(stamp, 0.2 * i))


def test_a_position_stamped_far_ahead_is_skipped_before_the_filter(tmp_path) -> None:
    """Before: the sample reached the filter, which had to refuse it on its own."""
    wall = Wall()
    svc = _service(tmp_path, wall)
    _sail(svc, wall, 10_000, 30, odd={15: 10_000 + 200 * 15 + 2**31})
    f = svc.core.sensing.filter
    assert f is not None
    assert svc.clock.judge.rejected_ahead == 1
    assert f.rejected_times == 0, "the off-stream sample reached the filter"
    assert svc.bad_data_counts()["time.ahead"] == 1


def test_positions_after_the_boot_clock_wraps_keep_the_estimate_moving(tmp_path) -> None:
    """time_boot_ms is a uint32: after 49.7 days it wraps to 0; the sample time is the
    clock's unwrapped one, and the estimate follows the positions across the wrap."""
    wall = Wall()
    svc = _service(tmp_path, wall)
    _sail(svc, wall, WRAP_MS - 3_000, 40)  # crosses the wrap 15 reports in
    f = svc.core.sensing.filter
    assert f is not None and f.rejected_times == 0
    est = svc.core.sensing.estimate(svc.now_s())
    assert est is not None and est.position_age_s < 0.5, est
    assert abs(est.y_m - 0.2 * 39) < 1.0, est


def test_the_logs_section_sets_the_budget_the_keep_and_the_plan_rate(tmp_path) -> None:
    cfg = tmp_path / "service.yaml"
    cfg.write_text("""
connection: {url: "tcp:127.0.0.1:9"}
origin: {lat_deg: 47.0, lon_deg: 8.0}
goals: {waypoints: [{x_m: 0.0, y_m: 500.0}]}
logs: {max_mb: 2, keep: 1, plan_every_s: 1.0}
""")
    for run in range(3):  # three starts: only `keep` earlier files stay
        svc = CompanionService(load_service_config(cfg), log_dir=tmp_path)
        for i in range(10):  # a plan per 0.2 s: one a second is written
            svc.events.write(0.2 * i, "plan", run=run)
        svc.close_logs()
    assert svc.tlog is not None
    assert svc.tlog.max_bytes == svc.events.max_bytes == 2 * 1024 * 1024
    assert sorted(p.name for p in tmp_path.glob("events.jsonl*")) == [
        "events.jsonl", "events.jsonl.1"]
    assert sorted(p.name for p in tmp_path.glob("companion.tlog*")) == [
        "companion.tlog", "companion.tlog.1"]
    plans = _events(tmp_path, "plan")
    assert [e["t_s"] for e in plans] == [0.0, 1.0], plans
    assert svc.events.thinned == {"plan": 8}

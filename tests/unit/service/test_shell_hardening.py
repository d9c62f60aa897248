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

"""Shadow comparison: the service's plans against the boat's own track."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink
from unit.analysis.logbuild import T0_US, heartbeat, packer, position, record

from papf_companion.analysis.shadow import (
    BoatSample,
    compare,
    enu_to_compass_deg,
    shadow_report,
    wrap_deg,
)
from papf_companion.cli import main


def boat_north_then_east(turn_s: float, end_s: float = 60.0) -> list[BoatSample]:
    """2 m/s north, turning to east (090) at ``turn_s``; 5 Hz."""
    return [BoatSample(i / 5, 0.0 if i / 5 < turn_s else 90.0, 2.0)
            for i in range(int(end_s * 5) + 1)]


def plan(t_s: float, heading_compass_deg: float, speed_mps: float, active: bool) -> dict:
    return {"event": "plan", "t_s": t_s, "status": "ok",
            "heading_deg": (90.0 - heading_compass_deg) % 360.0, "speed_mps": speed_mps,
            "encounters": [{"id": "235000001", "situation": "head_on", "active": active}]}


def test_angles() -> None:
    assert enu_to_compass_deg(0.0) == 90.0 and enu_to_compass_deg(90.0) == 0.0
    assert wrap_deg(350.0) == -10.0 and wrap_deg(-190.0) == 170.0


def test_the_service_would_have_turned_away_fifteen_seconds_sooner() -> None:
    # the service holds north until 10 s, then asks for 060 while the encounter is active;
    # the person at the helm turns only at 25 s
    plans = [plan(t / 5, 0.0 if t / 5 < 10.0 else 60.0, 2.5, active=t / 5 >= 8.0)
             for t in range(0, 301)]
    result = compare(plans, boat_north_then_east(turn_s=25.0))
    assert result.plans == len(plans) and len(result.samples) == len(plans)
    at_12 = next(s for s in result.samples if s.t_s == 12.0)
    assert at_12.heading_diff_deg == 60.0 and at_12.speed_diff_mps == pytest.approx(0.5)
    at_30 = next(s for s in result.samples if s.t_s == 30.0)
    assert at_30.heading_diff_deg == -30.0  # the boat went further round than the service
    [turn] = result.turns
    assert turn.contact == "235000001" and turn.active_from_s == 8.0
    assert turn.service_turn_s == 10.0 and turn.boat_turn_s == 25.0
    assert turn.lead_s == pytest.approx(15.0)
    summary = result.summary()
    assert summary["heading_diff_deg"]["max_abs"] == 60.0
    assert summary["time_diverged_s"] == pytest.approx(50.0, abs=0.5)  # 10-25 s and 25-60 s
    assert summary["turn_aways"][0]["lead_s"] == 15.0


def test_boat_that_never_turns_and_plans_that_match_nothing() -> None:
    plans = [plan(t, 45.0, 2.0, active=True) for t in range(10)]
    result = compare(plans, boat_north_then_east(turn_s=math.inf, end_s=20.0))
    assert result.turns[0].boat_turn_s is None and result.turns[0].lead_s is None
    far = compare([plan(500.0, 0.0, 2.0, active=False)], boat_north_then_east(30.0))
    assert far.samples == [] and far.summary()["heading_diff_deg"]["median"] is None
    stalled = compare([{**plan(5.0, 0.0, 0.0, False), "status": "stalled"}],
                      boat_north_then_east(30.0))
    assert stalled.samples == []  # only steering plans are compared


def write_shadow_run(tmp_path: Path, with_target: bool) -> tuple[Path, Path]:
    """A tlog of the boat going north then east (the autopilot's own positions), and the
    service's plans; with ``with_target`` the companion also sent one guided target."""
    mav, comp = packer(), packer(1, 191)
    data = bytearray()
    lat, lon = 50.0, -1.2
    for i in range(301):
        t_ms = 1000 + i * 200
        vn, ve = (2.0, 0.0) if t_ms < 26_000 else (0.0, 2.0)
        lat += vn * 0.2 / 111_320.0
        lon += ve * 0.2 / (111_320.0 * math.cos(math.radians(50.0)))
        t_us = T0_US + t_ms * 1000
        if i % 5 == 0:
            data += record(heartbeat(mav, custom_mode=0, armed=True), t_us)
        data += record(position(mav, t_ms, lat, lon, vn, ve, 0 if vn else 9000), t_us + 10)
    if with_target:
        msg = mavlink.MAVLink_set_attitude_target_message(2000, 1, 1, 39, [1, 0, 0, 0], 0, 0, 0,
                                                          0.5)
        data += record(bytes(msg.pack(comp)), T0_US + 2_000_000)
    tlog = tmp_path / "run.tlog"
    tlog.write_bytes(bytes(data))
    events = tmp_path / "events.jsonl"
    lines = [plan(1.0 + t / 5, 0.0 if t / 5 < 10.0 else 60.0, 2.0, active=t / 5 >= 8.0)
             for t in range(0, 290)]
    events.write_text("\n".join(json.dumps(e) for e in [{"event": "start", "t_s": 0.0}, *lines])
                      + "\n")
    return tlog, events


def test_report_from_files_counts_what_each_source_sent(tmp_path: Path) -> None:
    tlog, events = write_shadow_run(tmp_path, with_target=True)
    report = shadow_report(tlog, events)
    assert report["sent"] == {"1:191": {"targets": 1, "commands": 0}}
    [turn] = report["turn_aways"]
    assert turn["service_turn_s"] == pytest.approx(11.0)
    assert turn["boat_turn_s"] == pytest.approx(26.0, abs=0.2)
    assert turn["lead_s"] == pytest.approx(15.0, abs=0.2)


def test_analyze_shadow_writes_the_comparison(tmp_path: Path, capsys) -> None:
    tlog, events = write_shadow_run(tmp_path, with_target=False)
    out = tmp_path / "out"
    rc = main(["analyze", str(tlog), "--events", str(events), "--shadow", "--out", str(out),
               "--no-figures", "--no-progress"])
    assert rc == 0
    summary = json.loads((out / "summary.json").read_text())
    shadow = summary["shadow"]
    assert shadow["sent"] == {} and shadow["compared"] > 250
    assert shadow["turn_aways"][0]["lead_s"] == pytest.approx(15.0, abs=0.2)
    assert "would have turned away 15.0 s sooner" in capsys.readouterr().out


def test_analyze_shadow_needs_the_events(tmp_path: Path, capsys) -> None:
    tlog, _ = write_shadow_run(tmp_path, with_target=False)
    assert main(["analyze", str(tlog), "--shadow", "--out", str(tmp_path / "o")]) == 2
    assert "--shadow needs --events" in capsys.readouterr().err

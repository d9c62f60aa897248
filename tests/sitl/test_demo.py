"""`papf-companion demo`, the README's first command, end to end from the command line."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

from support.processes import BIN


def test_demo_reaches_its_goal_without_collision_and_writes_its_outputs(tmp_path: Path) -> None:
    out = tmp_path / "demo"
    res = subprocess.run([str(BIN / "papf-companion"), "demo", "--out", str(out), "--quiet"],
                         capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr[-2000:]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["goals_reached"] == summary["goals_total"] == 1
    assert summary["collisions"] == 0
    assert set(summary["min_clearance_m"]) == {"round_island", "crescent_reef"}
    assert set(summary["min_vessel_distance_m"]) == {"235000001", "235000002"}
    assert min(summary["min_vessel_distance_m"].values()) >= 10.0
    assert summary["distance_m"] > 1000.0  # the goal is 1000 m north of home
    for name in ("track.png", "companion.tlog", "vehicle.tlog", "events.jsonl", "truth.jsonl"):
        assert (out / name).stat().st_size > 1000, name
    # the generated config is a valid service config that names the simulator's port
    from papf_companion.service.config import load_service_config

    assert load_service_config(out / "service.yaml").connection.url.startswith("tcp:127.0.0.1:")
    assert (out / "track.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "demo: OK" in res.stderr

    # The log analysis reads the demo's own logs: the service's tlog with its event log and
    # the scenario's chart, and agrees with the simulator's truth.
    scenario = Path(__file__).resolve().parents[2] / "config" / "sim" / "islands_traffic.yaml"
    res = subprocess.run([str(BIN / "papf-companion"), "analyze", str(out / "companion.tlog"),
                          "--scenario", str(scenario), "--events", str(out / "events.jsonl"),
                          "--out", str(tmp_path / "analysis"), "--no-progress"],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr[-2000:]
    analysis = json.loads((tmp_path / "analysis" / "summary.json").read_text())
    assert analysis["vehicle"]["type"] == "SURFACE_BOAT"
    assert analysis["safety"]["collisions"] == 0
    names = {o["name"]: o["min_clearance_m"] for o in analysis["safety"]["obstacles"]}
    # point-to-outline from the log vs hull-to-outline from truth: within a hull length
    for name, truth_m in summary["min_clearance_m"].items():
        assert abs(names[name] - truth_m) < 3.0, (name, names[name], truth_m)
    mmsis = {c["mmsi"] for c in analysis["safety"]["contacts"]}
    assert mmsis == {235000001, 235000002}
    assert analysis["time_in_mode_s"]["GUIDED"] > 0.5 * summary["time_s"]


def test_demo_refuses_a_scenario_without_a_task(tmp_path: Path) -> None:
    scen = Path(__file__).resolve().parents[2] / "config" / "sim" / "open_water.yaml"
    res = subprocess.run([str(BIN / "papf-companion"), "demo", "--out", str(tmp_path),
                          "--scenario", str(scen)], capture_output=True, text=True, timeout=60)
    assert res.returncode == 2
    assert "task.goals" in res.stderr

"""`papf-companion demo`, the README's first command, end to end from the command line."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

from support.processes import BIN


def test_demo_reaches_its_goal_without_collision_and_writes_its_outputs(tmp_path: Path) -> None:
    out = tmp_path / "demo"
    res = subprocess.run([str(BIN / "papf-companion"), "demo", "--out", str(out), "--speedup",
                          "30", "--quiet"], capture_output=True, text=True, timeout=240)
    assert res.returncode == 0, res.stderr[-2000:]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["goals_reached"] == summary["goals_total"] == 1
    assert summary["collisions"] == 0
    assert set(summary["min_clearance_m"]) == {"round_island", "crescent_reef"}
    assert set(summary["min_vessel_distance_m"]) == {"235000001", "235000002"}
    assert min(summary["min_vessel_distance_m"].values()) >= 10.0
    assert summary["distance_m"] > 1000.0  # the goal is 1000 m north of home
    for name in ("track.png", "companion.tlog", "vehicle.tlog", "events.jsonl", "service.yaml"):
        assert (out / name).stat().st_size > 1000, name
    assert (out / "track.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "demo: OK" in res.stderr


def test_demo_refuses_a_scenario_without_a_task(tmp_path: Path) -> None:
    scen = Path(__file__).resolve().parents[2] / "config" / "sim" / "open_water.yaml"
    res = subprocess.run([str(BIN / "papf-companion"), "demo", "--out", str(tmp_path),
                          "--scenario", str(scen)], capture_output=True, text=True, timeout=60)
    assert res.returncode == 2
    assert "task.goals" in res.stderr

"""The paper's three experiments: the outcomes docs/reproduction.md reports."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

from papf_companion.planning import PlannerParams
from papf_companion.reproduction.experiments import reproduce

METRIC_KEYS = {
    "reached",
    "status",
    "steps",
    "time_s",
    "path_length_m",
    "max_turn_deg_per_step",
    "total_heading_change_deg",
    "heading_reversals",
    "min_clearance_m",
}  # the documented metrics (docs/reproduction.md); every run also carries these:
EXTRA_KEYS = {"reason", "mean_speed_mps", "max_turn_deg_per_step_after_10s"}


ROOT = Path(__file__).resolve().parents[3]


def run_cli(*args: str) -> subprocess.CompletedProcess[str]:
    """`papf-companion ARGS` in a child process, as a user runs it."""
    return subprocess.run(
        [sys.executable, "-m", "papf_companion.cli", *args],
        capture_output=True,
        text=True,
        timeout=120,
    )


@pytest.fixture(scope="module")
def results(tmp_path_factory) -> dict:
    out = tmp_path_factory.mktemp("reproduce")
    reproduce(out)
    doc = json.loads((out / "results.json").read_text())
    doc["_out"] = str(out)
    return doc


def test_results_have_exactly_the_documented_shape(results: dict) -> None:
    assert set(results) - {"_out"} == {"table1", "crescent", "reachability"}
    assert set(results["table1"]) == {"tapf", "al", "al_va", "papf"}
    assert set(results["crescent"]) == {"tapf", "papf"}
    assert set(results["reachability"]) == {"tapf", "papf"}
    for m in [*results["table1"].values(), *results["crescent"].values()]:
        assert set(m) == METRIC_KEYS | EXTRA_KEYS
    for r in results["reachability"].values():
        assert set(r) == {"reached", "total", "runs"}
        assert r["total"] == 11 and len(r["runs"]) == 11
        assert all(set(run) == METRIC_KEYS | EXTRA_KEYS | {"goal"} for run in r["runs"])
        assert r["reached"] == sum(run["reached"] for run in r["runs"])
    out = Path(results["_out"])
    for name in (
        "table1.md",
        "table1.png",
        "crescent.png",
        "reachability_tapf.png",
        "reachability_papf.png",
    ):
        assert (out / name).stat().st_size > 0


def test_table1_claims(results: dict) -> None:
    t = results["table1"]
    limit_deg = math.degrees(PlannerParams().max_turn_per_step_rad)
    assert all(m["reached"] for m in t.values())
    assert t["tapf"]["max_turn_deg_per_step"] > 3 * limit_deg  # TAPF turns sharply
    # AL: max turn down to the limit at about TAPF's steps (paper: +0.2 %).
    assert t["al"]["max_turn_deg_per_step"] <= limit_deg + 1e-9
    assert abs(t["al"]["steps"] / t["tapf"]["steps"] - 1) < 0.05
    # AL+VA: far fewer steps (paper: -45 %; ours: see docs/reproduction.md).
    assert t["al_va"]["steps"] / t["tapf"]["steps"] < 0.7
    # PAPF: fewest steps, max turn at the AL limit, the smoothest path.
    assert t["papf"]["steps"] < min(t[v]["steps"] for v in ("tapf", "al", "al_va"))
    assert t["papf"]["max_turn_deg_per_step"] <= limit_deg + 1e-9
    # Its turns at the limit are the first swing onto its course; underway it turns gently.
    assert t["papf"]["max_turn_deg_per_step_after_10s"] < 0.25 * limit_deg
    assert t["papf"]["total_heading_change_deg"] < min(
        t[v]["total_heading_change_deg"] for v in ("tapf", "al", "al_va")
    )


def test_crescent_traps_tapf_and_papf_escapes(results: dict) -> None:
    c = results["crescent"]
    assert not c["tapf"]["reached"] and c["tapf"]["status"] == "stalled"
    assert c["papf"]["reached"] and c["papf"]["min_clearance_m"] > 0
    assert c["tapf"]["heading_reversals"] > 100  # it shakes at the back of the bay


def test_papf_leaves_the_crescent_to_starboard(results: dict) -> None:
    """On the symmetry axis a zero deviation counts as >= 0: PAPF passes the southern horn."""
    from papf_companion.reproduction.experiments import load_experiments, run_variant

    run = run_variant(load_experiments().crescent, "papf")
    assert run.metrics.reached
    assert run.xy_m[:, 1].min() < -55.0 and run.xy_m[:, 1].max() < 5.0


def test_reachability_tapf_some_papf_all(results: dict) -> None:
    r = results["reachability"]
    assert r["tapf"]["reached"] == 6
    # TAPF fails exactly in the island's shadow, where start, island and goal line up.
    for run in r["tapf"]["runs"]:
        in_shadow = abs(run["goal"]["y_m"]) <= 50.0
        assert run["reached"] is not in_shadow
    assert r["papf"]["reached"] == 11
    assert all(run["min_clearance_m"] > 0 for run in r["papf"]["runs"])


def test_cli_plan_writes_run_json_and_png(tmp_path: Path) -> None:
    proc = run_cli(
        "plan",
        str(ROOT / "config/scenarios/table1.yaml"),
        "--variant",
        "al",
        "--out",
        str(tmp_path),
    )
    assert proc.returncode == 0, proc.stderr
    doc = json.loads((tmp_path / "run.json").read_text())
    assert set(doc) >= METRIC_KEYS and doc["variant"] == "al" and doc["reached"] is True
    assert len(doc["path"]["x_m"]) == doc["steps"] + 1
    assert (tmp_path / "run.png").stat().st_size > 10_000


def test_cli_bad_scenario_exits_2_with_one_line(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\nstart: {x_m: 0, y_m: 0}\ngoal: {x_m: 1, y_m: 1}\nwind: 3\n")
    proc = run_cli("plan", str(bad), "--out", str(tmp_path))
    assert proc.returncode == 2
    assert "wind" in proc.stderr and "unknown key" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_sensitivity_rows_match_the_doc() -> None:
    """docs/reproduction.md: the crescent is escaped from d_prd = 60 m; below 50 m PAPF also
    misses the centre reachability goal."""
    from papf_companion.reproduction.experiments import sensitivity

    rows = {r["d_prd_m"]: r for r in sensitivity()}
    for d_prd, row in rows.items():
        assert row["table1_reached"]
        assert row["crescent_reached"] is (d_prd >= 60.0)
        assert row["reachability_reached"] == (11 if d_prd >= 50.0 else 10)


def test_cli_plan_with_several_goals_aggregates_the_metrics(tmp_path: Path) -> None:
    proc = run_cli(
        "plan",
        str(ROOT / "config/scenarios/reachability.yaml"),
        "--variant",
        "tapf",
        "--out",
        str(tmp_path),
    )
    assert proc.returncode == 1  # not every goal reached
    doc = json.loads((tmp_path / "run.json").read_text())
    assert set(doc) >= METRIC_KEYS and len(doc["runs"]) == 11
    assert doc["reached"] is False and doc["reason"] == "6 of 11 goals reached"
    assert doc["steps"] == sum(r["metrics"]["steps"] for r in doc["runs"])
    assert doc["min_clearance_m"] == min(r["metrics"]["min_clearance_m"] for r in doc["runs"])

"""`papf-companion suite run` and `sweep` end to end on Imazu cases, judged by the truth log.

Each run is sitl-boat and the service in lockstep, so the figures do not depend on the load.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import pytest
import yaml

from papf_companion.cli import main
from papf_companion.demo.run import read_truth
from papf_companion.demo.summary import Geometry, closest_approaches

pytestmark = pytest.mark.sitl

ROOT = Path(__file__).resolve().parents[2]
IMAZU = ROOT / "config" / "suites" / "imazu.yaml"


def rows_of(path: Path) -> list[dict[str, str]]:
    with path.open(encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def test_suite_run_scores_from_the_truth_and_writes_tables_and_figures(tmp_path: Path):
    out = tmp_path / "out"
    rc = main(["suite", "run", str(IMAZU), "--only", "imazu-02", "--workers", "1",
               "--out", str(out)])
    (row,) = rows_of(out / "results.csv")
    assert rc == (0 if row["ok"] == "True" else 1)
    run = out / "runs" / "imazu-02"
    states, truth = read_truth(run / "truth.jsonl")
    assert truth, "no truth summary"
    # the row's figures are the truth's: collisions, near misses, closest hull distance
    assert int(row["collisions"]) == truth["collisions"]
    assert int(row["near_misses"]) == truth["near_misses"]
    geo = Geometry.from_scenario(run / "scenario.yaml")
    (approach,) = closest_approaches(states, geo).values()
    assert float(row["min_vessel_m"]) == pytest.approx(approach.distance_m, abs=0.01)
    (sim_min,) = [v for k, v in truth["min_distance_m"].items() if k.startswith("vessel:")]
    assert sim_min <= float(row["min_vessel_m"]) + 1e-6  # the 10 Hz minimum is never larger
    assert float(row["min_vessel_m"]) - sim_min < 1.0
    # the goal: the truth track ends inside its acceptance circle
    goal = yaml.safe_load((run / "scenario.yaml").read_text())["task"]["goals"][0]
    end = states[-1]["own"]
    reached = math.hypot(end["x_m"] - goal["x_m"], end["y_m"] - goal["y_m"]) <= \
        goal["acceptance_radius_m"] + 1.0
    assert (row["reached"] == "True") == reached
    (enc,) = rows_of(out / "encounters.csv")
    assert enc["situation"] == "crossing give-way" and enc["rule"] == "15/16"
    assert enc["verdict"] in ("pass", "fail")
    assert (run / "track.png").stat().st_size > 20_000  # among the worst 10
    assert not (run / "vehicle.tlog").exists()
    md = (out / "summary.md").read_text()
    assert "| imazu-02 | crossing from starboard |" in md


def test_holding_course_in_imazu_collides_and_is_scored_a_failure(tmp_path: Path):
    """AIS off, so the service never sees the targets: the own ship holds its course and the
    truth records a collision with each stated target, which the suite reports as a failure."""
    suite = yaml.safe_load(IMAZU.read_text())
    suite["service"] = {"telemetry": {"ais": False}}
    suite["service_config"] = str(ROOT / "config" / "service.yaml")
    path = tmp_path / "blind.yaml"
    path.write_text(yaml.safe_dump(suite))
    out = tmp_path / "out"
    rc = main(["suite", "run", str(path), "--only", "imazu-01,imazu-05", "--workers", "2",
               "--out", str(out)])
    assert rc == 1
    rows = {r["run"]: r for r in rows_of(out / "results.csv")}
    assert set(rows) == {"imazu-01", "imazu-05"}
    for name, r in rows.items():
        assert r["status"] == "failed" and int(r["collisions"]) >= 1, r
        assert "collision with" in r["failure"]
        summary = json.loads((out / "runs" / name / "summary.json").read_text())
        hit = {e["with"] for e in summary["truth_events"] if e["event"] == "collision"}
        assert hit, name
        assert (out / "runs" / name / "track.png").exists()
    # imazu-05: both the head-on and the crossing target are hit, near the stated TCPA
    summary = json.loads((out / "runs" / "imazu-05" / "summary.json").read_text())
    hits = [e for e in summary["truth_events"] if e["event"] == "collision"]
    assert len({e["with"] for e in hits}) == 2
    assert all(abs(e["t_s"] - (7.2 + 150.0)) < 15.0 for e in hits)


def test_sweep_over_two_parameters_writes_one_table_and_its_plot(tmp_path: Path):
    out = tmp_path / "out"
    main(["sweep", str(IMAZU), "--only", "imazu-01", "--param", "planner.k_rep=100,400",
          "--param", "planner.d_prd_m=40,80", "--workers", "2", "--plots", "0",
          "--out", str(out)])
    rows = rows_of(out / "results.csv")
    assert [r["run"] for r in rows] == [f"p{i:03d}-imazu-01" for i in range(4)]
    assert rows[3]["params"] == "planner.k_rep=400 planner.d_prd_m=80"
    used = yaml.safe_load((out / "runs" / "p002-imazu-01" / "service.yaml").read_text())
    assert used["planner"]["k_rep"] == 400 and used["planner"]["d_prd_m"] == 40
    combos = rows_of(out / "combos.csv")
    assert [(c["planner.k_rep"], c["planner.d_prd_m"]) for c in combos] == [
        ("100", "40"), ("100", "80"), ("400", "40"), ("400", "80")]
    assert (out / "sweep.png").stat().st_size > 20_000
    assert "## Per parameter combination" in (out / "summary.md").read_text()


def test_a_run_among_islands_is_judged_against_its_passage_sailed_without_traffic(
        tmp_path: Path):
    out = tmp_path / "out"
    main(["suite", "run", str(ROOT / "config" / "suites" / "random.yaml"), "--only",
          "random-005", "--workers", "1", "--out", str(out)])
    run = out / "runs" / "random-005"
    states, _ = read_truth(run / "truth.jsonl")
    passage, _ = read_truth(run / "passage" / "truth.jsonl")
    scenario = yaml.safe_load((run / "scenario.yaml").read_text())
    assert scenario["traffic"] and scenario["obstacles"]
    assert {v["mmsi"] for s in states for v in s.get("vessels", [])}
    assert not [v for s in passage for v in s.get("vessels", [])]  # the same voyage, no ships
    assert yaml.safe_load((run / "passage" / "scenario.yaml").read_text()) == \
        {**scenario, "traffic": []}
    # the passage goes round the island too: it is not the straight start heading
    start_deg = passage[0]["own"]["heading_deg"]
    assert max(abs((s["own"]["heading_deg"] - start_deg + 180.0) % 360.0 - 180.0)
               for s in passage if s["own"]["speed_mps"] > 1.0) > 10.0
    encounters = rows_of(out / "encounters.csv")
    assert encounters and {e["reference"] for e in encounters} == {"passage"}

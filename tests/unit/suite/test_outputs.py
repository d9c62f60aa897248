"""Progress lines, the results tables and the sweep's grid, on made-up rows."""

from __future__ import annotations

import csv
import io
from pathlib import Path

import pytest

from papf_companion.config.errors import ConfigError
from papf_companion.suite.plots import plot_sweep, runs_to_plot
from papf_companion.suite.progress import Progress, format_duration
from papf_companion.suite.report import totals, write_outputs
from papf_companion.suite.score import ROW_FIELDS, error_row, severity, straight_m
from papf_companion.suite.spec import RunSpec
from papf_companion.suite.sweep import (
    combinations,
    combo_scores,
    parse_param,
    sweep_runs,
)


def row(name, *, ok=True, collisions=0, near=0, reached=True, colregs_fail=0, min_vessel=20.0):
    r = dict.fromkeys(ROW_FIELDS)
    r.update({"run": name, "situation": "s", "status": "ok" if ok else "failed", "ok": ok,
              "reached": reached, "collisions": collisions, "near_misses": near,
              "colregs_fail": colregs_fail, "colregs_pass": 1, "encounters": 1 + colregs_fail,
              "min_vessel_m": min_vessel, "time_s": 300.0, "path_m": 600.0})
    return r


def enc(run, verdict="pass", reasons=""):
    return {"run": run, "name": "T1", "situation": "head-on", "verdict": verdict,
            "reasons": reasons, "mmsi": 1}


def test_worst_first_errors_collisions_near_misses_then_distance():
    rows = [row("fine", min_vessel=40.0), row("tight", min_vessel=6.0),
            row("hit", ok=False, collisions=1, min_vessel=0.0),
            error_row("broken", "s", "", "RuntimeError: x", 1.0),
            row("brush", ok=False, near=2, min_vessel=3.0),
            row("rude", colregs_fail=1, min_vessel=30.0)]
    order = [r["run"] for r in sorted(rows, key=severity)]
    assert order == ["broken", "hit", "brush", "rude", "tight", "fine"]
    assert runs_to_plot(rows, 1) == ["broken", "hit", "brush"]
    assert runs_to_plot(rows, 5)[-2:] == ["rude", "tight"]


def test_outputs_hold_every_run_and_the_totals(tmp_path: Path):
    results = [{"row": row("a"), "encounters": [enc("a")]},
               {"row": row("b", ok=False, collisions=1, min_vessel=0.0),
                "encounters": [enc("b", "fail", "rule 14: first action port, not starboard")]}]
    rows, encounters = write_outputs(tmp_path, "Suite t", results, {"suite": "t"})
    with (tmp_path / "results.csv").open() as fh:
        back = list(csv.DictReader(fh))
    assert [r["run"] for r in back] == ["a", "b"] and back[1]["collisions"] == "1"
    md = (tmp_path / "summary.md").read_text()
    assert "runs ok (all goals reached, no collision, no near miss): 1/2 (50 %)" in md
    assert "| head-on | 14 | 2 | 1/2 (50 %) | rule 14: first action port |" in md
    assert md.index("| b |") < md.index("| a |")  # worst first
    t = totals(rows, encounters)
    assert (t["collisions"], t["colregs_pass"], t["min_vessel_m"]) == (1, 1, 0.0)


def test_progress_plain_lines_and_bar():
    now = [0.0]
    out = io.StringIO()
    p = Progress(4, out, tty=False, clock=lambda: now[0])
    now[0] = 30.0
    p({"row": row("a")})
    now[0] = 60.0
    p({"row": {**row("b", ok=False), "failure": "collision with X"}})
    lines = out.getvalue().splitlines()
    assert lines[0] == "suite: a ok | 1/4 done, 0 failed, 2.0 runs/min, 1m30s left"
    assert lines[1] == ("suite: b failed: collision with X | 2/4 done, 1 failed, 2.0 runs/min, "
                        "1m00s left")
    bar = io.StringIO()
    p = Progress(2, bar, tty=True, clock=lambda: now[0])
    p({"row": row("a")})
    assert bar.getvalue().startswith("\r[############............] 1/2 done")
    assert format_duration(3725) == "1h02m"


def test_straight_line_is_to_each_acceptance_circle():
    goals = [{"x_m": 0.0, "y_m": 100.0, "acceptance_radius_m": 10.0},
             {"x_m": 100.0, "y_m": 100.0, "acceptance_radius_m": 5.0}]
    assert straight_m((0.0, 0.0), goals) == pytest.approx(90.0 + 95.0)


def test_params_parse_and_grid_in_order_or_sampled():
    assert parse_param("planner.k_rep=100,200, 400") == ("planner.k_rep", [100, 200, 400])
    for bad in ("planner.k_rep", "=1,2", "planner.k_rep=a,b", "planner..x=1"):
        with pytest.raises(ConfigError):
            parse_param(bad)
    params = [("a.x", [1, 2, 3]), ("b.y", [10.0, 20.0])]
    grid = combinations(params)
    assert grid[:3] == [{"a.x": 1, "b.y": 10.0}, {"a.x": 1, "b.y": 20.0},
                        {"a.x": 2, "b.y": 10.0}] and len(grid) == 6
    sample = combinations(params, sample=3, seed=5)
    assert sample == combinations(params, sample=3, seed=5) and len(sample) == 3
    assert all(c in grid for c in sample)
    with pytest.raises(ConfigError, match="twice"):
        combinations([("a.x", [1]), ("a.x", [2])])


def test_sweep_runs_and_scores_per_combination(tmp_path: Path):
    combos = combinations([("planner.k_rep", [100, 200])])
    runs = sweep_runs([RunSpec("r1", "s", {}), RunSpec("r2", "s", {})], combos)
    assert [r.name for r in runs] == ["p000-r1", "p000-r2", "p001-r1", "p001-r2"]
    assert runs[2].params == (("planner.k_rep", 200),)
    rows = [row("p000-r1"), row("p000-r2", ok=False, collisions=1, min_vessel=0.0),
            row("p001-r1", min_vessel=30.0), row("p001-r2", min_vessel=10.0)]
    rows[0]["path_ratio"] = rows[1]["path_ratio"] = 1.0
    scores = combo_scores(rows, [enc("p000-r1"), enc("p001-r1", "fail")], combos)
    assert scores[0]["ok_rate"] == 0.5 and scores[0]["collisions"] == 1
    assert scores[0]["min_vessel_m"] == 0.0 and scores[1]["mean_min_vessel_m"] == 20.0
    assert scores[1]["colregs_pass_rate"] == 0.0 and scores[0]["mean_path_ratio"] == 1.0
    plot_sweep(tmp_path / "sweep.png", scores, ["planner.k_rep"])
    assert (tmp_path / "sweep.png").stat().st_size > 10_000


def test_one_worker_runs_in_order_and_reports_each(monkeypatch):
    from papf_companion.suite import runner

    monkeypatch.setattr(runner, "run_task", lambda t: {"row": row(t), "encounters": []})
    seen = []
    results = runner.run_tasks(["a", "b", "c"], workers=1, on_done=lambda r: seen.append(
        r["row"]["run"]))
    assert [r["row"]["run"] for r in results] == ["a", "b", "c"] == seen


def test_ray_is_started_small_locally_and_joined_on_a_cluster():
    from papf_companion.suite.runner import RAY_LOCAL_OBJECT_STORE_BYTES, ray_init_kwargs

    local = ray_init_kwargs("auto", 2)
    assert local["num_cpus"] == 2 and "address" not in local
    assert local["object_store_memory"] == RAY_LOCAL_OBJECT_STORE_BYTES
    assert local["include_dashboard"] is False
    assert ray_init_kwargs("ray://head:10001", 2)["address"] == "ray://head:10001"

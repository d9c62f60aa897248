"""Suite files: bad input stops with the file, the key path and the fix."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from papf_companion.cli import main
from papf_companion.config.errors import ConfigError
from papf_companion.suite.spec import deep_merge, load_suite

GOOD = {
    "name": "tiny",
    "defaults": {"home": {"lat_deg": 50.78, "lon_deg": -1.2}, "truth": {"rate_hz": 2.0}},
    "scoring": {"near_miss_m": 3.0, "colregs": {"early_range_m": 80.0}},
    "scenarios": [{"name": "one", "situation": "open water",
                   "scenario": {"task": {"goals": [{"x_m": 0, "y_m": 100}]}}}],
}


def write(tmp_path: Path, data: dict) -> Path:
    p = tmp_path / "suite.yaml"
    p.write_text(yaml.safe_dump(data))
    return p


def test_a_good_suite_merges_defaults_and_scoring(tmp_path: Path):
    suite = load_suite(write(tmp_path, GOOD))
    (run,) = suite.runs
    assert run.scenario["home"]["lat_deg"] == 50.78
    assert run.scenario["truth"] == {"rate_hz": 2.0, "near_miss_m": 3.0}
    assert suite.scoring.colregs.early_range_m == 80.0
    assert suite.service_config.name == "service.yaml" and suite.service_config.is_file()


@pytest.mark.parametrize(("change", "where"), [
    ({"colour": 1}, "colour: unknown key"),
    ({"max_sim_s": -3}, "max_sim_s"),
    ({"scoring": {"near_miss": 3}}, "did you mean `near_miss_m`"),
    ({"scoring": {"colregs": {"early_range_m": "far"}}}, "scoring.colregs.early_range_m"),
    ({"scenarios": [{"name": "x", "scenario": {"task": {"goals": []}}}]}, "run x.task.goals"),
    ({"scenarios": [{"name": "x", "scenario": {"traffic": [{"mmsi": 1}],
                                               "task": {"goals": [{"x_m": 0, "y_m": 9}]}}}]},
     "traffic[0]"),
    ({"scenarios": []}, "no runs"),
    ({"service_config": "nowhere.yaml"}, "service_config"),
])
def test_bad_suites_name_the_key(tmp_path: Path, change: dict, where: str):
    with pytest.raises(ConfigError) as exc:
        load_suite(write(tmp_path, {**GOOD, **change}))
    assert where in str(exc.value)
    assert "suite.yaml" in str(exc.value)


def test_duplicate_run_names_are_refused(tmp_path: Path):
    twice = GOOD["scenarios"] * 2
    with pytest.raises(ConfigError, match="two runs are named 'one'"):
        load_suite(write(tmp_path, {**GOOD, "scenarios": twice}))


def test_the_command_exits_2_on_a_bad_suite(tmp_path: Path, capsys):
    path = write(tmp_path, {**GOOD, "colour": 1})
    assert main(["suite", "run", str(path), "--out", str(tmp_path / "o")]) == 2
    assert "colour" in capsys.readouterr().err
    assert main(["sweep", str(write(tmp_path, GOOD)), "--out", str(tmp_path / "o"),
                 "--param", "planner.k_rep=1,x"]) == 2
    assert main(["sweep", str(write(tmp_path, GOOD)), "--out", str(tmp_path / "o"),
                 "--param", "planner.no_such_key=1,2"]) == 2
    assert "no_such_key" in capsys.readouterr().err
    assert main(["suite", "run", str(write(tmp_path, GOOD)), "--out", str(tmp_path / "o"),
                 "--only", "nothing*"]) == 2


def test_deep_merge_merges_mappings_and_replaces_the_rest():
    base = {"a": {"b": 1, "c": [1]}, "d": 2}
    assert deep_merge(base, {"a": {"c": [2]}, "e": 3}) == {"a": {"b": 1, "c": [2]}, "d": 2,
                                                          "e": 3}
    assert base == {"a": {"b": 1, "c": [1]}, "d": 2}


@pytest.mark.parametrize("name", ["imazu", "narrow", "random"])
def test_the_shipped_suites_load(name: str):
    suite = load_suite(Path(__file__).resolve().parents[3] / "config" / "suites" /
                       f"{name}.yaml")
    assert suite.runs

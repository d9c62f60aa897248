"""Planner scenario files: the shipped ones load; bad ones name file, key, line and fix."""

from __future__ import annotations

from pathlib import Path

import pytest

from papf_companion.config import ConfigError
from papf_companion.config.scenario import load_planner_scenario

ROOT = Path(__file__).resolve().parents[3]
GOOD = """\
name: t
variant: papf
dt_s: 0.2
start: {x_m: 0, y_m: 0, heading_deg: 0, speed_mps: 2}
goal: {x_m: 100, y_m: 0}
obstacles:
  - name: rock
    circle: {x_m: 50, y_m: 3, radius_m: 5}
planner:
  turn_rate_max_degps: 10
"""


def write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "s.yaml"
    p.write_text(text)
    return p


@pytest.mark.parametrize("path", sorted((ROOT / "config" / "scenarios").glob("*.yaml")))
def test_shipped_scenarios_load(path: Path) -> None:
    s = load_planner_scenario(path)
    assert s.goals and len(s.obstacles) >= 1


def test_good_file_and_degree_conversion(tmp_path: Path) -> None:
    s = load_planner_scenario(write(tmp_path, GOOD))
    assert s.params.turn_rate_max_radps == pytest.approx(0.17453, rel=1e-4)
    assert s.obstacles.names == ("rock",)


@pytest.mark.parametrize(
    ("old", "new", "key", "line", "fix"),
    [
        ("dt_s: 0.2", "dt_s: 0.2\nspeed: 3", "speed", 4, "goals"),
        ("radius_m: 5", "radius_m: -5", "obstacles[0].circle.radius_m", 8, "allowed range"),
        ("radius_m: 5", "radius_m: .nan", "obstacles[0].circle.radius_m", 8, "allowed range"),
        ("radius_m: 5", "radius_m: five", "obstacles[0].circle.radius_m", 8, "number"),
        (
            "turn_rate_max_degps: 10",
            "turn_rate_degps: 10",
            "planner.turn_rate_degps",
            10,
            "turn_rate_max_degps",
        ),
        ("turn_rate_max_degps: 10", "va_theta2_deg: 200", "planner.va_theta2_deg", 10, "[0, 180]"),
        (
            "turn_rate_max_degps: 10",
            "va_theta1_deg: 40",
            "planner.va_theta1_deg",
            10,
            "va_theta2_deg",
        ),
        (
            "turn_rate_max_degps: 10",
            "min_speed_mps: 9",
            "planner.cruise_speed_mps",
            None,
            "reorder",
        ),
        ("turn_rate_max_degps: 10", "predictive: false", "planner.predictive", 10, "variant"),
        ("goal: {x_m: 100, y_m: 0}", "goal: {x_m: 52, y_m: 3}", None, None, None),
    ],
)
def test_bad_values_name_the_key_line_and_fix(tmp_path, old, new, key, line, fix) -> None:
    path = write(tmp_path, GOOD.replace(old, new))
    if key is None:  # a goal inside an obstacle is a planner status, not a file error
        s = load_planner_scenario(path)
        assert s.goals[0].x_m == 52
        return
    with pytest.raises(ConfigError) as err:
        load_planner_scenario(path)
    assert err.value.key == key
    assert err.value.line == line
    assert str(path) in str(err.value) and fix in str(err.value)


def test_yaml_syntax_error_gives_the_line(tmp_path: Path) -> None:
    path = write(tmp_path, GOOD.replace("goal: {x_m: 100, y_m: 0}", "goal: {x_m: 100, y_m: 0"))
    with pytest.raises(ConfigError, match="YAML syntax error") as err:
        load_planner_scenario(path)
    assert err.value.line is not None


def test_self_crossing_polygon_is_rejected(tmp_path: Path) -> None:
    text = GOOD.replace(
        "circle: {x_m: 50, y_m: 3, radius_m: 5}", "polygon: [[0, 0], [10, 10], [10, 0], [0, 10]]"
    )
    with pytest.raises(ConfigError, match="not a valid polygon") as err:
        load_planner_scenario(write(tmp_path, text))
    assert err.value.key == "obstacles[0].polygon"


def test_empty_and_missing_files(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="empty"):
        load_planner_scenario(write(tmp_path, ""))
    with pytest.raises(ConfigError, match="cannot read"):
        load_planner_scenario(tmp_path / "nope.yaml")


def test_goal_and_goals_are_exclusive(tmp_path: Path) -> None:
    text = GOOD + "goals:\n  - {x_m: 1, y_m: 1}\n"
    with pytest.raises(ConfigError, match="exactly one of"):
        load_planner_scenario(write(tmp_path, text))


def test_yaml_1_2_floats_are_numbers(tmp_path: Path) -> None:
    text = GOOD.replace("turn_rate_max_degps: 10", "force_epsilon: 1e-9\n  k_rep: 2e2")
    s = load_planner_scenario(write(tmp_path, text))
    assert s.params.force_epsilon == 1e-9 and s.params.k_rep == 200.0


def test_switches_without_a_variant(tmp_path: Path) -> None:
    text = GOOD.replace("variant: papf\n", "").replace(
        "turn_rate_max_degps: 10", "predictive: false"
    )
    s = load_planner_scenario(write(tmp_path, text))
    assert s.params.variant.value == "al_va"


def test_a_crescent_that_is_a_ring_is_rejected(tmp_path: Path) -> None:
    text = GOOD.replace(
        "circle: {x_m: 50, y_m: 3, radius_m: 5}",
        "crescent: {x_m: 50, y_m: 3, outer_radius_m: 20, inner_radius_m: 5, inner_offset_m: 2}",
    )
    with pytest.raises(ConfigError, match="crescent") as err:
        load_planner_scenario(write(tmp_path, text))
    assert err.value.key == "obstacles[0].crescent"


def test_every_planner_parameter_has_a_yaml_key() -> None:
    from dataclasses import fields

    from papf_companion.config.scenario import PLANNER_KEYS, SWITCH_KEYS
    from papf_companion.planning import PlannerParams

    covered = {target for target, *_ in PLANNER_KEYS.values()} | set(SWITCH_KEYS) | {"dt_s"}
    assert covered == {f.name for f in fields(PlannerParams)}

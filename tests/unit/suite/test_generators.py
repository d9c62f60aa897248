"""Generated scenarios: every target really is on its stated collision course."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from papf_companion.config.errors import ConfigError
from papf_companion.suite.colregs import (
    CROSSING_GIVE_WAY,
    CROSSING_STAND_ON,
    HEAD_ON,
    OVERTAKING,
    ColregsThresholds,
    classify,
)
from papf_companion.suite.generators import place_vessel
from papf_companion.suite.spec import Fields, load_suite

ROOT = Path(__file__).resolve().parents[3]
IMAZU = ROOT / "config" / "suites" / "imazu.yaml"
OWN_SPEED_MPS, TCPA_S, UNDER_WAY_S = 2.0, 150.0, 7.2


def nominal_cpa(own_xy, own_course_deg, own_speed, v):
    """(CPA, TCPA) of a scenario vessel against the own ship's straight nominal track."""
    c, t = math.radians(own_course_deg), math.radians(v["course_deg"])
    rvx = v["speed_mps"] * math.sin(t) - own_speed * math.sin(c)
    rvy = v["speed_mps"] * math.cos(t) - own_speed * math.cos(c)
    rx, ry = v["start_xy_m"][0] - own_xy[0], v["start_xy_m"][1] - own_xy[1]
    tc = -(rx * rvx + ry * rvy) / (rvx * rvx + rvy * rvy)
    return math.hypot(rx + rvx * tc, ry + rvy * tc), tc


@pytest.mark.parametrize(("course", "speed", "cpa", "side"),
                         [(180.0, 2.0, 0.0, 1.0), (270.0, 3.0, 25.0, 1.0),
                          (45.0, 1.0, 40.0, -1.0), (0.0, 1.0, 10.0, 1.0)])
def test_place_vessel_puts_the_cpa_where_asked(course, speed, cpa, side):
    xy = place_vessel((10.0, -5.0), 30.0, 2.0, course, speed, 120.0, cpa, side)
    d, t = nominal_cpa((10.0, -5.0), 30.0, 2.0,
                       {"course_deg": course, "speed_mps": speed, "start_xy_m": xy})
    assert d == pytest.approx(cpa, abs=1e-6)
    assert t == pytest.approx(120.0, abs=1e-6)


def test_place_vessel_refuses_a_vessel_moving_with_us():
    with pytest.raises(ValueError, match="no closest approach"):
        place_vessel((0.0, 0.0), 0.0, 2.0, 0.0, 2.0, 100.0, 0.0)


def test_imazu_has_22_cases_of_one_two_and_three_targets_all_on_collision_courses():
    suite = load_suite(IMAZU)
    assert [r.name for r in suite.runs] == [f"imazu-{i:02d}" for i in range(1, 23)]
    counts = [len(r.scenario["traffic"]) for r in suite.runs]
    assert counts == [1] * 4 + [2] * 8 + [3] * 10
    for run in suite.runs:
        goal = run.scenario["task"]["goals"][0]
        assert (goal["x_m"], goal["y_m"]) == pytest.approx((0.0, 600.0))
        for v in run.scenario["traffic"]:
            d, t = nominal_cpa((0.0, 0.0), 0.0, OWN_SPEED_MPS, v)
            assert d == pytest.approx(0.0, abs=1e-3), (run.name, v["name"])
            assert t == pytest.approx(TCPA_S, abs=1e-2), (run.name, v["name"])
            assert v["start_time_s"] == UNDER_WAY_S
        assert run.scenario["truth"]["near_miss_m"] == suite.scoring.near_miss_m


def _situations(run):
    own = {"x_m": 0.0, "y_m": 0.0, "heading_deg": 0.0, "speed_mps": OWN_SPEED_MPS}
    return [classify(own, {"x_m": v["start_xy_m"][0], "y_m": v["start_xy_m"][1],
                           "heading_deg": v["course_deg"], "speed_mps": v["speed_mps"]},
                     ColregsThresholds()) for v in run.scenario["traffic"]]


def test_imazu_single_ship_cases_are_the_four_basic_situations():
    runs = load_suite(IMAZU).runs
    assert [_situations(r) for r in runs[:4]] == [
        [HEAD_ON], [CROSSING_GIVE_WAY], [OVERTAKING], [CROSSING_STAND_ON]]


def test_imazu_labels_agree_with_the_classifier():
    """Each case's `situation` text names the give-way / stand-on mix the classifier finds."""
    for run in load_suite(IMAZU).runs:
        found = _situations(run)
        text = run.situation
        assert ("head-on" in text) == (HEAD_ON in found), run.name
        assert ("overtaking" in text) == (OVERTAKING in found), run.name
        assert ("from starboard" in text) == (CROSSING_GIVE_WAY in found), run.name
        assert ("from port" in text) == (CROSSING_STAND_ON in found), run.name


RANDOM = {
    "name": "r", "max_sim_s": 600,
    "defaults": {"home": {"lat_deg": 50.78, "lon_deg": -1.2}},
    "generators": [{"random_traffic": {
        "runs": 6, "seed": 3, "own": {"under_way_s": 7.2}, "goal_range_m": 700,
        "vessels": {"count": [2, 3], "cpa_m": [0, 30], "tcpa_s": [80, 200]},
        "islands": {"count": [1, 2], "radius_m": [15, 30], "clear_of_ends_m": 80}}}],
}


def _write(tmp_path: Path, data: dict) -> Path:
    import yaml

    p = tmp_path / "suite.yaml"
    p.write_text(yaml.safe_dump(data))
    return p


def test_random_fields_are_seeded_and_keep_their_ranges(tmp_path: Path):
    a = load_suite(_write(tmp_path, RANDOM)).runs
    b = load_suite(_write(tmp_path, RANDOM)).runs
    assert [r.scenario for r in a] == [r.scenario for r in b]
    other = dict(RANDOM, generators=[{"random_traffic": {
        **RANDOM["generators"][0]["random_traffic"], "seed": 4}}])
    assert [r.scenario for r in load_suite(_write(tmp_path, other)).runs] != \
        [r.scenario for r in a]
    for run in a:
        assert 2 <= len(run.scenario["traffic"]) <= 3
        assert 1 <= len(run.scenario["obstacles"]) <= 2
        for v in run.scenario["traffic"]:
            d, t = nominal_cpa((0.0, 0.0), 0.0, 2.0, v)
            assert 0.0 <= d <= 30.0 + 1e-6 and 80.0 - 1e-6 <= t <= 200.0 + 1e-6
        for o in run.scenario["obstacles"]:
            c = o["circle"]
            for x, y in ((0.0, 0.0), (0.0, 700.0)):
                assert math.hypot(c["x_m"] - x, c["y_m"] - y) > c["radius_m"] + 80.0 - 1e-6


def test_generator_errors_name_the_field(tmp_path: Path):
    bad = dict(RANDOM, generators=[{"random_traffic": {"runs": 2, "vessels": {"cpa_m": [9, 1]}}}])
    with pytest.raises(ConfigError, match=r"generators\[0\]\.random_traffic\.vessels\.cpa_m"):
        load_suite(_write(tmp_path, bad))
    bad = dict(RANDOM, generators=[{"storm": {}}])
    with pytest.raises(ConfigError, match="unknown generator"):
        load_suite(_write(tmp_path, bad))
    f = Fields("x.yaml")
    with pytest.raises(ConfigError, match="course_deg"):
        from papf_companion.suite.generators import encounters

        encounters(f, {"cases": [{"name": "a", "targets": [{"speed_mps": 1}]}]}, "g")

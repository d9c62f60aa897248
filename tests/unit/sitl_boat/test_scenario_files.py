"""Scenario loading: the example files, and an error that names the key for every mistake."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
import yaml

from sitl_boat.scenario import ScenarioError, default_scenario, load_scenario
from sitl_boat.sim import SimOptions, Simulation

ROOT = Path(__file__).resolve().parents[3]
EXAMPLES = sorted((ROOT / "config" / "sim").glob("*.yaml"))
EVERY_SCENARIO = EXAMPLES + sorted((ROOT / "tests" / "sitl").glob("**/*.yaml"))

MINIMAL = {"home": {"lat_deg": 50.78, "lon_deg": -1.2}}


def write(tmp_path: Path, data: object) -> Path:
    path = tmp_path / "scenario.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def with_(**sections: object) -> dict:
    data = dict(MINIMAL)
    data.update(sections)
    return data


def test_there_are_example_files() -> None:
    names = {p.name for p in EXAMPLES}
    assert {"open_water.yaml", "islands_traffic.yaml", "narrow_channel.yaml"} <= names


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.name)
def test_example_files_load(path: Path) -> None:
    sc = load_scenario(path)
    assert sc.source == str(path)
    assert -90.0 <= sc.home.lat_deg <= 90.0


@pytest.mark.parametrize("path", EVERY_SCENARIO, ids=lambda p: p.relative_to(ROOT).as_posix())
def test_every_scenario_sets_only_parameters_the_simulator_has(path: Path) -> None:
    """The autopilot checks `params:` at start-up (a Rover has no GUID_TIMEOUT, say)."""
    sim = Simulation(load_scenario(path), SimOptions(listens=[], speedup=None))
    for name, value in load_scenario(path).params.items():
        assert sim.autopilot.params.get(name) == pytest.approx(value, rel=1e-6), name


def test_islands_traffic_has_a_concave_island_and_two_vessels() -> None:
    sc = load_scenario(next(p for p in EXAMPLES if p.name == "islands_traffic.yaml"))
    assert len(sc.obstacles) == 2
    concave = [o for o in sc.obstacles if o.polygon.convex_hull.area > 1.2 * o.polygon.area]
    assert len(concave) == 1
    assert len(sc.traffic) == 2
    head_on, crosser = sc.traffic
    assert head_on.route_xy_m is not None
    assert crosser.course_rad == pytest.approx(math.radians(270.0))
    assert crosser.start_xy_m[0] > 0.0  # starts to starboard (east) of a northbound own ship


def test_lat_lon_variants_convert_to_local_metres(tmp_path: Path) -> None:
    sc = load_scenario(write(tmp_path, with_(
        start={"lat_deg": 50.78, "lon_deg": -1.2},
        obstacles=[{"name": "c", "circle_ll": {"lat_deg": 50.781, "lon_deg": -1.2,
                                               "radius_m": 10.0}}],
        traffic=[{"mmsi": 1, "name": "A", "length_m": 5, "beam_m": 2, "speed_mps": 1,
                  "start_ll": [50.7791, -1.2], "course_deg": 0}],
    )))
    assert sc.start.x_m == pytest.approx(0.0, abs=1e-6)
    centre = sc.obstacles[0].polygon.centroid
    assert centre.y == pytest.approx(111.2, abs=0.5)
    assert sc.traffic[0].start_xy_m[1] == pytest.approx(-100.1, abs=0.5)


def test_params_and_overrides_pass_through(tmp_path: Path) -> None:
    sc = load_scenario(write(tmp_path, with_(
        params={"WP_SPEED": 2.5, "WP_RADIUS": 3},
        boat={"top_speed_mps": 4.0, "max_turn_rate_degps": 40.0},
        environment={"seed": 42, "wind": {"speed_mps": 5, "from_deg": 90}},
        truth={"near_miss_m": 8.0},
    )))
    assert dict(sc.params) == {"WP_SPEED": 2.5, "WP_RADIUS": 3.0}
    assert sc.boat.top_speed_mps == 4.0
    assert sc.boat.max_turn_rate_radps == pytest.approx(math.radians(40.0))
    assert sc.seed == 42
    assert sc.truth.near_miss_m == 8.0


def test_default_scenario() -> None:
    sc = default_scenario()
    assert sc.obstacles == () and sc.traffic == ()
    assert sc.boat.top_speed_mps == pytest.approx(3.0)


@pytest.mark.parametrize(("data", "key", "words"), [
    (with_(traffic=[{"mmsi": 1, "name": "A", "length_m": 5, "beam_m": 2, "speed_mps": 1,
                     "start_xy_m": [0, 0], "course_deg": 0},
                    {"mmsi": 2, "name": "B", "length_m": 5, "beam_m": 2, "speed_mps": -3,
                     "start_xy_m": [0, 0], "course_deg": 0}]),
     "traffic[1].speed_mps", ["-3", "0.0 <= speed_mps <= 30.0", "m/s", "Fix:"]),
    (with_(boat={"top_sped_mps": 3}), "boat.top_sped_mps", ["unknown key", "top_speed_mps"]),
    (with_(wind=3), "wind", ["unknown key", "environment"]),
    (with_(environment={"current_east_mps": "fast"}), "environment.current_east_mps",
     ["expected a number", "'fast'"]),
    (with_(environment={"current_east_mps": float("nan")}), "environment.current_east_mps",
     ["nan", "finite"]),
    (with_(obstacles=[{"name": "x", "polygon": [[0, 0], [1, 1]]}]), "obstacles[0].polygon",
     ["at least 3 points"]),
    (with_(obstacles=[{"name": "x", "polygon": [[0, 0], [1, 1], [1, 0], [0, 1]]}]),
     "obstacles[0].polygon", ["not a valid polygon", "Self-intersection"]),
    (with_(obstacles=[{"name": "x", "circle": {"x_m": 0, "y_m": 0, "radius_m": 0}}]),
     "obstacles[0].circle.radius_m", ["out of range"]),
    (with_(obstacles=[{"name": "x"}]), "obstacles[0]", ["exactly one of circle, polygon"]),
    (with_(traffic=[{"mmsi": 1, "name": "A", "length_m": 5, "beam_m": 2, "speed_mps": 1,
                     "route": [[0, 0], [0, 10]], "course_deg": 10}]),
     "traffic[0].course_deg", ["waypoints"]),
    (with_(traffic=[{"mmsi": 1, "name": "A", "length_m": 5, "beam_m": 2, "speed_mps": 1,
                     "route": [[0, 0], [0, 10]], "loop": "yes"}]),
     "traffic[0].loop", ["true or false"]),
    (with_(traffic=[{"name": "A", "length_m": 5, "beam_m": 2, "speed_mps": 1,
                     "route": [[0, 0], [0, 10]]}]),
     "traffic[0].mmsi", ["required key is missing"]),
    (with_(params={"wp_speed": 2}), "params.wp_speed", ["not a parameter name"]),
    (with_(truth={"near_miss_m": -1}), "truth.near_miss_m", ["out of range"]),
    ({"start": {"x_m": 0}}, "home", ["required section is missing"]),
    (with_(home={"lat_deg": 95.0, "lon_deg": 0.0}), "home.lat_deg", ["95.0", "out of range"]),
])
def test_validation_errors_name_the_file_and_key(tmp_path: Path, data: dict, key: str,
                                                 words: list[str]) -> None:
    path = write(tmp_path, data)
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    msg = str(info.value)
    assert msg.startswith(str(path))
    assert f" {key}:" in msg
    for word in words:
        assert word in msg


def test_error_gives_the_line(tmp_path: Path) -> None:
    path = tmp_path / "s.yaml"
    path.write_text("home:\n  lat_deg: 50.0\n  lon_deg: 1.0\nboat:\n  length_m: -2\n")
    with pytest.raises(ScenarioError, match=r"s\.yaml:5: boat\.length_m"):
        load_scenario(path)


def test_yaml_syntax_error_becomes_a_scenario_error_with_the_line(tmp_path: Path) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text("home:\n  lat_deg: 50.0\n  lon_deg: [1.0\nstart: {}\n")
    with pytest.raises(ScenarioError, match=r"bad\.yaml:\d+:\d+: YAML syntax error"):
        load_scenario(path)


def test_duplicate_key_is_an_error(tmp_path: Path) -> None:
    path = tmp_path / "dup.yaml"
    path.write_text("home:\n  lat_deg: 50.0\n  lat_deg: 51.0\n  lon_deg: 1.0\n")
    with pytest.raises(ScenarioError, match=r"dup\.yaml:3: home\.lat_deg: duplicate key"):
        load_scenario(path)


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError, match="cannot read"):
        load_scenario(tmp_path / "nope.yaml")


def test_an_error_without_a_line_number_still_names_the_key() -> None:
    """Data built in code has no line numbers; the error must still come back (not hang)."""
    from sitl_boat.scenario import scenario_from_dict

    home = {"lat_deg": 50.0, "lon_deg": -1.0, "alt_m": 0.0, "heading_deg": 0.0}
    with pytest.raises(ScenarioError, match=r"traffic\[0\]\.bogus"):
        scenario_from_dict({"home": home, "traffic": [{"mmsi": 1, "bogus": 2}]}, "x.yaml")

"""Charts: the simulator's scenario files load with the outlines the simulator itself builds,
and broken files fail naming the key path, the line and the fix."""

from __future__ import annotations

import math
from pathlib import Path

import pymap3d
import pytest
import yaml

from papf_companion.chart import load_chart, parse_obstacles
from papf_companion.config.errors import ConfigError
from papf_companion.config.yamlio import load_yaml
from papf_companion.geodesy import LocalFrame
from sitl_boat.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[3]
SIM_FILES = sorted((ROOT / "config" / "sim").glob("*.yaml"))


def shoelace(points: list[tuple[float, float]]) -> tuple[float, tuple[float, float]]:
    """Area and centroid of a simple polygon, by the shoelace formula."""
    a = cx = cy = 0.0
    for (x0, y0), (x1, y1) in zip(points, points[1:] + points[:1], strict=True):
        cross = x0 * y1 - x1 * y0
        a += cross
        cx += (x0 + x1) * cross
        cy += (y0 + y1) * cross
    a /= 2.0
    return abs(a), (cx / (6 * a), cy / (6 * a))


def expected_outline(item: dict, home: dict) -> tuple[float, tuple[float, float]]:
    """Area and centroid computed straight from the YAML (pymap3d for lat/lon)."""
    def local(lat: float, lon: float) -> tuple[float, float]:
        e, n, _ = pymap3d.geodetic2enu(lat, lon, 0.0, home["lat_deg"], home["lon_deg"], 0.0)
        return float(e), float(n)

    if "circle" in item or "circle_ll" in item:
        c = item.get("circle") or item["circle_ll"]
        centre = (c["x_m"], c["y_m"]) if "circle" in item else local(c["lat_deg"], c["lon_deg"])
        n = 64  # circles become inscribed 64-gons
        return 0.5 * n * c["radius_m"] ** 2 * math.sin(2 * math.pi / n), centre
    if "polygon" in item:
        return shoelace([tuple(p) for p in item["polygon"]])
    return shoelace([local(*p) for p in item["polygon_ll"]])


def test_the_sim_files_are_found() -> None:
    assert SIM_FILES, "config/sim/*.yaml not found"


@pytest.mark.parametrize("path", SIM_FILES, ids=lambda p: p.stem)
def test_sim_files_load_as_charts(path: Path) -> None:
    chart = load_chart(path)
    raw = yaml.safe_load(path.read_text())
    items = raw.get("obstacles") or []
    assert chart.names == tuple(i["name"] for i in items)
    assert (chart.origin_lat_deg, chart.origin_lon_deg) == (
        raw["home"]["lat_deg"], raw["home"]["lon_deg"])
    for item, poly in zip(items, chart.polygons, strict=True):
        area, (cx, cy) = expected_outline(item, raw["home"])
        assert poly.is_valid
        assert poly.area == pytest.approx(area, rel=1e-6)
        assert (poly.centroid.x, poly.centroid.y) == pytest.approx((cx, cy), abs=1e-3)
    # The simulator builds the same outlines from the same file.
    sim = load_scenario(path)
    assert tuple(o.name for o in sim.obstacles) == chart.names
    for obstacle, poly in zip(sim.obstacles, chart.polygons, strict=True):
        assert obstacle.polygon.symmetric_difference(poly).area < 1e-3 * poly.area


def test_frame_and_margin(tmp_path: Path) -> None:
    path = tmp_path / "c.yaml"
    path.write_text(
        "origin: {lat_deg: 54.35, lon_deg: 10.17}\n"
        "obstacles:\n"
        "  - name: pier\n"
        "    polygon: [[0, 0], [40, 0], [40, 10], [0, 10]]\n"
    )
    chart = load_chart(path)
    assert chart.frame() == LocalFrame(54.35, 10.17)
    bare = chart.obstacle_set()
    assert bare.polygons[0].area == pytest.approx(400.0)
    grown = chart.obstacle_set(margin_m=2.0)
    # A rectangle grown by m with round corners: (w + 2m)(h + 2m) - (4 - pi) m^2.
    expected = 44.0 * 14.0 - (4.0 - math.pi) * 4.0
    assert grown.polygons[0].area == pytest.approx(expected, rel=5e-3)
    assert grown.names == ("pier",)
    assert grown.distances(20.0, -3.0)[0] == pytest.approx(1.0, abs=0.02)
    with pytest.raises(ValueError, match="margin_m"):
        chart.obstacle_set(margin_m=-1.0)


def test_origin_and_empty_obstacles(tmp_path: Path) -> None:
    path = tmp_path / "c.yaml"
    path.write_text("origin: {lat_deg: 1.0, lon_deg: 2.0}\ntraffic: [whatever]\n")
    chart = load_chart(path)
    assert chart.names == () and len(chart.obstacle_set()) == 0


GOOD = """\
home: {lat_deg: 50.78, lon_deg: -1.2, alt_m: 0.0, heading_deg: 90.0}
obstacles:
  - name: rock
    circle: {x_m: 10.0, y_m: 20.0, radius_m: 5.0}
  - name: pier
    polygon: [[0, 0], [40, 0], [40, 10], [0, 10]]
  - name: buoy
    circle_ll: {lat_deg: 50.781, lon_deg: -1.2, radius_m: 2.0}
  - name: wall
    polygon_ll:
      - [50.7812, -1.1985]
      - [50.7812, -1.1960]
      - [50.7809, -1.1960]
traffic: []
environment: {seed: 3}
"""


def test_good_file(tmp_path: Path) -> None:
    path = tmp_path / "c.yaml"
    path.write_text(GOOD)
    chart = load_chart(path)
    assert chart.names == ("rock", "pier", "buoy", "wall")
    buoy = chart.polygons[2].centroid
    assert buoy.x == pytest.approx(0.0, abs=1e-6)
    assert buoy.y == pytest.approx(111.25, abs=0.1)  # 0.001 deg of latitude at 50.78 N


@pytest.mark.parametrize(
    ("old", "new", "key", "line", "words"),
    [
        ("  - name: pier\n    polygon:", "  - polygon:", "obstacles[1]", 5, "has no name"),
        ("  - name: pier\n", "  - label: pier\n", "obstacles[1].label", 5, "unknown key"),
        ("name: pier", "name: rock", "obstacles[1].name", 5, "duplicate"),
        ("    circle: {x_m: 10.0, y_m: 20.0, radius_m: 5.0}\n", "", "obstacles[0]", 3,
         "exactly one shape"),
        ("  - name: rock\n", "  - name: rock\n    polygon: [[0, 0], [1, 0], [0, 1]]\n",
         "obstacles[0]", 3, "circle and polygon"),
        ("radius_m: 5.0", "radius_m: 0.0", "obstacles[0].circle.radius_m", 4, "allowed range"),
        ("radius_m: 5.0", "radius_m: -3", "obstacles[0].circle.radius_m", 4, "allowed range"),
        ("radius_m: 5.0", "radius_m: .nan", "obstacles[0].circle.radius_m", 4, "out of range"),
        (", radius_m: 5.0", "", "obstacles[0].circle.radius_m", 4, "required"),
        ("radius_m: 5.0", "radius: 5.0", "obstacles[0].circle.radius", 4, "unknown key"),
        ("[[0, 0], [40, 0], [40, 10], [0, 10]]", "[[0, 0], [40, 0]]",
         "obstacles[1].polygon", 6, "at least 3 points"),
        ("[[0, 0], [40, 0], [40, 10], [0, 10]]", "[[0, 0], [40, 10], [40, 0], [0, 10]]",
         "obstacles[1].polygon", 6, "Self-intersection"),
        ("[[0, 0], [40, 0], [40, 10], [0, 10]]", "[[0, 0], [40, .nan], [40, 10]]",
         "obstacles[1].polygon[1]", 6, "finite"),
        ("[[0, 0], [40, 0], [40, 10], [0, 10]]", "[[0, 0], [40], [40, 10]]",
         "obstacles[1].polygon[1]", 6, "[x_m, y_m]"),
        ("lat_deg: 50.781", "lat_deg: 95.0", "obstacles[2].circle_ll.lat_deg", 8, "[-90, 90]"),
        ("[50.7812, -1.1960]", "[50.7812, -181.0]", "obstacles[3].polygon_ll[1]", 12,
         "lon_deg"),
        ("home: {lat_deg: 50.78, lon_deg: -1.2, alt_m: 0.0, heading_deg: 90.0}\n", "",
         "", 1, "no origin"),
        ("traffic: []", "origin: {lat_deg: 1, lon_deg: 2}", "origin", 14, "contradicts"),
        ("lon_deg: -1.2, alt_m", "lon_deg: 200, alt_m", "home.lon_deg", 1, "allowed range"),
    ],
)
def test_broken_files_name_key_and_line(
    tmp_path: Path, old: str, new: str, key: str, line: int, words: str
) -> None:
    assert old in GOOD
    path = tmp_path / "bad.yaml"
    path.write_text(GOOD.replace(old, new, 1))
    with pytest.raises(ConfigError) as info:
        load_chart(path)
    err = info.value
    assert (err.key, err.line) == (key, line), str(err)
    assert words in str(err)
    assert str(path) in str(err)


def test_yaml_syntax_error_has_a_line(tmp_path: Path) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text(GOOD.replace("  - name: pier\n", "  - name: [pier\n"))
    with pytest.raises(ConfigError) as info:
        load_chart(path)
    assert info.value.line is not None and "syntax" in str(info.value)


def test_parse_obstacles_under_another_key(tmp_path: Path) -> None:
    path = tmp_path / "service.yaml"
    path.write_text(
        "chart:\n"
        "  obstacles:\n"
        "    - {name: a, circle: {x_m: 0, y_m: 0, radius_m: 1}}\n"
        "    - {name: b, circle: {x_m: 5, y_m: 0, radius_m: 1}}\n"
        "    - name: c\n"
        "      circle: {x_m: 9, y_m: 0, radius_m: -2}\n"
    )
    data, lines = load_yaml(path)
    frame = LocalFrame(50.0, 0.0)
    with pytest.raises(ConfigError) as info:
        parse_obstacles(data["chart"]["obstacles"], "chart.obstacles", str(path), lines, frame)
    assert info.value.key == "chart.obstacles[2].circle.radius_m"
    assert info.value.line == 6
    ok = parse_obstacles(data["chart"]["obstacles"][:2], "chart.obstacles", str(path), lines,
                         frame)
    assert [n for n, _ in ok] == ["a", "b"]
    with pytest.raises(ConfigError, match="must be a list"):
        parse_obstacles({"name": "a"}, "chart.obstacles", str(path), lines, frame)

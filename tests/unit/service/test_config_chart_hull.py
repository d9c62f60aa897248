"""The service config's GeoJSON chart keys and the own hull: read, checked, and refused with
the key and the fix."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from papf_companion.config.errors import ConfigError
from papf_companion.geodesy import LocalFrame
from papf_companion.hull import Hull
from papf_companion.service.config import load_service_config

ORIGIN = (50.78, -1.2)
FRAME = LocalFrame(*ORIGIN)


def lonlat(x_m: float, y_m: float) -> list[float]:
    lat, lon = FRAME.to_geodetic(x_m, y_m)
    return [lon, lat]


def chart_file(tmp_path: Path) -> Path:
    ring = [lonlat(x, y) for x, y in ((90, 90), (110, 90), (110, 110), (90, 110), (90, 90))]
    data = {"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": {"name": "rock"},
         "geometry": {"type": "Polygon", "coordinates": [ring]}},
        {"type": "Feature", "properties": {"name": "buoy"},
         "geometry": {"type": "Point", "coordinates": lonlat(-100.0, 100.0)}},
        {"type": "Feature", "properties": {"name": "far wreck"},
         "geometry": {"type": "Point", "coordinates": lonlat(3000.0, 0.0)}},
    ]}
    path = tmp_path / "charts" / "harbour.geojson"
    path.parent.mkdir()
    path.write_text(json.dumps(data))
    return path


def config(tmp_path: Path, chart: str, extra: str = "", origin: bool = True) -> Path:
    chart_file(tmp_path)
    text = (f"origin: {{lat_deg: {ORIGIN[0]}, lon_deg: {ORIGIN[1]}}}\n" if origin else "")
    text += f"chart:\n  file: charts/harbour.geojson\n{chart}{extra}"
    text += "goals:\n  waypoints:\n    - {x_m: 0.0, y_m: 300.0}\n"
    path = tmp_path / "service.yaml"
    path.write_text(text)
    return path


def test_a_geojson_chart_loads_with_its_options(tmp_path: Path) -> None:
    lat_s, lon_w = FRAME.to_geodetic(-500.0, -500.0)
    lat_n, lon_e = FRAME.to_geodetic(500.0, 500.0)
    cfg = load_service_config(config(tmp_path, (
        "  margin_m: 3.0\n  point_radius_m: 5.0\n  simplify_tolerance_m: 1.0\n"
        "  query_range_m: 300\n"
        f"  area: {{south_deg: {lat_s}, west_deg: {lon_w}, north_deg: {lat_n}, "
        f"east_deg: {lon_e}}}\n")))
    assert cfg.chart.names == ("rock", "buoy")  # the far wreck is outside the area
    assert cfg.chart.polygons[1].area == pytest.approx(3.14159 * 25.0, rel=0.02)
    assert cfg.chart.point_radius_m == 5.0 and cfg.chart.simplify_tolerance_m == 1.0
    assert cfg.chart.query_range_m == 300.0 and cfg.chart.area is not None
    assert cfg.origin == ORIGIN
    assert cfg.hull == Hull()  # no `hull:` section: the default hull


def test_defaults_without_options(tmp_path: Path) -> None:
    cfg = load_service_config(config(tmp_path, ""))
    assert cfg.chart.names == ("rock", "buoy", "far wreck")
    assert cfg.chart.query_range_m is None and cfg.chart.area is None
    assert cfg.chart.simplify_tolerance_m == 0.5 and cfg.chart.warnings == ()


def test_a_geojson_chart_needs_the_origin(tmp_path: Path) -> None:
    with pytest.raises(ConfigError) as info:
        load_service_config(config(tmp_path, "", origin=False))
    assert info.value.key == "chart.file" and "origin" in info.value.fix


@pytest.mark.parametrize(("chart", "key", "words"), [
    ("  margin_m: 1.0\n  simplify_tolerance_m: 2.0\n", "chart.simplify_tolerance_m",
     "exceeds margin_m"),
    ("  line_width_m: 0\n", "chart.line_width_m", "out of range"),
    ("  query_range_m: -5\n", "chart.query_range_m", "out of range"),
    ("  area: {south_deg: 51, west_deg: -1.3, north_deg: 50, east_deg: -1.1}\n", "chart.area",
     "south_deg"),
    ("  area: {south_deg: 50, west_deg: -1.3, north_deg: 51}\n", "chart.area.east_deg",
     "required"),
])
def test_bad_chart_keys_name_the_key(tmp_path: Path, chart: str, key: str, words: str) -> None:
    with pytest.raises(ConfigError) as info:
        load_service_config(config(tmp_path, chart))
    assert info.value.key == key
    assert words in str(info.value)


def test_the_hull_section(tmp_path: Path) -> None:
    cfg = load_service_config(config(tmp_path, "", (
        "hull: {length_m: 4.5, beam_m: 1.8, antenna_forward_m: -1.5, "
        "antenna_starboard_m: 0.3}\n")))
    assert cfg.hull == Hull(4.5, 1.8, -1.5, 0.3)


@pytest.mark.parametrize(("hull", "key", "words"), [
    ("{length_m: 2.0, beam_m: 3.0}", "hull.beam_m", "wider than length_m"),
    ("{length_m: 2.0, antenna_forward_m: 1.2}", "hull.antenna_forward_m", "out of range"),
    ("{beam_m: 1.0, antenna_starboard_m: -0.7}", "hull.antenna_starboard_m", "out of range"),
    ("{length_m: 100}", "hull.length_m", "out of range"),
    ("{lenght_m: 2}", "hull.lenght_m", "unknown"),
])
def test_bad_hull_keys_name_the_key(tmp_path: Path, hull: str, key: str, words: str) -> None:
    with pytest.raises(ConfigError) as info:
        load_service_config(config(tmp_path, "", f"hull: {hull}\n"))
    assert info.value.key == key
    assert words in str(info.value)


def test_check_config_prints_the_chart_repairs(tmp_path: Path,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    from papf_companion.cli import main

    bowtie = [lonlat(0, 500), lonlat(20, 520), lonlat(20, 500), lonlat(0, 520), lonlat(0, 500)]
    path = config(tmp_path, "")
    data = json.loads((tmp_path / "charts" / "harbour.geojson").read_text())
    data["features"].append({"type": "Feature", "properties": {"name": "bow tie"},
                             "geometry": {"type": "Polygon", "coordinates": [bowtie]}})
    (tmp_path / "charts" / "harbour.geojson").write_text(json.dumps(data))
    assert main(["check-config", str(path)]) == 0
    err = capsys.readouterr().err
    assert "chart warning: features[3] ('bow tie')" in err and "make_valid" in err


def test_the_example_config_and_scenario_share_their_chart() -> None:
    from papf_companion.chart import load_chart
    from sitl_boat.scenario import load_scenario

    root = Path(__file__).resolve().parents[3] / "config" / "examples" / "portsmouth"
    cfg = load_service_config(root / "service.yaml")
    sim = load_scenario(root / "sim.yaml")
    chart = load_chart(root / "sim.yaml")
    assert cfg.chart.names == tuple(o.name for o in sim.obstacles) == chart.names
    assert len(cfg.chart.names) == 7 and cfg.chart.warnings == ()
    for mine, truth in zip(chart.polygons, sim.obstacles, strict=True):
        # the planner's simplified outline stays within its tolerance of the simulator's
        assert mine.hausdorff_distance(truth.polygon) <= cfg.chart.simplify_tolerance_m + 0.05
    assert cfg.hull == Hull(2.0, 1.0, -0.6, 0.0)

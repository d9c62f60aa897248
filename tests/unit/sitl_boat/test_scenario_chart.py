"""sitl-boat's `chart:` section: the GeoJSON chart's features become the world's obstacles
(drawn outlines exactly, lines and points buffered), and bad charts name the key and the fix."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from sitl_boat.scenario import ScenarioError, load_scenario

HOME = (50.78, -1.2)


def write(tmp_path: Path, features: list, chart: str = "{file: chart.geojson}",
          extra: str = "") -> Path:
    (tmp_path / "chart.geojson").write_text(json.dumps({"type": "FeatureCollection",
                                                         "features": features}))
    path = tmp_path / "sim.yaml"
    path.write_text(f"home: {{lat_deg: {HOME[0]}, lon_deg: {HOME[1]}}}\nchart: {chart}\n{extra}")
    return path


def point(lon: float, lat: float, **props) -> dict:
    return {"type": "Feature", "properties": props,
            "geometry": {"type": "Point", "coordinates": [lon, lat]}}


def test_features_become_obstacles(tmp_path: Path) -> None:
    line = {"type": "Feature", "properties": {"name": "mole", "width_m": 8},
            "geometry": {"type": "LineString", "coordinates": [[-1.2, 50.781], [-1.199, 50.781]]}}
    path = write(tmp_path, [point(-1.2, 50.7805, name="buoy"), line, point(-1.2, 50.779)],
                 "{file: chart.geojson, point_radius_m: 3}")
    scen = load_scenario(path)
    assert [o.name for o in scen.obstacles] == ["buoy", "mole", "feature 2"]
    buoy, mole, _ = scen.obstacles
    assert buoy.polygon.area == pytest.approx(math.pi * 9.0, rel=0.02)
    assert buoy.polygon.centroid.y == pytest.approx(0.0005 * 111_200, rel=0.01)
    assert mole.polygon.bounds[3] - mole.polygon.bounds[1] == pytest.approx(8.0, abs=0.05)


@pytest.mark.parametrize(("chart", "features", "extra", "words"), [
    ("{file: nowhere.geojson}", [], "", "no such file"),
    ("{file: chart.geojson, widht_m: 3}", [], "", "widht_m"),
    ("{file: chart.geojson}", [point(-1.2, 50.78, radius_m=-1)], "", "radius_m"),
    ("{file: chart.geojson}", [{"type": "Feature", "geometry": {"type": "Polygon",
                                                                 "coordinates": [[1]]}}],
     "", "features[0].geometry"),
    ("{file: chart.geojson}", [point(-1.2, 50.78, name="rock")],
     "obstacles:\n  - {name: rock, circle: {x_m: 50, y_m: 0, radius_m: 3}}\n", "both"),
])
def test_bad_charts_name_the_key(tmp_path: Path, chart: str, features: list, extra: str,
                                 words: str) -> None:
    with pytest.raises(ScenarioError) as info:
        load_scenario(write(tmp_path, features, chart, extra))
    assert words in str(info.value) and "Fix:" in str(info.value)

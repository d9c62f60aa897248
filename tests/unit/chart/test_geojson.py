"""GeoJSON charts: each geometry kind becomes the right obstacle in local metres, large charts
are clipped and simplified within the stated tolerance, broken outlines are repaired with a
warning naming the feature, and unusable files fail naming the field and the fix."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import shapely
from shapely.geometry import Point, Polygon

from papf_companion.chart import Area, GeoJsonOptions, load_chart
from papf_companion.config.errors import ConfigError
from papf_companion.geodesy import LocalFrame

ORIGIN = (54.35, 10.17)
FRAME = LocalFrame(*ORIGIN)


def lonlat(x_m: float, y_m: float) -> list[float]:
    lat, lon = FRAME.to_geodetic(x_m, y_m)
    return [lon, lat]


def feature(geometry: dict[str, Any] | None, **props: Any) -> dict[str, Any]:
    return {"type": "Feature", "properties": props, "geometry": geometry}


def write(tmp_path: Path, features: list[dict[str, Any]], name: str = "chart.geojson",
          **top: Any) -> Path:
    path = tmp_path / name
    path.write_text(json.dumps({"type": "FeatureCollection", "features": features, **top}))
    return path


def square(cx: float, cy: float, half: float) -> dict[str, Any]:
    ring = [lonlat(cx + dx, cy + dy) for dx, dy in
            ((-half, -half), (half, -half), (half, half), (-half, half), (-half, -half))]
    return {"type": "Polygon", "coordinates": [ring]}


def test_each_geometry_kind_becomes_its_obstacle(tmp_path: Path) -> None:
    path = write(tmp_path, [
        feature(square(100.0, 50.0, 10.0), name="island"),
        feature({"type": "LineString", "coordinates": [lonlat(-50, 0), lonlat(-50, 40)]},
                name="pier", width_m=6.0),
        feature({"type": "Point", "coordinates": lonlat(0.0, -80.0)}, name="buoy"),
        feature({"type": "MultiPolygon", "coordinates": [square(200, 0, 5)["coordinates"],
                                                         square(250, 0, 5)["coordinates"]]},
                name="rocks"),
        feature(None, name="unlocated note"),
    ])
    chart = load_chart(path, origin=ORIGIN, options=GeoJsonOptions(point_radius_m=3.0,
                                                                   simplify_tolerance_m=0.0))
    assert chart.names == ("island", "pier", "buoy", "rocks[0]", "rocks[1]")
    island, pier, buoy = chart.polygons[:3]
    # the square drawn in lon/lat comes back in local metres about the origin
    assert island.area == pytest.approx(400.0, rel=1e-6)
    assert island.centroid.x == pytest.approx(100.0, abs=1e-3)
    assert island.centroid.y == pytest.approx(50.0, abs=1e-3)
    # a 40 m line buffered to 6 m wide: 6 x 40 plus two round caps of radius 3
    assert pier.area == pytest.approx(240.0 + math.pi * 9.0, rel=0.02)
    assert pier.bounds[0] == pytest.approx(-53.0, abs=1e-3)
    # a buoy with no radius_m gets the chart's default (3 m)
    assert buoy.area == pytest.approx(math.pi * 9.0, rel=0.02)
    assert buoy.centroid.distance(Point(0.0, -80.0)) < 1e-3
    assert chart.warnings == ()
    assert (chart.origin_lat_deg, chart.origin_lon_deg) == ORIGIN


def test_a_self_crossing_outline_is_repaired_with_a_warning(tmp_path: Path) -> None:
    bowtie = [lonlat(0, 0), lonlat(20, 20), lonlat(20, 0), lonlat(0, 20), lonlat(0, 0)]
    path = write(tmp_path, [feature(square(-100, -100, 5), name="fine"),
                            feature({"type": "Polygon", "coordinates": [bowtie]},
                                    name="bow tie")])
    chart = load_chart(path, origin=ORIGIN, options=GeoJsonOptions(simplify_tolerance_m=0.0))
    assert len(chart.warnings) == 1
    assert "features[1]" in chart.warnings[0] and "make_valid" in chart.warnings[0]
    assert "Self-intersection" in chart.warnings[0]
    assert chart.names == ("fine", "bow tie[0]", "bow tie[1]")  # two triangles
    assert all(p.is_valid for p in chart.polygons)
    assert sum(p.area for p in chart.polygons[1:]) == pytest.approx(200.0, rel=1e-4)


def test_holes_are_filled_and_said_so(tmp_path: Path) -> None:
    outer = square(0, 0, 50)["coordinates"][0]
    inner = square(0, 0, 10)["coordinates"][0][::-1]
    path = write(tmp_path, [feature({"type": "Polygon", "coordinates": [outer, inner]},
                                    name="atoll")])
    chart = load_chart(path, origin=ORIGIN)
    assert chart.polygons[0].area == pytest.approx(100.0 * 100.0, rel=1e-4)
    assert "hole" in chart.warnings[0] and "features[0]" in chart.warnings[0]


def test_simplification_stays_within_its_tolerance(tmp_path: Path) -> None:
    # a wiggly coastline: 2000 vertices on a circle with 0.3 m ripples
    t = np.linspace(0.0, 2 * math.pi, 2000, endpoint=False)
    r = 300.0 + 0.3 * np.sin(40 * t)
    ring = [lonlat(float(x), float(y)) for x, y in zip(r * np.cos(t), r * np.sin(t),
                                                       strict=True)]
    ring.append(ring[0])
    path = write(tmp_path, [feature({"type": "Polygon", "coordinates": [ring]}, name="isle")])
    exact = load_chart(path, origin=ORIGIN, options=GeoJsonOptions(simplify_tolerance_m=0.0))
    for tol in (0.5, 2.0):
        simple = load_chart(path, origin=ORIGIN,
                            options=GeoJsonOptions(simplify_tolerance_m=tol)).polygons[0]
        drawn = exact.polygons[0]
        assert len(simple.exterior.coords) < len(drawn.exterior.coords) / 4
        assert shapely.hausdorff_distance(simple.exterior, drawn.exterior) <= tol + 1e-6


def test_the_area_of_operation_clips_the_chart(tmp_path: Path) -> None:
    path = write(tmp_path, [feature(square(0, 0, 100), name="big"),
                            feature(square(2000, 0, 10), name="far away"),
                            feature(square(30, 30, 5), name="inside")])
    lat_s, lon_w = FRAME.to_geodetic(-50.0, -50.0)
    lat_n, lon_e = FRAME.to_geodetic(50.0, 50.0)
    area = Area(lat_s, lon_w, lat_n, lon_e)
    chart = load_chart(path, origin=ORIGIN, options=GeoJsonOptions(area=area))
    assert chart.names == ("big", "inside")
    assert chart.polygons[0].area == pytest.approx(100.0 * 100.0, rel=1e-3)  # cut to the box
    assert chart.polygons[1].area == pytest.approx(100.0, rel=1e-6)  # untouched


def test_unnamed_and_duplicate_names_are_made_unique(tmp_path: Path) -> None:
    path = write(tmp_path, [feature(square(0, 0, 5)), feature(square(50, 0, 5), name="pile"),
                            feature(square(90, 0, 5), name="pile")])
    chart = load_chart(path, origin=ORIGIN)
    assert chart.names == ("feature 0", "pile", "pile (feature 2)")


def test_a_single_feature_file_is_a_chart(tmp_path: Path) -> None:
    path = tmp_path / "one.geojson"
    path.write_text(json.dumps(feature(square(0, 0, 5), name="rock")))
    assert load_chart(path, origin=ORIGIN).names == ("rock",)


@pytest.mark.parametrize(("content", "key", "words"), [
    ('{"type": "FeatureCollection", "features": [', "", "not valid JSON"),
    ('[1, 2]', "", "FeatureCollection"),
    ('{"type": "Topology"}', "type", "FeatureCollection"),
    ('{"type": "FeatureCollection", "features": {}}', "features", "list"),
    ('{"type": "FeatureCollection", "features": [{"type": "Feature", "properties": {}, '
     '"geometry": {"type": "GeometryCollection", "geometries": []}}]}',
     "features[0].geometry.type", "GeometryCollection"),
    ('{"type": "FeatureCollection", "features": [{"type": "Feature", "properties": {}, '
     '"geometry": {"type": "Point", "coordinates": [54.35, 190.0]}}]}',
     "features[0].geometry.coordinates", "[lon, lat]"),
    ('{"type": "FeatureCollection", "features": [{"type": "Feature", "properties": {}, '
     '"geometry": {"type": "Polygon", "coordinates": [[[1, 2], [3]]]}}]}',
     "features[0].geometry.coordinates", "RFC 7946"),
    ('{"type": "FeatureCollection", "features": [{"type": "Feature", "properties": '
     '{"width_m": -2}, "geometry": {"type": "LineString", "coordinates": [[10.17, 54.35], '
     '[10.171, 54.35]]}}]}', "features[0].properties.width_m", "metres"),
    ('{"type": "FeatureCollection", "crs": {"type": "name", "properties": {"name": '
     '"EPSG:25832"}}, "features": []}', "crs", "EPSG:4326"),
    ('{"type": "FeatureCollection", "features": [{"type": "Feature", "properties": {}, '
     '"geometry": {"type": "Point", "coordinates": [54.35, 10.17]}}]}',
     "features[0].geometry", "longitude, latitude"),  # lat/lon swapped: 5000 km away
    ('{"type": "FeatureCollection", "features": ["rock"]}', "features[0].type", "Feature"),
])
def test_bad_files_name_the_field_and_the_fix(tmp_path: Path, content: str, key: str,
                                              words: str) -> None:
    path = tmp_path / "bad.geojson"
    path.write_text(content)
    with pytest.raises(ConfigError) as info:
        load_chart(path, origin=ORIGIN)
    assert info.value.key == key
    assert words in str(info.value)
    assert info.value.fix


def test_geojson_needs_an_origin(tmp_path: Path) -> None:
    path = write(tmp_path, [feature(square(0, 0, 5))])
    with pytest.raises(ConfigError, match="origin"):
        load_chart(path)


def test_a_scenario_links_a_geojson_chart_with_its_widths(tmp_path: Path) -> None:
    write(tmp_path, [feature({"type": "Point", "coordinates": lonlat(40.0, 0.0)}, name="buoy"),
                     feature({"type": "LineString", "coordinates": [lonlat(0, 50),
                                                                    lonlat(30, 50)]},
                             name="mole")])
    scenario = tmp_path / "sim.yaml"
    scenario.write_text(
        f"home: {{lat_deg: {ORIGIN[0]}, lon_deg: {ORIGIN[1]}}}\n"
        "obstacles:\n  - name: rock\n    circle: {x_m: -40, y_m: 0, radius_m: 5}\n"
        "chart: {file: chart.geojson, point_radius_m: 4, line_width_m: 10}\n"
        "traffic: []\n")
    chart = load_chart(scenario)
    assert chart.names == ("rock", "buoy", "mole")
    assert chart.polygons[1].area == pytest.approx(math.pi * 16.0, rel=0.02)
    assert chart.polygons[2].bounds[3] == pytest.approx(55.0, abs=1e-3)
    scenario.write_text(scenario.read_text().replace("line_width_m: 10", "line_wdth_m: 10"))
    with pytest.raises(ConfigError) as info:
        load_chart(scenario)
    assert info.value.key == "chart.line_wdth_m"


def test_ten_thousand_features_load(tmp_path: Path) -> None:
    rng = np.random.default_rng(3)
    feats = [feature({"type": "Point", "coordinates": lonlat(*map(float, rng.uniform(-5e3, 5e3,
                                                                                   2)))})
             for _ in range(10_000)]
    chart = load_chart(write(tmp_path, feats), origin=ORIGIN)
    assert len(chart.polygons) == 10_000
    assert all(isinstance(p, Polygon) for p in chart.polygons[:10])

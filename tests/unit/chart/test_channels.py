"""Channels on the chart (rule 9): a YAML `channels:` list, a GeoJSON LineString with
`"papf:kind": "channel"`, inline `chart.channels` and the `channels:` parameters of the service
config; water, not obstacles; every mistake named with its key and fix."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from papf_companion.chart import load_chart
from papf_companion.config.errors import ConfigError
from papf_companion.geodesy import LocalFrame
from papf_companion.planning.channel import ChannelSet
from papf_companion.service.config import channel_set, load_service_config
from sitl_boat.chart import read_chart
from sitl_boat.scenario import scenario_from_dict

ORIGIN = (54.35, 10.17)
FRAME = LocalFrame(*ORIGIN)
HOME = {"lat_deg": ORIGIN[0], "lon_deg": ORIGIN[1], "alt_m": 0.0, "heading_deg": 0.0}


def lonlat(x_m: float, y_m: float) -> list[float]:
    lat, lon = FRAME.to_geodetic(x_m, y_m)
    return [lon, lat]


def yaml_chart(tmp_path: Path, channels: object) -> Path:
    path = tmp_path / "chart.yaml"
    path.write_text(yaml.safe_dump({
        "home": HOME, "obstacles": [{"name": "bank", "polygon": [[20, 0], [60, 0], [60, 700]]}],
        "channels": channels}))
    return path


def test_a_yaml_chart_carries_its_channels_and_the_simulator_accepts_them(
        tmp_path: Path) -> None:
    channels = [{"name": "main", "centreline": [[0, 0], [0, 700]], "width_m": 40.0,
                 "lane_fraction": 0.3, "speed_mps": 1.5}]
    chart = load_chart(yaml_chart(tmp_path, channels))
    assert chart.names == ("bank",)  # a channel is not an obstacle
    (ch,) = chart.channels
    assert (ch.name, ch.centreline, ch.width_m, ch.lane_fraction, ch.speed_mps) == (
        "main", ((0.0, 0.0), (0.0, 700.0)), 40.0, 0.3, 1.5)
    scen = scenario_from_dict(yaml.safe_load((tmp_path / "chart.yaml").read_text()))
    assert [o.name for o in scen.obstacles] == ["bank"]


@pytest.mark.parametrize(("channels", "key", "words"), [
    ([{"name": "a", "centreline": [[0, 0], [0, 10]]}], "channels[0].width_m", "is required"),
    ([{"name": "a", "centreline": [[0, 0]], "width_m": 5}], "channels[0].centreline",
     "at least 2 points"),
    ([{"name": "a", "centreline": [[0, 0], [0, 9]], "width_m": 5, "lane": 0.2}],
     "channels[0].lane", "unknown key"),
    ([{"name": "a", "centreline": [[0, 0], [0, 9]], "width_m": 5, "lane_fraction": 0.7}],
     "channels[0].lane_fraction", ""),
    ({"name": "a"}, "channels", "must be a list"),
])
def test_a_bad_yaml_channel_names_its_key(tmp_path: Path, channels: object, key: str,
                                          words: str) -> None:
    with pytest.raises(ConfigError) as err:
        load_chart(yaml_chart(tmp_path, channels))
    assert err.value.key == key
    assert words in str(err.value)


def geojson(tmp_path: Path, props: dict, geometry: dict | None = None) -> Path:
    line = geometry or {"type": "LineString", "coordinates": [lonlat(0, 0), lonlat(0, 700)]}
    data = {"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": {"name": "fairway", "papf:kind": "channel", **props},
         "geometry": line},
        {"type": "Feature", "properties": {"name": "buoy"},
         "geometry": {"type": "Point", "coordinates": lonlat(10, 450)}},
    ]}
    path = tmp_path / "chart.geojson"
    path.write_text(json.dumps(data))
    return path


def test_a_geojson_channel_feature_is_a_channel_not_an_obstacle(tmp_path: Path) -> None:
    path = geojson(tmp_path, {"width_m": 40.0, "lane_fraction": 0.2})
    chart = load_chart(path, origin=ORIGIN)
    assert chart.names == ("buoy",)
    (ch,) = chart.channels
    assert ch.name == "fairway" and ch.width_m == 40.0 and ch.lane_fraction == 0.2
    (x0, y0), (x1, y1) = ch.centreline
    assert abs(x0) < 1e-6 and abs(y0) < 1e-6 and abs(x1) < 1e-6 and abs(y1 - 700.0) < 1e-6
    # The simulator's chart reader skips it too: both see the same world.
    assert [o.name for o in read_chart(path, _sim_frame(), 4.0, 2.0)] == ["buoy"]


def _sim_frame():
    from sitl_boat.scenario import _frame_for

    return _frame_for(ORIGIN[0], ORIGIN[1], 0.0)


@pytest.mark.parametrize(("props", "geometry", "key"), [
    ({}, None, "features[0].properties.width_m"),
    ({"width_m": 40.0, "lane_fraction": 0.9}, None, "features[0].properties.lane_fraction"),
    ({"width_m": 40.0}, {"type": "Point", "coordinates": [10.17, 54.35]},
     "features[0].geometry"),
])
def test_a_bad_geojson_channel_names_the_feature(tmp_path: Path, props: dict,
                                                 geometry: dict | None, key: str) -> None:
    with pytest.raises(ConfigError) as err:
        load_chart(geojson(tmp_path, props, geometry), origin=ORIGIN)
    assert err.value.key == key


def service_yaml(tmp_path: Path, extra: dict) -> Path:
    chart = yaml_chart(tmp_path, [{"name": "main", "centreline": [[0, 0], [0, 700]],
                                   "width_m": 40.0}])
    path = tmp_path / "service.yaml"
    path.write_text(yaml.safe_dump({"chart": {"file": chart.name, "margin_m": 3.0},
                                    "goals": {"waypoints": [{"x_m": 0, "y_m": 800}]},
                                    **extra}))
    return path


def test_the_service_config_hands_the_channels_and_parameters_to_the_planner(
        tmp_path: Path) -> None:
    cfg = load_service_config(service_yaml(tmp_path, {
        "channels": {"lane_fraction": 0.3, "min_vessel_margin_m": 12.0},
        "chart": {"file": "chart.yaml", "margin_m": 3.0, "channels": [
            {"name": "side_arm", "centreline": [[0, 700], [300, 700]], "width_m": 30}]}}))
    channels = channel_set(cfg)
    assert isinstance(channels, ChannelSet)
    assert [c.name for c in channels.channels] == ["main", "side_arm"]
    assert channels.params.lane_fraction == 0.3
    assert channels.params.min_vessel_margin_m == 12.0


@pytest.mark.parametrize(("extra", "key"), [
    ({"channels": {"lane_fractoin": 0.3}}, "channels.lane_fractoin"),
    ({"channels": {"lane_fraction": 0.6}}, "channels"),
    ({"chart": {"file": "chart.yaml", "channels": [
        {"name": "main", "centreline": [[0, 0], [1, 1]], "width_m": 5}]}}, "chart.channels"),
])
def test_bad_channel_settings_in_the_service_config_name_the_key(
        tmp_path: Path, extra: dict, key: str) -> None:
    with pytest.raises(ConfigError) as err:
        load_service_config(service_yaml(tmp_path, extra))
    assert err.value.key == key


def test_without_channels_the_planner_gets_none(tmp_path: Path) -> None:
    path = tmp_path / "service.yaml"
    path.write_text(yaml.safe_dump({"origin": {"lat_deg": 54.35, "lon_deg": 10.17},
                                    "goals": {"waypoints": [{"x_m": 0, "y_m": 800}]}}))
    assert channel_set(load_service_config(path)) is None


def test_a_suite_with_a_bad_channel_stops_before_anything_runs(tmp_path: Path) -> None:
    from papf_companion.suite.spec import load_suite

    service = Path(__file__).resolve().parents[3] / "config" / "service.yaml"
    path = tmp_path / "suite.yaml"
    path.write_text(yaml.safe_dump({
        "name": "bad", "service_config": str(service),
        "defaults": {"home": HOME},
        "scenarios": [{"name": "x", "scenario": {
            "start": {"x_m": 0.0, "y_m": -40.0},
            "channels": [{"name": "c", "centreline": [[0, 0], [0, 700]]}],
            "task": {"goals": [{"x_m": 0.0, "y_m": 760.0}]}}}]}))
    with pytest.raises(ConfigError) as err:
        load_suite(path)
    assert err.value.key == "run x.channels[0].width_m"

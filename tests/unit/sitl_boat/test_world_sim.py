"""The composed world: determinism, sensors, AIS hand-over, truth, geodesy."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import box

from sitl_boat.control import ControlTarget
from sitl_boat.environment import EnvironmentParams
from sitl_boat.geodesy import LocalFrame
from sitl_boat.scenario import default_scenario
from sitl_boat.traffic import VesselSpec
from sitl_boat.truth import Obstacle
from sitl_boat.world import World

DT = 0.02
GO = ControlTarget("heading", heading_rad=math.radians(45.0), speed_mps=2.0)


def noisy_scenario(seed: int = 5):
    sc = default_scenario()
    env = EnvironmentParams(current_east_mps=0.1, gps_pos_noise_std_m=0.5,
                            compass_noise_std_deg=2.0, seed=seed)
    traffic = (VesselSpec(mmsi=111, name="A", length_m=10, beam_m=3, speed_mps=3.0,
                          route_xy_m=((100.0, 0.0), (100.0, 300.0)), loop=True),)
    return dataclasses.replace(sc, environment=env, traffic=traffic)


def run(world: World, seconds: float, target: ControlTarget = GO) -> None:
    for _ in range(round(seconds / DT)):
        world.step(target, DT)


def fingerprint(world: World) -> tuple:
    g = world.gps()
    return (world.own, g.lat_deg, g.lon_deg, world.compass_heading_rad(),
            tuple(world.vessels))


def test_same_seed_same_run_and_other_seed_differs() -> None:
    a, b, c = World(noisy_scenario()), World(noisy_scenario()), World(noisy_scenario(), seed=6)
    for w in (a, b, c):
        run(w, 20.0)
    assert fingerprint(a) == fingerprint(b)
    assert a.gps().lat_deg != c.gps().lat_deg
    assert a.own == c.own  # the noise does not touch the truth


def test_gps_has_no_fix_until_lock_then_a_noisy_3d_fix() -> None:
    w = World(noisy_scenario())
    run(w, 9.5)  # the default lock takes 10 s, like ArduRover's SITL GPS
    assert w.gps().fix_type < 3 and not w.gps().has_fix
    run(w, 1.0)
    g = w.gps()
    assert g.fix_type == 3 and g.satellites_visible >= 6 and g.hdop < 2.0
    x, y = w.frame.to_local_xy(g.lat_deg, g.lon_deg)
    err = math.hypot(x - w.own.x_east_m, y - w.own.y_north_m)
    assert 0.0 < err < 5.0


def test_gps_noise_statistics_match_the_configuration() -> None:
    sc = dataclasses.replace(default_scenario(), environment=EnvironmentParams(
        gps_pos_noise_std_m=1.0, gps_pos_walk_std_mps=0.0, compass_noise_std_deg=3.0, seed=1))
    w = World(sc)
    run(w, sc.sensors.gps_lock_time_s + 1.0, ControlTarget("stop"))
    ex, eh = [], []
    for _ in range(300):
        run(w, 0.2, ControlTarget("stop"))
        g = w.gps()
        ex.append(w.frame.to_local_xy(g.lat_deg, g.lon_deg)[0] - w.own.x_east_m)
        eh.append(math.remainder(w.compass_heading_rad() - w.own.heading_rad, 2 * math.pi))
    std_x = math.sqrt(sum(e * e for e in ex) / len(ex))
    std_h = math.degrees(math.sqrt(sum(e * e for e in eh) / len(eh)))
    assert std_x == pytest.approx(1.0, rel=0.2)
    assert std_h == pytest.approx(3.0, rel=0.2)


def test_own_ship_fields_are_consistent() -> None:
    w = World(noisy_scenario())
    run(w, 30.0)
    o = w.own
    assert o.time_s == pytest.approx(30.0)
    assert o.heading_rad == pytest.approx(math.radians(45.0), abs=math.radians(1.0))
    assert o.speed_mps == pytest.approx(math.hypot(o.vel_north_mps, o.vel_east_mps))
    assert o.course_rad == pytest.approx(math.atan2(o.vel_east_mps, o.vel_north_mps))
    lat, lon = w.frame.lat_lon(o.x_east_m, o.y_north_m)
    assert (o.lat_deg, o.lon_deg) == (lat, lon)
    assert o.roll_rad == o.pitch_rad == 0.0


def test_ais_reports_are_handed_over_once() -> None:
    w = World(noisy_scenario())
    run(w, 0.1)
    first = w.ais_reports()
    assert [r.mmsi for r in first] == [111]
    assert w.ais_reports() == []
    run(w, 9.0)
    assert w.ais_reports() == []  # 3 m/s: next report 10 s after the first
    run(w, 1.1)
    (second,) = w.ais_reports()
    assert second.report_time_s - first[0].report_time_s == pytest.approx(10.0)
    assert w.latest_ais_reports()[111] == second


def test_collision_is_detected_and_written_to_the_truth_log(tmp_path: Path) -> None:
    sc = dataclasses.replace(default_scenario(),
                             obstacles=(Obstacle("rock", box(-10.0, 30.0, 10.0, 40.0)),))
    w = World(sc)
    run(w, 40.0, ControlTarget("heading", heading_rad=0.0, speed_mps=2.0))
    kinds = [e["event"] for e in w.truth.events]
    assert kinds == ["near_miss", "collision"]
    path = tmp_path / "truth.jsonl"
    w.write_truth_log(path)
    lines = [json.loads(line) for line in path.read_text().splitlines()]
    assert all("t_s" in rec for rec in lines)
    assert [r["event"] for r in lines if "event" in r] == ["near_miss", "collision"]
    assert lines[-1]["summary"]["collisions"] == 1
    assert sum(1 for r in lines if "own" in r) == pytest.approx(40.0 * 2 + 1, abs=1)


def test_set_position_teleports() -> None:
    w = World(default_scenario())
    w.set_position(123.0, -45.0)
    assert (w.own.x_east_m, w.own.y_north_m) == (123.0, -45.0)


@settings(max_examples=60, deadline=None)
@given(lat0=st.floats(-70.0, 70.0), lon0=st.floats(-180.0, 179.999),
       x=st.floats(-9_000.0, 9_000.0), y=st.floats(-9_000.0, 9_000.0))
def test_geodesy_round_trip(lat0: float, lon0: float, x: float, y: float) -> None:
    frame = LocalFrame(lat0, lon0, 0.0)
    lat, lon = frame.lat_lon(x, y)
    exact_lat, exact_lon, _ = frame.to_geodetic(x, y)
    metres_per_deg = 111_000.0
    assert abs(lat - exact_lat) * metres_per_deg < 1e-3
    dlon = (lon - exact_lon + 180.0) % 360.0 - 180.0
    assert abs(dlon) * metres_per_deg * math.cos(math.radians(lat0)) < 1e-3
    assert -180.0 <= lon < 180.0
    fx, fy = frame.to_local_xy(lat, lon)
    ex, ey, _ = frame.to_local(lat, lon)
    assert (fx, fy) == (pytest.approx(ex, abs=1e-3), pytest.approx(ey, abs=1e-3))
    assert (fx, fy) == (pytest.approx(x, abs=0.02), pytest.approx(y, abs=0.02))
    bx, by, _ = frame.to_local(exact_lat, exact_lon, frame.to_geodetic(x, y)[2])
    assert (bx, by) == (pytest.approx(x, abs=1e-6), pytest.approx(y, abs=1e-6))


def test_geodesy_far_points_fall_back_to_exact() -> None:
    frame = LocalFrame(10.0, 20.0, 0.0, fit_half_width_m=1000.0)
    assert frame.lat_lon(5000.0, 0.0) == frame.to_geodetic(5000.0, 0.0)[:2]
    lat, lon, _ = frame.to_geodetic(0.0, 7000.0)
    assert frame.to_local_xy(lat, lon) == frame.to_local(lat, lon)[:2]

"""The chart range query and the own hull, as the guidance core wires them.

Each planner step sees only the obstacles near the boat and its goal (the same set object
while the neighbourhood stays the same); a big chart's `chart` event gives counts and bounds,
not every vertex; the `plan` record carries the hull's clearance to the true outlines, planning
starts from the hull's centre, and `contact` events give the CPA hull to hull.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import pytest
from shapely.geometry import box

from papf_companion.estimation.ownship import OwnShipEstimate
from papf_companion.estimation.samples import AisSample
from papf_companion.hull import Hull
from papf_companion.planning import Goal
from papf_companion.service.config import load_service_config
from papf_companion.service.core import GuidanceCore
from papf_companion.service.goal_setup import CHART_EVENT_MAX_VERTICES
from papf_companion.service.vehicle_time import VehicleTime

LAT0, LON0 = 50.78, -1.2


def config(tmp_path: Path, polygons: list, hull: Hull | None = None):
    path = tmp_path / "service.yaml"
    path.write_text(f"""
origin: {{lat_deg: {LAT0}, lon_deg: {LON0}}}
goals: {{waypoints: [{{x_m: 0.0, y_m: 500.0}}]}}
guidance: {{engagement: wait}}
logs: {{tlog: false, events: false}}
""")
    cfg = load_service_config(path)
    chart = dataclasses.replace(cfg.chart, names=tuple(f"o{i}" for i in range(len(polygons))),
                                polygons=tuple(polygons))
    return dataclasses.replace(cfg, chart=chart, hull=hull or cfg.hull)


def estimate(x_m: float, y_m: float, heading_enu_rad: float = math.pi / 2,
             speed_mps: float = 1.0) -> OwnShipEstimate:
    vx, vy = speed_mps * math.cos(heading_enu_rad), speed_mps * math.sin(heading_enu_rad)
    fields: dict = {f.name: 0.0 for f in dataclasses.fields(OwnShipEstimate)}
    fields.update(x_m=x_m, y_m=y_m, vx_mps=vx, vy_mps=vy, speed_mps=speed_mps,
                  course_enu_rad=heading_enu_rad, heading_enu_rad=heading_enu_rad)
    return OwnShipEstimate(**fields)


def test_each_step_plans_on_the_obstacles_in_range_only(tmp_path: Path) -> None:
    near = box(20.0, 90.0, 40.0, 110.0)
    far = [box(5000.0 + 30 * i, 0.0, 5010.0 + 30 * i, 10.0) for i in range(200)]
    core = GuidanceCore(config(tmp_path, [near, *far]))
    assert 1.0 < core.query_range_m < 5000.0
    goal = Goal(0.0, 500.0)
    subset = core.steering.chart_query(0.0, 0.0, goal, False)
    assert list(subset.names) == ["o0"]
    assert core.steering.chart_query(0.0, 1.0, goal, False) is subset  # memo kept
    raw = core.steering.chart_query(0.0, 0.0, goal, True)
    assert list(raw.names) == ["o0"] and raw is not subset
    # the raw outline is the drawn one; the planning one is grown by the margin
    assert raw.polygons[0].area < subset.polygons[0].area
    step = core.steering.step(estimate(0.0, 0.0), goal, [])
    assert math.isfinite(step.output.heading_enu_rad)


def test_a_big_chart_is_logged_as_counts_and_bounds(tmp_path: Path) -> None:
    small = GuidanceCore(config(tmp_path, [box(0.0, 100.0, 10.0, 110.0)]))
    rec = next(r for r in small.start(0.0, "tcp:x").logs if r.kind == "chart")
    assert len(rec.fields["obstacles"]) == 1 and rec.fields["obstacle_count"] == 1
    assert rec.fields["query_range_m"] == round(small.query_range_m, 1)
    assert rec.fields["warnings"] == []
    n = CHART_EVENT_MAX_VERTICES // 5 + 10  # a box has 5 ring coordinates
    boxes = [box(10.0 * i, 1000.0, 10.0 * i + 5.0, 1005.0) for i in range(n)]
    big = GuidanceCore(config(tmp_path, boxes))
    rec = next(r for r in big.start(0.0, "tcp:x").logs if r.kind == "chart")
    f = rec.fields
    assert f["obstacles"] == [] and f["outlines_omitted"] is True
    assert f["obstacle_count"] == n and f["vertex_count"] == 5 * n
    (s_lat, w_lon), (n_lat, e_lon) = f["bounds_ll"]
    assert s_lat < n_lat and w_lon < e_lon
    assert w_lon == pytest.approx(LON0, abs=1e-6) and s_lat < LAT0 + 1010 / 111_000 < n_lat + 1e-3


def test_the_plan_reports_the_hull_clearance_and_plans_from_the_hull_centre(
        tmp_path: Path) -> None:
    wall = box(-50.0, 20.0, 50.0, 30.0)  # 20 m north of the fix
    hull = Hull(length_m=6.0, beam_m=2.0, antenna_forward_m=-3.0)  # antenna on the stern
    core = GuidanceCore(config(tmp_path, [wall], hull))
    step = core.steering.step(estimate(0.0, 0.0), Goal(0.0, 500.0), [])
    # heading north: the bow is 6 m ahead of the antenna, so 14 m from the wall
    assert step.hull_clearance_m == pytest.approx(14.0, abs=1e-6)
    at_centre = GuidanceCore(config(tmp_path, [wall], Hull(6.0, 2.0)))
    centred = at_centre.steering.step(estimate(0.0, 3.0), Goal(0.0, 500.0), [])
    assert step.output.goal_distance_m == pytest.approx(centred.output.goal_distance_m)
    assert centred.hull_clearance_m == pytest.approx(14.0, abs=1e-6)


def test_contact_events_give_the_cpa_hull_to_hull(tmp_path: Path) -> None:
    core = GuidanceCore(config(tmp_path, [], Hull(length_m=4.0, beam_m=2.0)))
    core.sensing.estimate = lambda t_s: estimate(0.0, 0.0, math.pi / 2, 0.0)  # type: ignore
    # a 10 m x 4 m vessel 100 m east, coming west along y = 0 at 2 m/s, its bow west
    frame = core.frame
    assert frame is not None
    lat, lon = frame.to_geodetic(100.0, 0.0)
    sample = AisSample(mmsi=235000001, lat_deg=lat, lon_deg=lon, cog_enu_rad=math.pi,
                       speed_mps=2.0, heading_enu_rad=math.pi, turn_rate_radps=0.0,
                       length_m=10.0, beam_m=4.0, name="X", callsign="", nav_status=0,
                       tslc_s=0.0)
    out = core.on_contact(sample, 1.0, VehicleTime(1.0, 1.0), "NMEA")
    rec = next(r for r in out.logs if r.kind == "contact").fields
    assert rec["cpa_m"] == pytest.approx(0.0, abs=0.5)
    assert rec["hull_cpa_m"] == 0.0
    # they touch when the gap between the hulls' ends, 100 - 5 - 1 = 94 m, is closed
    assert rec["hull_tcpa_s"] == pytest.approx(94.0 / 2.0, rel=0.02)

"""Traffic motion and the AIS receiver's report intervals."""

from __future__ import annotations

import itertools
import math

import pytest

from sitl_boat.geodesy import LocalFrame
from sitl_boat.traffic import (
    KNOT_MPS,
    NAV_AT_ANCHOR,
    NAV_MOORED,
    Traffic,
    VesselSpec,
    ais_report_interval_s,
)

FRAME = LocalFrame(50.78, -1.2, 0.0)
DT = 0.1


def report_times(spec: VesselSpec, seconds: float) -> list[float]:
    traffic = Traffic([spec], FRAME)
    times = []
    t = 0.0
    for i in range(1, round(seconds / DT) + 1):
        t = i * DT
        traffic.advance(t, DT)
        times += [r.report_time_s for r in traffic.take_new_reports()]
    return times


@pytest.mark.parametrize(("speed_kn", "interval_s"), [
    (30.0, 2.0), (23.5, 2.0), (20.0, 6.0), (14.5, 6.0), (10.0, 10.0), (1.0, 10.0), (0.0, 180.0),
])
def test_interval_by_speed_band(speed_kn: float, interval_s: float) -> None:
    assert ais_report_interval_s(speed_kn * KNOT_MPS, 0) == interval_s
    spec = VesselSpec(mmsi=1, name="A", length_m=10, beam_m=3, speed_mps=speed_kn * KNOT_MPS,
                      start_xy_m=(0.0, 0.0), course_rad=0.0)
    times = report_times(spec, 400.0)
    gaps = {round(b - a, 6) for a, b in itertools.pairwise(times)}
    assert gaps == {interval_s}


@pytest.mark.parametrize("status", [NAV_AT_ANCHOR, NAV_MOORED])
def test_anchored_or_moored_reports_every_three_minutes(status: int) -> None:
    assert ais_report_interval_s(5.0, status) == 180.0


def test_getting_under_way_is_reported_promptly() -> None:
    spec = VesselSpec(mmsi=1, name="A", length_m=10, beam_m=3, speed_mps=3.0,
                      start_time_s=50.0, start_xy_m=(0.0, 0.0), course_rad=0.0)
    times = report_times(spec, 75.0)
    assert times[0] == pytest.approx(DT)  # first report at once, stopped
    assert times[1] == pytest.approx(50.0)  # under way: the 10 s interval has long passed
    assert times[2] == pytest.approx(60.0)


def test_constant_course_motion_and_report_fields() -> None:
    spec = VesselSpec(mmsi=235000001, name="EAST", callsign="ABC", length_m=20.0, beam_m=6.0,
                      speed_mps=2.0, start_xy_m=(10.0, 20.0), course_rad=math.pi / 2,
                      ship_type=70)
    traffic = Traffic([spec], FRAME)
    for i in range(1, 102):  # to t = 10.1 s: reports at 0.1 s and 10.1 s
        traffic.advance(i * DT, DT)
    (state,) = traffic.states()
    assert state.x_east_m == pytest.approx(10.0 + 2.0 * 10.1)
    assert state.y_north_m == pytest.approx(20.0)
    report = traffic.latest[235000001]
    assert report.report_time_s == pytest.approx(10.1)
    assert report.sog_mps == 2.0
    assert report.cog_rad == pytest.approx(math.pi / 2)
    assert report.heading_rad == pytest.approx(math.pi / 2)
    assert report.bow_m + report.stern_m == report.length_m == 20.0
    assert report.port_m + report.starboard_m == report.beam_m == 6.0
    assert (report.nav_status, report.ship_type, report.callsign) == (0, 70, "ABC")
    x, y = FRAME.to_local_xy(report.lat_deg, report.lon_deg)
    assert (x, y) == (pytest.approx(30.2, abs=0.01), pytest.approx(20.0, abs=0.01))


def test_route_following_visits_waypoints_and_stops_at_the_end() -> None:
    route = ((0.0, 0.0), (0.0, 200.0), (200.0, 200.0))
    spec = VesselSpec(mmsi=2, name="R", length_m=10, beam_m=3, speed_mps=4.0, route_xy_m=route,
                      turn_rate_max_radps=math.radians(10.0))
    traffic = Traffic([spec], FRAME)
    closest = [math.inf] * len(route)
    for i in range(1, 1500):
        traffic.advance(i * DT, DT)
        (s,) = traffic.states()
        for k, (wx, wy) in enumerate(route):
            closest[k] = min(closest[k], math.hypot(s.x_east_m - wx, s.y_north_m - wy))
    (s,) = traffic.states()
    assert closest[1] < 25.0  # turns inside the acceptance radius (speed / turn rate ~ 23 m)
    assert (s.x_east_m, s.y_north_m) == (200.0, 200.0)
    assert s.speed_mps == 0.0
    assert s.heading_rad == pytest.approx(math.pi / 2, abs=math.radians(1.0))


def test_looping_route_keeps_going() -> None:
    route = ((0.0, 0.0), (0.0, 100.0), (100.0, 100.0), (100.0, 0.0))
    spec = VesselSpec(mmsi=3, name="L", length_m=5, beam_m=2, speed_mps=5.0, route_xy_m=route,
                      loop=True, turn_rate_max_radps=math.radians(20.0))
    traffic = Traffic([spec], FRAME)
    ys = []
    for i in range(1, 2000):  # 200 s = 1000 m, 2.5 laps of the 400 m square
        traffic.advance(i * DT, DT)
        ys.append(traffic.states()[0].y_north_m)
    assert traffic.states()[0].speed_mps == 5.0
    crossings = sum(1 for a, b in itertools.pairwise(ys) if a < 50.0 <= b)
    assert crossings >= 2


def test_vessel_waits_before_start_time() -> None:
    spec = VesselSpec(mmsi=4, name="W", length_m=5, beam_m=2, speed_mps=3.0, start_time_s=5.0,
                      route_xy_m=((0.0, 0.0), (0.0, 100.0)))
    traffic = Traffic([spec], FRAME)
    for i in range(1, 50):
        traffic.advance(i * DT, DT)
    assert traffic.states()[0].y_north_m == 0.0
    for i in range(50, 60):
        traffic.advance(i * DT, DT)
    assert traffic.states()[0].y_north_m > 0.0

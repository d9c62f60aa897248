"""Distance over GPS noise, and the time-series figure's heading axis for any heading."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink
from unit.analysis.logbuild import T0_US, heartbeat, packer, position, record

from papf_companion.analysis.figures import heading_floor, timeseries_plan
from papf_companion.analysis.summary import WANTED_TYPES, analyze
from papf_companion.analysis.tlog import scan_tlog_bytes
from papf_companion.analysis.track import noise_floor, path_length, position_noise_m

M_PER_DEG_LAT = 111_250.0  # at 50 N, near enough for metre-sized noise


def test_noise_about_a_standing_point_adds_no_distance() -> None:
    rng = np.random.default_rng(7)
    xy = rng.normal(0.0, 0.3, size=(600, 2))  # 60 s at 10 Hz, 0.3 m of white noise per axis
    t = np.arange(600) * 0.1
    assert position_noise_m(xy) == pytest.approx(0.3, rel=0.1)
    floor = noise_floor([], xy)
    assert floor == pytest.approx(7 * 0.3, rel=0.1)
    distance, every_fix, jumps = path_length(xy, t, floor)
    assert every_fix > 200.0  # what summing every step gives
    assert distance < 2.0 and jumps == 0


@pytest.mark.parametrize(("noise_m", "floor_m", "tolerance_m"), [(0.0, 1.0, 1.0),
                                                                 (0.05, 1.0, 1.2),
                                                                 (0.3, 2.1, 3.0)])
def test_a_straight_run_keeps_its_length(noise_m: float, floor_m: float,
                                         tolerance_m: float) -> None:
    rng = np.random.default_rng(8)
    x = np.linspace(0.0, 100.0, 1001) + rng.normal(0.0, noise_m, 1001)
    xy = np.column_stack((x, rng.normal(0.0, noise_m, 1001)))
    floor = noise_floor([], xy)
    assert floor == pytest.approx(floor_m, rel=0.1)
    distance, every_fix, _ = path_length(xy, np.arange(1001) * 0.1, floor)
    # At most a floor short at the end, and a few per cent long from the noise across it.
    assert distance == pytest.approx(100.0, abs=tolerance_m)
    if noise_m >= 0.3:
        assert every_fix > 150.0


def test_a_position_glitch_is_no_travel() -> None:
    xy = np.column_stack((np.arange(50.0), np.zeros(50)))
    xy[20] = (5000.0, 5000.0)
    distance, _, jumps = path_length(xy, np.arange(50.0), 1.0)
    assert jumps == 2 and distance == pytest.approx(49.0 - 2.0)  # 19 -> 21 not counted


def _gps(h_acc_mm: int):
    return mavlink.MAVLink_gps_raw_int_message(0, 3, 0, 0, 0, 100, 100, 0, 0, 10, 0, h_acc_mm)


@pytest.mark.parametrize(("h_acc_mm", "floor_m"), [(0, 1.0), (300, 1.0), (2500, 2.5),
                                                    (60_000, 10.0)])
def test_noise_floor_from_the_reported_accuracy(h_acc_mm: int, floor_m: float) -> None:
    assert noise_floor([_gps(h_acc_mm)] * 5) == floor_m
    assert noise_floor([]) == 1.0


def test_a_static_vehicle_with_a_noisy_gps_travels_nowhere() -> None:
    # 120 s standing still; a plain GPS with 0.2 m of noise saying h_acc = 2 m.
    rng = np.random.default_rng(9)
    mav = packer()
    out = bytearray()
    for i in range(600):
        t_ms, t_us = 1000 + 200 * i, T0_US + 200_000 * i
        if i % 5 == 0:
            out += record(heartbeat(mav, custom_mode=4), t_us)
        north, east = rng.normal(0.0, 0.2, 2)
        out += record(position(mav, t_ms, 50.0 + north / M_PER_DEG_LAT,
                               -1.0 + east / (M_PER_DEG_LAT * math.cos(math.radians(50.0)))),
                      t_us)
        gps = mavlink.MAVLink_gps_raw_int_message(t_ms * 1000, 3, 500_000_000, -10_000_000, 0,
                                                  120, 200, 0, 0, 12, 0, 2000)
        out += record(bytes(gps.pack(mav)), t_us)
    travel = analyze(scan_tlog_bytes(bytes(out), WANTED_TYPES)).summary["travel"]
    assert travel["distance_noise_floor_m"] == 2.0
    assert travel["distance_every_fix_m"] > 100.0
    assert travel["distance_m"] < 2.0


def test_heading_axis_keeps_north_at_a_gridline_without_wraps() -> None:
    north = np.array([350.0, 355.0, 359.0, 1.0, 5.0, 10.0, 355.0])
    assert heading_floor(north) == -180.0  # -180..180: north in the middle, no wrap
    south = np.array([170.0, 180.0, 190.0, 200.0])
    assert heading_floor(south) == 0.0
    assert heading_floor(np.zeros(0)) == 0.0


def _north_going_analysis():
    # 60 s weaving about north (compass 350..10 deg) at 1 m/s, in GUIDED.
    mav = packer()
    out = bytearray()
    for i in range(300):
        t_ms, t_us = 1000 + 200 * i, T0_US + 200_000 * i
        if i % 5 == 0:
            out += record(heartbeat(mav, custom_mode=15, armed=True), t_us)
        compass = 10.0 * math.sin(i / 15.0)
        att = mavlink.MAVLink_attitude_message(t_ms, 0.0, 0.0, math.radians(compass), 0, 0, 0)
        out += record(bytes(att.pack(mav)), t_us)
        out += record(position(mav, t_ms, 50.0 + 0.2 * i / M_PER_DEG_LAT, -1.0, 1.0, 0.0,
                               round(compass % 360 * 100)), t_us)
    return analyze(scan_tlog_bytes(bytes(out), WANTED_TYPES))


def test_a_north_going_run_is_drawn_in_one_piece() -> None:
    p = timeseries_plan(_north_going_analysis())
    assert p.heading_ylim == (-180.0, 180.0)
    assert p.heading is not None
    y = p.heading[1]
    assert np.isfinite(y).all()  # never broken at the 0/360 seam
    assert float(np.abs(y).max()) == pytest.approx(10.0, abs=0.5)

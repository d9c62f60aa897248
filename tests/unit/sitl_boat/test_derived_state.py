"""Values the hot loop keeps between frames stay what recomputing them would give."""

from __future__ import annotations

import dataclasses
import math

from sitl_boat.autopilot.streams import ATTITUDE, HEARTBEAT, LinkStreams
from sitl_boat.dynamics import BoatParams
from sitl_boat.geodesy import LocalFrame
from sitl_boat.traffic import AIS_INTERVAL_ANCHORED_S, Traffic, VesselSpec

FRAME = LocalFrame(50.78, -1.2, 0.0)


def test_boat_coefficients_are_recomputed_by_replace_and_ignored_by_equality() -> None:
    p = dataclasses.replace(BoatParams(), top_speed_mps=5.0, linear_drag_fraction=0.4)
    c1, c2 = p.linear_drag_per_s, p.quadratic_drag_per_m
    assert c1 == p.max_accel_mps2 * 0.4 / 5.0
    assert c2 == p.max_accel_mps2 * 0.6 / 25.0
    v = p.reverse_top_speed_mps  # steady astern: thrust balances drag
    assert math.isclose(c1 * v + c2 * v * v, p.max_accel_mps2 * p.reverse_thrust_ratio)
    assert p == dataclasses.replace(p) and hash(p) == hash(dataclasses.replace(p))
    assert p.throttle_for_speed(5.0) == 1.0 and p.throttle_for_speed(math.nan) == 1.0


def test_a_message_made_due_by_a_rate_change_goes_out_in_the_next_frame() -> None:
    streams = LinkStreams(0, {"EXTRA1": 1.0})
    assert set(streams.due(0.0)) == {HEARTBEAT, ATTITUDE}
    assert streams.due(0.02) == []
    streams.set_interval(ATTITUDE, 100_000)  # 10 Hz from now
    assert streams.due(0.04) == [ATTITUDE]
    assert streams.due(0.1) == []
    assert streams.due(0.14) == [ATTITUDE]
    streams.set_group_rate("EXTRA1", 0.0)
    streams.set_interval(ATTITUDE, 0)  # back to the (now zero) group rate: off
    assert streams.due(0.5) == []
    assert streams.due(1.0) == [HEARTBEAT]


def test_a_vessel_moves_along_a_heading_changed_between_steps() -> None:
    traffic = Traffic([VesselSpec(1, "A", 10.0, 3.0, 2.0, start_xy_m=(0.0, 0.0))], FRAME)
    vessel = traffic.vessels[0]
    traffic.advance(1.0, 1.0)
    assert (vessel.x_east_m, vessel.y_north_m) == (0.0, 2.0)
    vessel.heading_rad = math.pi / 2
    traffic.advance(2.0, 1.0)
    assert math.isclose(vessel.x_east_m, 2.0) and math.isclose(vessel.y_north_m, 2.0)


def test_the_ais_interval_follows_the_speed_a_vessel_has_now() -> None:
    spec = VesselSpec(1, "A", 10.0, 3.0, 2.0, start_time_s=30.0, start_xy_m=(0.0, 0.0))
    traffic = Traffic([spec], FRAME)
    reported = []
    for i in range(1, 451):
        t = i * 0.1
        traffic.advance(t, 0.1)
        reported += [round(t, 1)] * len(traffic.take_new_reports())
    # at anchor until 30 s (one report at start), then under way: promptly, then every 10 s
    assert reported == [0.1, 30.0, 40.0]
    assert AIS_INTERVAL_ANCHORED_S > 40.0

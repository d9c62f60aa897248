"""AIS_VESSEL: gated by SRn_ADSB or an interval for 301, one vessel per send, real units."""

from __future__ import annotations

import dataclasses
import math
from collections import Counter

import pytest

from sitl_boat.autopilot.ais import vessel_info
from sitl_boat.scenario import SensorParams, scenario_from_dict


def _traffic_scenario():
    data = {
        "home": {"lat_deg": 50.78, "lon_deg": -1.2},
        "traffic": [
            {"mmsi": 235000001 + i, "name": f"VESSEL {i}", "length_m": 20, "beam_m": 6,
             "start_xy_m": [200.0 * (i + 1), 100.0],
             "course_deg": 90 * i, "speed_mps": 3.0}
            for i in range(3)
        ],
    }
    sc = scenario_from_dict(data, "ais-test")
    return dataclasses.replace(sc, sensors=SensorParams(gps_lock_time_s=1.0))


@pytest.fixture
def traffic_harness(make_harness):
    return make_harness(scenario=_traffic_scenario())


def test_no_ais_by_default_even_with_all_streams_requested(traffic_harness) -> None:
    h = traffic_harness.boot()
    h.send(h.gcs.request_data_stream_encode(1, 1, 0, 10, 1))
    h.run(30.0)
    assert h.msgs("AIS_VESSEL") == []


def test_sr_adsb_enables_round_robin_one_vessel_per_send(traffic_harness) -> None:
    h = traffic_harness.boot()
    h.send(h.gcs.param_set_encode(1, 1, b"SR0_ADSB", 5, 4))
    h.clear()
    h.run(40.0)
    msgs = h.msgs("AIS_VESSEL")
    by_mmsi = Counter(m.MMSI for m in msgs)
    assert set(by_mmsi) == {235000001, 235000002, 235000003}
    # every report heard is sent once (reports every 10 s under way), never more than 5 Hz
    assert all(3 <= n <= 6 for n in by_mmsi.values()), by_mmsi
    first = msgs[0]
    assert first.velocity == pytest.approx(300, abs=6)  # 3 m/s in cm/s via 0.1 kn
    assert first.flags & 4 and first.flags & 2 and first.flags & 64
    assert first.dimension_bow + first.dimension_stern == 20
    assert first.name.startswith("VESSEL")


def test_message_interval_301_enables_ais(traffic_harness) -> None:
    h = traffic_harness.boot()
    assert h.command(511, 301, 200_000) == 0
    h.run(25.0)
    assert len({m.MMSI for m in h.msgs("AIS_VESSEL")}) == 3
    assert h.command(511, 301, -1) == 0
    h.clear()
    h.run(25.0)
    assert h.msgs("AIS_VESSEL") == []


class _Report:
    mmsi = 123456789
    name = "test boat"
    callsign = "ab1234"
    lat_deg = 50.1234567
    lon_deg = -1.7654321
    cog_rad = math.radians(123.46)
    sog_mps = 5.0
    heading_rad = math.radians(122.6)
    turn_rate_radps = math.radians(2.0)
    bow_m, stern_m, port_m, starboard_m = 10.0, 5.0, 2.0, 2.0
    length_m, beam_m = 15.0, 4.0
    nav_status = 0
    ship_type = 37


def test_units_follow_ap_ais_quantisation() -> None:
    info = vessel_info(_Report(), 10.0)
    assert info.lat_e7 == pytest.approx(501234567, abs=17)
    assert info.cog_cdeg == 12350  # 0.1 deg resolution in cdeg
    assert info.heading_cdeg == 12300  # whole degrees
    assert info.velocity_cmps == pytest.approx(500, abs=3)
    assert info.turn_rate_cdegps == 126  # 2 deg/s saturates AP_AIS's int8 cdeg/s
    assert (info.bow_m, info.stern_m, info.port_m, info.starboard_m) == (10, 5, 2, 2)
    assert info.name == "TEST BOAT" and info.callsign == "AB1234"
    assert info.vessel_type == 37
    slow = vessel_info(type("R", (_Report,), {"turn_rate_radps": math.radians(0.5)})(), 0.0)
    assert 0 < slow.turn_rate_cdegps < 60


def test_send_state_is_shared_by_all_links_as_in_ap_ais(traffic_harness) -> None:
    """AP_AIS keeps one send index and one last-send time per vessel for every link: a
    vessel sent on one link is not due on the other until it changes (or 30 s pass)."""
    h = traffic_harness.boot()
    h.ap.add_link(2)
    for link in (1, 2):
        h.send(h.gcs.param_set_encode(1, 1, f"SR{h.ap.links[link].channel}_ADSB".encode(),
                                      5, 4), link=link)
    h.clear()
    h.run(40.0)
    per_link = {lk: Counter(m.MMSI for k, m in h.out if k == lk and
                            m.get_type() == "AIS_VESSEL") for lk in (1, 2)}
    total = per_link[1] + per_link[2]
    assert set(total) == {235000001, 235000002, 235000003}
    # each report goes out once in total, not once per link
    assert all(3 <= n <= 6 for n in total.values()), per_link
    assert sum(per_link[1].values()) > 0 and sum(per_link[2].values()) > 0


def test_list_slots_keep_first_heard_order_and_reuse_freed_slots() -> None:
    from types import SimpleNamespace

    from sitl_boat.autopilot.ais import AisSender, AisTable

    def report(mmsi: int) -> SimpleNamespace:
        return SimpleNamespace(mmsi=mmsi, lat_deg=50.0, lon_deg=-1.0, sog_mps=1.0,
                               cog_rad=0.0, heading_rad=0.0, length_m=10, beam_m=4)

    table = AisTable()
    table.ingest([report(300), report(100), report(200)], 0.0)
    assert [v.mmsi for v in table.slots if v] == [300, 100, 200]  # not sorted by MMSI
    sender = AisSender()
    assert [sender.next_message(table, 1.0).MMSI for _ in range(3)] == [300, 100, 200]
    assert sender.next_message(table, 2.0) is None  # nothing changed, 30 s not passed
    table.ingest([report(100)], 601.0)  # 300 and 200 time out, 100 is heard again
    table.ingest([report(400)], 602.0)
    assert [v.mmsi if v else None for v in table.slots] == [400, 100, None]

"""sitl_boat's NMEA output: AIS reports -> AIVDM on UDP, the option in the scenario and the CLI."""

from __future__ import annotations

import math
import socket

import pytest

from papf_companion.estimation.samples import AisSample
from papf_companion.nmea.decode import NmeaAisDecoder
from sitl_boat.cli import make_simulation
from sitl_boat.link import Endpoint
from sitl_boat.nmea_out import NmeaAisOut, position_report
from sitl_boat.scenario import ScenarioError, scenario_from_dict
from sitl_boat.traffic import AisReport

HOME = {"lat_deg": 50.78, "lon_deg": -1.2, "alt_m": 0.0, "heading_deg": 0.0}


def _report(mmsi: int = 235100001, t_s: float = 12.0, turn_radps: float = 0.0) -> AisReport:
    return AisReport(mmsi=mmsi, name="TEST BOAT", callsign="M1234", lat_deg=50.781,
                     lon_deg=-1.201, cog_rad=math.radians(135.0), sog_mps=3.0,
                     heading_rad=math.radians(134.0), turn_rate_radps=turn_radps,
                     length_m=20.0, beam_m=6.0, bow_m=10.0, stern_m=10.0, port_m=3.0,
                     starboard_m=3.0, nav_status=0, ship_type=70, report_time_s=t_s)


def test_reports_go_out_as_aivdm_and_decode_back():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as rx:
        rx.bind(("127.0.0.1", 0))
        rx.settimeout(5.0)
        out = NmeaAisOut(Endpoint("udp", "127.0.0.1", rx.getsockname()[1]), static_every_s=30)
        out.send([_report()], 0.0)  # a type 1, then the first type 5 (two sentences)
        out.send([_report(t_s=22.0)], 10.0)  # type 1 only: static not due yet
        out.send([_report(t_s=32.0)], 30.0)  # type 1 and type 5 again
        out.close()
        dec = NmeaAisDecoder()
        samples = []
        for _ in range(out.counters["datagrams"]):
            samples += dec.feed(rx.recv(4096), 0.0)
    assert out.counters["datagrams"] == 5 and out.counters["sentences"] == 7
    assert dec.counters["static_reports"] == 2
    assert len(samples) == 3 and all(isinstance(s, AisSample) for s in samples)
    last = samples[-1]
    assert last.lat_deg == pytest.approx(50.781, abs=2e-6)
    assert last.speed_mps == pytest.approx(3.0, abs=0.03)
    assert (last.name, last.callsign, last.length_m, last.beam_m, last.vessel_type) == \
        ("TEST BOAT", "M1234", 20.0, 6.0, 70)


def test_turn_rates_map_to_the_rot_field():
    assert position_report(_report(turn_radps=0.0))["turn"] == 0.0
    slow = position_report(_report(turn_radps=math.radians(0.5)))["turn"]  # 30 deg/min
    assert slow == pytest.approx(30.0)
    assert position_report(_report(turn_radps=math.radians(-30.0)))["turn"] == -127


def test_scenario_option_and_cli_flag(tmp_path):
    sc = scenario_from_dict({"home": HOME, "nmea_out": "udp:127.0.0.1:10110"})
    assert sc.nmea_out == "udp:127.0.0.1:10110"
    with pytest.raises(ScenarioError, match="nmea_out"):
        scenario_from_dict({"home": HOME, "nmea_out": "tcp:127.0.0.1:10110"})
    with pytest.raises(ScenarioError, match="nmea_out"):
        scenario_from_dict({"home": HOME, "nmea_out": 10110})
    sim = make_simulation(["--listen", "tcp:127.0.0.1:0", "--nmea-out", "udp:127.0.0.1:9"])
    try:
        assert sim.nmea_out is not None and sim.nmea_out.endpoint.port == 9
    finally:
        sim.nmea_out.close()


def test_cli_refuses_a_non_udp_nmea_output(capsys):
    with pytest.raises(SystemExit) as exc:
        make_simulation(["--nmea-out", "tcp:127.0.0.1:10110"])
    assert exc.value.code == 2
    assert "--nmea-out" in capsys.readouterr().err
